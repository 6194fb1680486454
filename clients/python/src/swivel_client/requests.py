"""The requests the client sends, built once for the blocking and the asyncio client."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from . import convert
from .convert import EndLike, PoseLike, RobotLike


@dataclass(frozen=True)
class Call:
    """One HTTP request: method, path, JSON body (or text) and query."""

    method: str
    path: str
    json: dict[str, Any] | None = None
    content: str | None = None
    params: dict[str, str] | None = None


def fk(joints: Sequence[float], robot: RobotLike) -> Call:
    return Call("POST", "/v1/fk", convert.body(joints=convert.joints(joints), robot=convert.robot(robot)))


def ik(
    pose: PoseLike,
    robot: RobotLike,
    arm_angle: float | None,
    seed: Sequence[float] | None,
    configuration: Mapping[str, int] | None,
    elbow_constraints: Sequence[Mapping[str, Any]] | None,
) -> Call:
    if arm_angle is not None and seed is not None:
        raise ValueError("give `arm_angle` or `seed`, not both")
    return Call(
        "POST",
        "/v1/ik",
        convert.body(
            pose=convert.pose(pose),
            robot=convert.robot(robot),
            arm_angle=arm_angle,
            seed=None if seed is None else convert.joints(seed),
            configuration=configuration,
            elbow_constraints=elbow_constraints,
        ),
    )


def feasible(
    pose: PoseLike,
    robot: RobotLike,
    configuration: Mapping[str, int] | None,
    elbow_constraints: Sequence[Mapping[str, Any]] | None,
) -> Call:
    return Call(
        "POST",
        "/v1/arm-angle/feasible",
        convert.body(
            pose=convert.pose(pose),
            robot=convert.robot(robot),
            configuration=configuration,
            elbow_constraints=elbow_constraints,
        ),
    )


def import_urdf(text: str, tip: str | None) -> Call:
    return Call(
        "POST",
        "/v1/robots/urdf",
        content=text,
        params=None if tip is None else {"tip": tip},
    )


def line_body(start: EndLike, goal: EndLike, robot: RobotLike, **members: Any) -> dict[str, Any]:
    """The line endpoint's body; members left None are left out (the server's defaults)."""
    return convert.body(
        start=convert.end(start), goal=convert.end(goal), robot=convert.robot(robot), **members
    )


def sequence_body(
    start: EndLike, segments: Sequence[Mapping[str, Any]], robot: RobotLike, **members: Any
) -> dict[str, Any]:
    """The sequence endpoint's body; members left None are left out."""
    return convert.body(
        start=convert.end(start),
        segments=[convert.segment(s) for s in segments],
        robot=convert.robot(robot),
        **members,
    )

"""Turning Python values (numpy arrays, results of earlier calls) into the JSON the server reads."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Union

import numpy as np

#: A pose: a dict in one of the server's forms (``position`` with ``rotation`` and/or
#: ``quaternion``, or ``matrix``), a 4x4 homogeneous matrix (numpy array or nested lists), or
#: anything with a ``pose`` dict (an :class:`~swivel_client.FkResult`).
PoseLike = Any
#: A line's or sequence's end: a pose, the robot's joints as ``{"joints": [7]}``, or a plain
#: sequence of seven numbers (joints, rad).
EndLike = Any
#: A robot: a built-in model's name (``"iiwa14"``), or a description dict (``{"model": ...,
#: "tool": ..., ...}``, or what :meth:`~swivel_client.Client.import_urdf` answers).
RobotLike = Union[str, Mapping[str, Any], None]


def plain(value: Any) -> Any:
    """``value`` with numpy arrays and scalars turned into lists and floats, recursively."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return value


def pose(value: PoseLike) -> dict[str, Any]:
    """The server's JSON for a pose given as a dict, a 4x4 matrix or a result with a ``pose``."""
    inner = getattr(value, "pose", None)
    if isinstance(inner, Mapping):
        return plain(inner)
    if isinstance(value, Mapping):
        return plain(value)
    m = np.asarray(value, dtype=float)
    if m.shape == (4, 4):
        return {"matrix": m.tolist()}
    raise ValueError(
        f"a pose is a dict (position with rotation or quaternion, or matrix) or a 4x4 matrix, got shape {m.shape}"
    )


def end(value: EndLike) -> dict[str, Any]:
    """A line's or sequence's start or goal: joints (seven numbers or ``{"joints": ...}``) or a pose."""
    if isinstance(value, Mapping) and "joints" in value:
        return {"joints": plain(value["joints"])}
    if not isinstance(value, Mapping) and getattr(value, "pose", None) is None:
        a = np.asarray(value, dtype=float)
        if a.shape == (7,):
            return {"joints": a.tolist()}
    return pose(value)


def robot(value: RobotLike) -> dict[str, Any] | None:
    """The ``robot`` member: a model name becomes ``{"model": name}``; None stays absent."""
    if value is None:
        return None
    if isinstance(value, str):
        return {"model": value}
    return plain(value)


def frame_id(robot_json: Mapping[str, Any] | None) -> str:
    """The frame a plan's poses are in, as the server's JointTrajectory header names it:
    ``world`` when the robot has a ``base``, else ``base`` (the robot's base frame)."""
    if robot_json is not None and robot_json.get("base") is not None:
        return "world"
    return "base"


def joints(value: Sequence[float] | np.ndarray) -> list[float]:
    """Seven joint angles (rad) as a list."""
    a = np.asarray(value, dtype=float)
    if a.shape != (7,):
        raise ValueError(f"seven joint angles are needed, got shape {a.shape}")
    return a.tolist()


def segment(value: Mapping[str, Any]) -> dict[str, Any]:
    """A sequence segment with its goal converted (a 4x4 matrix, a result, joints)."""
    out = plain({k: v for k, v in value.items() if k != "goal"})
    if "goal" in value:
        out["goal"] = end(value["goal"])
    return out


def body(**members: Any) -> dict[str, Any]:
    """A request body of the members that are not None, made plain."""
    return {k: plain(v) for k, v in members.items() if v is not None}


def ptp(goal: EndLike, configuration: Mapping[str, int] | None = None, **extra: Any) -> dict[str, Any]:
    """A PTP segment (joint space) to ``goal``, in ``configuration`` if given."""
    return segment(body(type="ptp", goal=goal, configuration=configuration, **extra))


def lin(goal: EndLike, blend_radius: float | None = None, **extra: Any) -> dict[str, Any]:
    """A LIN segment (straight line) to ``goal``, blended into the next within ``blend_radius`` (m)."""
    return segment(body(type="lin", goal=goal, blend_radius=blend_radius, **extra))


def circ(
    goal: EndLike,
    interim: Sequence[float] | None = None,
    center: Sequence[float] | None = None,
    blend_radius: float | None = None,
    **extra: Any,
) -> dict[str, Any]:
    """A CIRC segment (circular arc) to ``goal`` through ``interim`` or about ``center`` (m)."""
    return segment(
        body(type="circ", goal=goal, interim=interim, center=center, blend_radius=blend_radius, **extra)
    )

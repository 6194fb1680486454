"""The clients: :class:`Client` (blocking) and :class:`AsyncClient` (asyncio), with the same methods."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import httpx

from . import requests
from .convert import EndLike, PoseLike, RobotLike, frame_id
from .errors import PlanningError
from .results import FkResult, IkResult, Plan
from .stream import AsyncPlanStream, PlanStream, websocket_url

#: Seconds a request may take by default: a plan of 100 000 waypoints takes a few seconds.
DEFAULT_TIMEOUT = 60.0


def _answer(response: httpx.Response) -> Any:
    """The JSON of a 2xx answer; a :class:`PlanningError` for a problem."""
    if response.is_success:
        return response.json()
    try:
        problem = response.json()
    except ValueError:
        problem = {"title": response.reason_phrase, "detail": response.text, "status": response.status_code}
    if not isinstance(problem, dict):
        problem = {"detail": str(problem), "status": response.status_code}
    raise PlanningError(response.status_code, problem)


def _line_members(
    waypoints: int | None,
    limits: Mapping[str, Any] | None,
    duration: float | None,
    arm_angle: Mapping[str, Any] | None,
    configuration: Mapping[str, int] | None,
    time_scaling: str | None,
    elbow_constraints: Sequence[Mapping[str, Any]] | None,
    allow_partial: bool | None,
    extra: dict[str, Any],
) -> dict[str, Any]:
    return dict(
        waypoints=waypoints,
        limits=limits,
        duration=duration,
        arm_angle=arm_angle,
        configuration=configuration,
        time_scaling=time_scaling,
        elbow_constraints=elbow_constraints,
        allow_partial=allow_partial,
        **extra,
    )


def _sequence_members(
    limits: Mapping[str, Any] | None,
    sample_time: float | None,
    arm_angle: Mapping[str, Any] | None,
    elbow_constraints: Sequence[Mapping[str, Any]] | None,
    allow_partial: bool | None,
    extra: dict[str, Any],
) -> dict[str, Any]:
    return dict(
        limits=limits,
        sample_time=sample_time,
        arm_angle=arm_angle,
        elbow_constraints=elbow_constraints,
        allow_partial=allow_partial,
        **extra,
    )


class Client:
    """A blocking client of a swivel server at ``base_url`` (``http://127.0.0.1:8080``).

    Use it as a context manager, or call :meth:`close`. Every method raises
    :class:`PlanningError` when the server refuses the request, and httpx's own exceptions
    when it cannot be reached. Robots are a model name (``"iiwa14"``) or a description dict;
    poses are dicts in the server's forms or 4x4 numpy arrays; a line's or sequence's ends may
    also be seven joint angles.
    """

    def __init__(self, base_url: str, timeout: float = DEFAULT_TIMEOUT, **httpx_options: Any) -> None:
        self.base_url = base_url.rstrip("/")
        self.timeout = timeout
        self._http = httpx.Client(base_url=self.base_url, timeout=timeout, **httpx_options)

    def __enter__(self) -> Client:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the connections."""
        self._http.close()

    def _call(self, call: requests.Call) -> Any:
        return _answer(
            self._http.request(call.method, call.path, json=call.json, content=call.content, params=call.params)
        )

    def health(self) -> dict[str, Any]:
        """``GET /healthz``."""
        return self._call(requests.Call("GET", "/healthz"))

    def fk(self, joints: Sequence[float], robot: RobotLike = None) -> FkResult:
        """Forward kinematics of seven joint angles (rad)."""
        return FkResult.from_json(self._call(requests.fk(joints, robot)))

    def ik(
        self,
        pose: PoseLike,
        robot: RobotLike = None,
        arm_angle: float | None = None,
        seed: Sequence[float] | None = None,
        configuration: Mapping[str, int] | None = None,
        elbow_constraints: Sequence[Mapping[str, Any]] | None = None,
    ) -> IkResult:
        """Inverse kinematics at ``arm_angle`` (all 8 configurations), or the within-limits
        solutions nearest ``seed`` (nearest first), or at each configuration's best arm angle."""
        return IkResult.from_json(
            self._call(requests.ik(pose, robot, arm_angle, seed, configuration, elbow_constraints))
        )

    def feasible(
        self,
        pose: PoseLike,
        robot: RobotLike = None,
        configuration: Mapping[str, int] | None = None,
        elbow_constraints: Sequence[Mapping[str, Any]] | None = None,
    ) -> dict[str, Any]:
        """The feasible arm-angle set of each configuration (the server's JSON)."""
        return self._call(requests.feasible(pose, robot, configuration, elbow_constraints))

    def robots(self) -> list[dict[str, Any]]:
        """The built-in models with all their parameters."""
        return list(self._call(requests.Call("GET", "/v1/robots"))["robots"])

    def robot(self, name: str) -> dict[str, Any]:
        """One built-in model."""
        return self._call(requests.Call("GET", f"/v1/robots/{name}"))

    def import_urdf(self, text: str, tip: str | None = None) -> dict[str, Any]:
        """The robot description of a URDF's SRS chain, to pass as ``robot=``."""
        return self._call(requests.import_urdf(text, tip))

    def line(
        self,
        start: EndLike,
        goal: EndLike,
        robot: RobotLike = None,
        waypoints: int | None = None,
        limits: Mapping[str, Any] | None = None,
        duration: float | None = None,
        arm_angle: Mapping[str, Any] | None = None,
        configuration: Mapping[str, int] | None = None,
        time_scaling: str | None = None,
        elbow_constraints: Sequence[Mapping[str, Any]] | None = None,
        allow_partial: bool | None = None,
        **extra: Any,
    ) -> Plan:
        """A straight line from ``start`` to ``goal`` (``POST /v1/trajectories/line``). Members
        left None take the server's defaults; ``extra`` members are sent as they are."""
        body = requests.line_body(
            start,
            goal,
            robot,
            **_line_members(
                waypoints, limits, duration, arm_angle, configuration, time_scaling,
                elbow_constraints, allow_partial, extra,
            ),
        )
        return Plan(self._call(requests.Call("POST", "/v1/trajectories/line", body)), frame_id(body.get("robot")))

    def sequence(
        self,
        start: EndLike,
        segments: Sequence[Mapping[str, Any]],
        robot: RobotLike = None,
        limits: Mapping[str, Any] | None = None,
        sample_time: float | None = None,
        arm_angle: Mapping[str, Any] | None = None,
        elbow_constraints: Sequence[Mapping[str, Any]] | None = None,
        allow_partial: bool | None = None,
        **extra: Any,
    ) -> Plan:
        """PTP, LIN and CIRC segments in a row (``POST /v1/trajectories/sequence``); build them
        with :func:`ptp`, :func:`lin` and :func:`circ` or as dicts."""
        body = requests.sequence_body(
            start,
            segments,
            robot,
            **_sequence_members(limits, sample_time, arm_angle, elbow_constraints, allow_partial, extra),
        )
        return Plan(self._call(requests.Call("POST", "/v1/trajectories/sequence", body)), frame_id(body.get("robot")))

    def stream_line(
        self,
        start: EndLike,
        goal: EndLike,
        robot: RobotLike = None,
        waypoints: int | None = None,
        limits: Mapping[str, Any] | None = None,
        duration: float | None = None,
        arm_angle: Mapping[str, Any] | None = None,
        configuration: Mapping[str, int] | None = None,
        time_scaling: str | None = None,
        elbow_constraints: Sequence[Mapping[str, Any]] | None = None,
        allow_partial: bool | None = None,
        pace: str = "immediate",
        **extra: Any,
    ) -> PlanStream:
        """The line of :meth:`line`, its waypoints streamed over the WebSocket as they are sent
        (``pace="realtime"``: at the plan's own times). Iterate it for :class:`Waypoint` objects;
        closing it (or leaving its ``with`` block) before the end cancels the plan on the
        server. Raises :class:`PlanningError` here if the plan is refused."""
        body = requests.line_body(
            start,
            goal,
            robot,
            **_line_members(
                waypoints, limits, duration, arm_angle, configuration, time_scaling,
                elbow_constraints, allow_partial, extra,
            ),
        )
        return PlanStream(websocket_url(self.base_url), "line", body, pace, self.timeout)

    def stream_sequence(
        self,
        start: EndLike,
        segments: Sequence[Mapping[str, Any]],
        robot: RobotLike = None,
        limits: Mapping[str, Any] | None = None,
        sample_time: float | None = None,
        arm_angle: Mapping[str, Any] | None = None,
        elbow_constraints: Sequence[Mapping[str, Any]] | None = None,
        allow_partial: bool | None = None,
        pace: str = "immediate",
        **extra: Any,
    ) -> PlanStream:
        """The sequence of :meth:`sequence`, streamed as :meth:`stream_line` streams a line."""
        body = requests.sequence_body(
            start,
            segments,
            robot,
            **_sequence_members(limits, sample_time, arm_angle, elbow_constraints, allow_partial, extra),
        )
        return PlanStream(websocket_url(self.base_url), "sequence", body, pace, self.timeout)


class AsyncClient:
    """The asyncio twin of :class:`Client`: the same methods, awaited (``async with``)."""

    def __init__(self, base_url: str, timeout: float = DEFAULT_TIMEOUT, **httpx_options: Any) -> None:
        self.base_url = base_url.rstrip("/")
        self.timeout = timeout
        self._http = httpx.AsyncClient(base_url=self.base_url, timeout=timeout, **httpx_options)

    async def __aenter__(self) -> AsyncClient:
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.close()

    async def close(self) -> None:
        """Close the connections."""
        await self._http.aclose()

    async def _call(self, call: requests.Call) -> Any:
        return _answer(
            await self._http.request(
                call.method, call.path, json=call.json, content=call.content, params=call.params
            )
        )

    async def health(self) -> dict[str, Any]:
        """``GET /healthz``."""
        return await self._call(requests.Call("GET", "/healthz"))

    async def fk(self, joints: Sequence[float], robot: RobotLike = None) -> FkResult:
        """As :meth:`Client.fk`."""
        return FkResult.from_json(await self._call(requests.fk(joints, robot)))

    async def ik(
        self,
        pose: PoseLike,
        robot: RobotLike = None,
        arm_angle: float | None = None,
        seed: Sequence[float] | None = None,
        configuration: Mapping[str, int] | None = None,
        elbow_constraints: Sequence[Mapping[str, Any]] | None = None,
    ) -> IkResult:
        """As :meth:`Client.ik`."""
        return IkResult.from_json(
            await self._call(requests.ik(pose, robot, arm_angle, seed, configuration, elbow_constraints))
        )

    async def feasible(
        self,
        pose: PoseLike,
        robot: RobotLike = None,
        configuration: Mapping[str, int] | None = None,
        elbow_constraints: Sequence[Mapping[str, Any]] | None = None,
    ) -> dict[str, Any]:
        """As :meth:`Client.feasible`."""
        return await self._call(requests.feasible(pose, robot, configuration, elbow_constraints))

    async def robots(self) -> list[dict[str, Any]]:
        """As :meth:`Client.robots`."""
        return list((await self._call(requests.Call("GET", "/v1/robots")))["robots"])

    async def robot(self, name: str) -> dict[str, Any]:
        """As :meth:`Client.robot`."""
        return await self._call(requests.Call("GET", f"/v1/robots/{name}"))

    async def import_urdf(self, text: str, tip: str | None = None) -> dict[str, Any]:
        """As :meth:`Client.import_urdf`."""
        return await self._call(requests.import_urdf(text, tip))

    async def line(
        self,
        start: EndLike,
        goal: EndLike,
        robot: RobotLike = None,
        waypoints: int | None = None,
        limits: Mapping[str, Any] | None = None,
        duration: float | None = None,
        arm_angle: Mapping[str, Any] | None = None,
        configuration: Mapping[str, int] | None = None,
        time_scaling: str | None = None,
        elbow_constraints: Sequence[Mapping[str, Any]] | None = None,
        allow_partial: bool | None = None,
        **extra: Any,
    ) -> Plan:
        """As :meth:`Client.line`."""
        body = requests.line_body(
            start,
            goal,
            robot,
            **_line_members(
                waypoints, limits, duration, arm_angle, configuration, time_scaling,
                elbow_constraints, allow_partial, extra,
            ),
        )
        answer = await self._call(requests.Call("POST", "/v1/trajectories/line", body))
        return Plan(answer, frame_id(body.get("robot")))

    async def sequence(
        self,
        start: EndLike,
        segments: Sequence[Mapping[str, Any]],
        robot: RobotLike = None,
        limits: Mapping[str, Any] | None = None,
        sample_time: float | None = None,
        arm_angle: Mapping[str, Any] | None = None,
        elbow_constraints: Sequence[Mapping[str, Any]] | None = None,
        allow_partial: bool | None = None,
        **extra: Any,
    ) -> Plan:
        """As :meth:`Client.sequence`."""
        body = requests.sequence_body(
            start,
            segments,
            robot,
            **_sequence_members(limits, sample_time, arm_angle, elbow_constraints, allow_partial, extra),
        )
        answer = await self._call(requests.Call("POST", "/v1/trajectories/sequence", body))
        return Plan(answer, frame_id(body.get("robot")))

    def stream_line(
        self,
        start: EndLike,
        goal: EndLike,
        robot: RobotLike = None,
        waypoints: int | None = None,
        limits: Mapping[str, Any] | None = None,
        duration: float | None = None,
        arm_angle: Mapping[str, Any] | None = None,
        configuration: Mapping[str, int] | None = None,
        time_scaling: str | None = None,
        elbow_constraints: Sequence[Mapping[str, Any]] | None = None,
        allow_partial: bool | None = None,
        pace: str = "immediate",
        **extra: Any,
    ) -> AsyncPlanStream:
        """As :meth:`Client.stream_line`: ``async with client.stream_line(...) as s: async for w in s``."""
        body = requests.line_body(
            start,
            goal,
            robot,
            **_line_members(
                waypoints, limits, duration, arm_angle, configuration, time_scaling,
                elbow_constraints, allow_partial, extra,
            ),
        )
        return AsyncPlanStream(websocket_url(self.base_url), "line", body, pace, self.timeout)

    def stream_sequence(
        self,
        start: EndLike,
        segments: Sequence[Mapping[str, Any]],
        robot: RobotLike = None,
        limits: Mapping[str, Any] | None = None,
        sample_time: float | None = None,
        arm_angle: Mapping[str, Any] | None = None,
        elbow_constraints: Sequence[Mapping[str, Any]] | None = None,
        allow_partial: bool | None = None,
        pace: str = "immediate",
        **extra: Any,
    ) -> AsyncPlanStream:
        """As :meth:`Client.stream_sequence`."""
        body = requests.sequence_body(
            start,
            segments,
            robot,
            **_sequence_members(limits, sample_time, arm_angle, elbow_constraints, allow_partial, extra),
        )
        return AsyncPlanStream(websocket_url(self.base_url), "sequence", body, pace, self.timeout)

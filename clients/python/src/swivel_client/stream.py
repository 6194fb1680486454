"""Plans streamed over the WebSocket (``/v1/trajectories/stream``): one plan per connection,
its waypoints as they come, a ``cancel`` sent when the stream is closed before its end."""

from __future__ import annotations

import json
import uuid
from contextlib import ExitStack
from typing import Any

from websockets.asyncio.client import ClientConnection as AsyncConnection
from websockets.asyncio.client import connect as async_connect
from websockets.sync.client import ClientConnection, connect

from .errors import PlanningError
from .results import Waypoint

#: The stream's path under the server's base URL.
STREAM_PATH = "/v1/trajectories/stream"
#: Largest message accepted from the server (bytes): a `done` carries a sequence's segments.
MAX_MESSAGE = 16 * 1024 * 1024


def websocket_url(base_url: str) -> str:
    """The stream's ``ws://`` (or ``wss://``) URL under an ``http(s)://`` base URL."""
    if base_url.startswith("https://"):
        return "wss://" + base_url[len("https://") :] + STREAM_PATH
    if base_url.startswith("http://"):
        return "ws://" + base_url[len("http://") :] + STREAM_PATH
    return base_url + STREAM_PATH


def _plan_message(plan_id: str, endpoint: str, body: dict[str, Any], pace: str) -> str:
    return json.dumps({"type": "plan", "id": plan_id, "endpoint": endpoint, "request": body, "pace": pace})


def _refusal(message: dict[str, Any]) -> PlanningError:
    problem = message.get("problem") or {}
    return PlanningError(int(problem.get("status", 422)), problem)


class _State:
    """What a stream has learnt: the `started` message's members, then the `done` message's."""

    def __init__(self) -> None:
        self.id = uuid.uuid4().hex
        self.started: dict[str, Any] = {}
        self.done: dict[str, Any] | None = None
        self.cancelled = False
        self.finished = False

    def start(self, message: dict[str, Any]) -> None:
        if message.get("type") == "error":
            self.finished = True
            raise _refusal(message)
        if message.get("type") != "started":
            raise RuntimeError(f"expected `started`, the server sent {message.get('type')!r}")
        self.started = message

    def next(self, message: dict[str, Any]) -> Waypoint | None:
        """The waypoint in ``message``, or None once the plan is over (raises if it failed)."""
        kind = message.get("type")
        if kind == "waypoint":
            return Waypoint.from_json(message)
        self.finished = True
        if kind == "done":
            self.done = message
            return None
        if kind == "cancelled":
            self.cancelled = True
            return None
        raise _refusal(message)


class _Members:
    """The plan's members, read from its `started` and `done` messages."""

    _state: _State

    @property
    def id(self) -> str:
        """The plan's id on the socket."""
        return self._state.id

    @property
    def duration(self) -> float:
        """The plan's duration (s)."""
        return float(self._state.started["duration"])

    @property
    def waypoints(self) -> int:
        """How many waypoints the server sends."""
        return int(self._state.started["waypoints"])

    @property
    def joint_names(self) -> list[str]:
        """The robot's joint names."""
        return list(self._state.started["joint_names"])

    @property
    def fraction(self) -> float:
        """How far the plan goes (1.0, or less for a partial plan)."""
        return float(self._state.started["fraction"])

    @property
    def failure(self) -> dict[str, Any] | None:
        """The problem a partial plan stops at."""
        return self._state.started.get("failure")

    @property
    def summary(self) -> dict[str, Any] | None:
        """The plan's figures of merit, once every waypoint has come (None before)."""
        return None if self._state.done is None else dict(self._state.done["summary"])

    @property
    def cancelled(self) -> bool:
        """Whether the server confirmed that it cancelled the plan."""
        return self._state.cancelled


class PlanStream(_Members):
    """A plan's waypoints as the WebSocket brings them: an iterator of :class:`Waypoint`.

    The plan is sent when the stream is made; a refusal raises :class:`PlanningError` then.
    :meth:`close` (or leaving a ``with`` block) before the last waypoint cancels the plan on
    the server and waits for its confirmation (:attr:`cancelled`).
    """

    def __init__(self, url: str, endpoint: str, body: dict[str, Any], pace: str, timeout: float) -> None:
        self._state = _State()
        self._timeout = timeout
        # The connection is entered as its context manager (websockets' own way to own one)
        # and left when the stream closes.
        self._stack = ExitStack()
        self._ws: ClientConnection = self._stack.enter_context(
            connect(url, open_timeout=timeout, max_size=MAX_MESSAGE)
        )
        try:
            self._ws.send(_plan_message(self._state.id, endpoint, body, pace))
            self._state.start(self._recv())
        except BaseException:
            self._stack.close()
            raise

    def _recv(self) -> dict[str, Any]:
        return json.loads(self._ws.recv(timeout=self._timeout))

    def __iter__(self) -> PlanStream:
        return self

    def __next__(self) -> Waypoint:
        if self._state.finished:
            raise StopIteration
        try:
            waypoint = self._state.next(self._recv())
        except BaseException:
            self._stack.close()
            raise
        if waypoint is None:
            self._stack.close()
            raise StopIteration
        return waypoint

    def close(self) -> None:
        """Cancel the plan if it is not over, and close the connection."""
        try:
            if not self._state.finished:
                self._ws.send(json.dumps({"type": "cancel", "id": self._state.id}))
                while not self._state.finished:
                    self._state.next(self._recv())
        finally:
            self._stack.close()

    def __enter__(self) -> PlanStream:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class AsyncPlanStream(_Members):
    """The asyncio twin of :class:`PlanStream`: ``async with`` sends the plan, ``async for``
    yields its waypoints, ``aclose()`` (or leaving the block early) cancels it."""

    def __init__(self, url: str, endpoint: str, body: dict[str, Any], pace: str, timeout: float) -> None:
        self._state = _State()
        self._url = url
        self._message = _plan_message(self._state.id, endpoint, body, pace)
        self._timeout = timeout
        self._ws: AsyncConnection | None = None

    async def start(self) -> AsyncPlanStream:
        """Connect and send the plan; raises :class:`PlanningError` if it is refused."""
        if self._ws is None:
            self._ws = await async_connect(self._url, open_timeout=self._timeout, max_size=MAX_MESSAGE)
            try:
                await self._ws.send(self._message)
                self._state.start(await self._recv())
            except BaseException:
                await self._ws.close()
                raise
        return self

    async def _recv(self) -> dict[str, Any]:
        assert self._ws is not None
        return json.loads(await self._ws.recv())

    def __aiter__(self) -> AsyncPlanStream:
        return self

    async def __anext__(self) -> Waypoint:
        await self.start()
        assert self._ws is not None
        if self._state.finished:
            raise StopAsyncIteration
        try:
            waypoint = self._state.next(await self._recv())
        except BaseException:
            await self._ws.close()
            raise
        if waypoint is None:
            await self._ws.close()
            raise StopAsyncIteration
        return waypoint

    async def aclose(self) -> None:
        """Cancel the plan if it is not over, and close the connection."""
        if self._ws is None:
            return
        try:
            if not self._state.finished:
                await self._ws.send(json.dumps({"type": "cancel", "id": self._state.id}))
                while not self._state.finished:
                    self._state.next(await self._recv())
        finally:
            await self._ws.close()

    async def __aenter__(self) -> AsyncPlanStream:
        return await self.start()

    async def __aexit__(self, *exc: object) -> None:
        await self.aclose()

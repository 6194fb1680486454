"""The error a refused request raises."""

from __future__ import annotations

from typing import Any


class PlanningError(Exception):
    """The server refused the request: an RFC 9457 problem (``application/problem+json``).

    ``status`` is the HTTP status (or, over the WebSocket, the problem's), ``code`` the
    problem's machine-readable ``code`` (``band_closed``, ``out_of_reach``, ...) or, for a
    problem without one, the last part of its ``type`` (``invalid-request``,
    ``malformed-document``), and ``problem`` the whole document, with its extension members
    (``waypoint``, ``s``, ``segment``, ``blocking_joints``, ``errors``, ...). The message is the
    problem's ``detail``.
    """

    def __init__(self, status: int, problem: dict[str, Any]) -> None:
        self.status = status
        self.problem = problem
        kind = str(problem.get("type", ""))
        self.code: str = str(problem.get("code") or kind.rsplit(":", 1)[-1])
        super().__init__(str(problem.get("detail", problem.get("title", f"HTTP {status}"))))

    @property
    def detail(self) -> str:
        """The problem's ``detail``."""
        return str(self.problem.get("detail", ""))

    @property
    def errors(self) -> list[dict[str, str]]:
        """The offending members of the request (``pointer``, ``message``), if any."""
        return list(self.problem.get("errors", []))

    def __repr__(self) -> str:
        return f"PlanningError(status={self.status}, code={self.code!r}, detail={self.detail!r})"

"""What the server answers, as Python objects with numpy arrays; each keeps its JSON as ``raw``."""

from __future__ import annotations

import csv
import io
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np


class Quaternion(NamedTuple):
    """A unit quaternion (w >= 0 in answers)."""

    w: float
    x: float
    y: float
    z: float

    def as_dict(self) -> dict[str, float]:
        """As the server's ``{"w", "x", "y", "z"}``."""
        return {"w": self.w, "x": self.x, "y": self.y, "z": self.z}


def _quaternion(q: dict[str, float]) -> Quaternion:
    return Quaternion(q["w"], q["x"], q["y"], q["z"])


@dataclass(frozen=True)
class FkResult:
    """Forward kinematics of one joint vector (``POST /v1/fk``).

    ``position`` (3, m) and ``rotation`` (3x3, row-major) are the TCP's in the world,
    ``quaternion`` the same orientation, ``arm_angle`` psi (rad; None when the arm is
    stretched), ``configuration`` the signs ``{"shoulder", "elbow", "wrist"}`` and ``points``
    the shoulder, elbow, wrist and flange (3 each, m). ``pose`` is the answer's pose as a dict,
    a valid goal as it is (it carries both rotation and quaternion, which agree).
    """

    position: np.ndarray
    rotation: np.ndarray
    quaternion: Quaternion
    arm_angle: float | None
    configuration: dict[str, int]
    points: dict[str, np.ndarray]
    jacobian: np.ndarray
    manipulability: float
    within_limits: bool
    raw: dict[str, Any] = field(repr=False)

    @classmethod
    def from_json(cls, j: dict[str, Any]) -> FkResult:
        p = j["pose"]
        return cls(
            position=np.asarray(p["position"], dtype=float),
            rotation=np.asarray(p["rotation"], dtype=float),
            quaternion=_quaternion(p["quaternion"]),
            arm_angle=j.get("arm_angle"),
            configuration=dict(j["configuration"]),
            points={k: np.asarray(v, dtype=float) for k, v in j["points"].items()},
            jacobian=np.asarray(j["jacobian"], dtype=float),
            manipulability=float(j["manipulability"]),
            within_limits=bool(j["within_limits"]),
            raw=j,
        )

    @property
    def pose(self) -> dict[str, Any]:
        """The pose as the server wrote it: ``position``, ``rotation``, ``quaternion``."""
        return dict(self.raw["pose"])

    @property
    def matrix(self) -> np.ndarray:
        """The pose as a 4x4 homogeneous matrix."""
        m = np.eye(4)
        m[:3, :3] = self.rotation
        m[:3, 3] = self.position
        return m


@dataclass(frozen=True)
class IkSolution:
    """One inverse-kinematics solution."""

    configuration: dict[str, int]
    arm_angle: float
    joints: np.ndarray
    within_limits: bool
    distance: float | None
    raw: dict[str, Any] = field(repr=False)

    @classmethod
    def from_json(cls, j: dict[str, Any]) -> IkSolution:
        return cls(
            configuration=dict(j["configuration"]),
            arm_angle=float(j["arm_angle"]),
            joints=np.asarray(j["joints"], dtype=float),
            within_limits=bool(j["within_limits"]),
            distance=j.get("distance"),
            raw=j,
        )


@dataclass(frozen=True)
class IkResult:
    """Inverse kinematics (``POST /v1/ik``): the solutions (with a ``seed``, the within-limits
    ones nearest first), and why there are none (``reason``) when the pose is unreachable."""

    solutions: list[IkSolution]
    reason: dict[str, Any] | None
    warnings: list[str]
    raw: dict[str, Any] = field(repr=False)

    @classmethod
    def from_json(cls, j: dict[str, Any]) -> IkResult:
        return cls(
            solutions=[IkSolution.from_json(s) for s in j["solutions"]],
            reason=j.get("reason"),
            warnings=list(j.get("warnings") or []),
            raw=j,
        )

    def __len__(self) -> int:
        return len(self.solutions)

    def __iter__(self) -> Iterator[IkSolution]:
        return iter(self.solutions)

    def __getitem__(self, i: int) -> IkSolution:
        return self.solutions[i]


@dataclass(frozen=True)
class Waypoint:
    """One waypoint of a plan as the WebSocket streams it (the members of a REST waypoint)."""

    index: int
    t: float
    s: float
    joints: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    arm_angle: float
    segment: int | None
    raw: dict[str, Any] = field(repr=False)

    @classmethod
    def from_json(cls, j: dict[str, Any]) -> Waypoint:
        return cls(
            index=int(j["index"]),
            t=float(j["t"]),
            s=float(j["s"]),
            joints=np.asarray(j["joints"], dtype=float),
            velocities=np.asarray(j["velocities"], dtype=float),
            accelerations=np.asarray(j["accelerations"], dtype=float),
            arm_angle=float(j["arm_angle"]),
            segment=j.get("segment"),
            raw=j,
        )


def ros_time(t: float) -> dict[str, int]:
    """``t`` seconds (>= 0) as ROS's ``{sec, nanosec}``, to the nearest nanosecond."""
    total = int(round(t * 1e9))
    return {"sec": total // 1_000_000_000, "nanosec": total % 1_000_000_000}


#: The server's CSV columns (``Accept: text/csv``); a sequence's add ``segment``.
CSV_COLUMNS = (
    ["t", "s"]
    + [f"q{i}" for i in range(1, 8)]
    + [f"dq{i}" for i in range(1, 8)]
    + [f"ddq{i}" for i in range(1, 8)]
    + ["x", "y", "z", "qw", "qx", "qy", "qz", "psi"]
)


class Plan:
    """A planned trajectory (``POST /v1/trajectories/line`` or ``/sequence``).

    Arrays, one row per waypoint: ``t`` (n, s), ``s`` (n, the path parameter; a sequence's is
    each segment's own), ``joints``, ``velocities``, ``accelerations`` (n x 7, rad, rad/s,
    rad/s^2), ``arm_angle`` (n, rad), ``positions`` (n x 3, the TCP's, m), ``segment`` (n,
    a sequence's; None for a line). ``joint_names``, ``duration`` (s), ``summary`` (dict),
    ``warnings``, ``fraction`` (1.0, or how far a partial plan goes) and ``failure`` (the
    problem a partial plan stops at, else None), ``configuration``, ``segments`` (a
    sequence's), and the JSON answer as ``raw``.
    """

    def __init__(self, raw: dict[str, Any], frame_id: str = "base") -> None:
        self.raw = raw
        self.frame_id = frame_id
        w = raw["waypoints"]
        self.t = np.array([p["t"] for p in w], dtype=float)
        self.s = np.array([p["s"] for p in w], dtype=float)
        self.joints = np.array([p["joints"] for p in w], dtype=float).reshape(len(w), 7)
        self.velocities = np.array([p["velocities"] for p in w], dtype=float).reshape(len(w), 7)
        self.accelerations = np.array([p["accelerations"] for p in w], dtype=float).reshape(len(w), 7)
        self.arm_angle = np.array([p["arm_angle"] for p in w], dtype=float)
        self.positions = np.array([p["pose"]["position"] for p in w], dtype=float).reshape(len(w), 3)
        self.segment: np.ndarray | None = (
            np.array([p["segment"] for p in w], dtype=int) if w and "segment" in w[0] else None
        )
        self.joint_names: list[str] = list(raw["joint_names"])
        self.duration: float = float(raw["duration"])
        self.summary: dict[str, Any] = dict(raw["summary"])
        self.warnings: list[str] = list(raw.get("warnings") or [])
        self.fraction: float = float(raw.get("fraction", 1.0))
        self.failure: dict[str, Any] | None = raw.get("failure")
        self.configuration: dict[str, int] = dict(raw["configuration"])
        self.segments: list[dict[str, Any]] | None = raw.get("segments")

    def __len__(self) -> int:
        return len(self.t)

    def __repr__(self) -> str:
        return f"Plan({len(self)} waypoints, {self.duration:.3f} s, fraction {self.fraction})"

    @property
    def partial(self) -> bool:
        """Whether the plan stops short of the goal (``allow_partial``)."""
        return self.failure is not None

    def to_joint_trajectory(self, frame_id: str | None = None) -> dict[str, Any]:
        """The plan as ROS 2 ``trajectory_msgs/msg/JointTrajectory`` (as a dict), as the server
        writes it with ``format: "joint_trajectory"``: a header stamped zero in ``frame_id``
        (default: the frame the poses are in, ``base`` or ``world``), the joint names, and one
        point per waypoint with positions, velocities, accelerations and ``time_from_start``."""
        return {
            "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": frame_id or self.frame_id},
            "joint_names": list(self.joint_names),
            "points": [
                {
                    "positions": self.joints[k].tolist(),
                    "velocities": self.velocities[k].tolist(),
                    "accelerations": self.accelerations[k].tolist(),
                    "time_from_start": ros_time(float(self.t[k])),
                }
                for k in range(len(self))
            ],
        }

    def to_csv(self, path: str | None = None) -> str:
        """The plan as CSV in the server's columns (``t, s, q1..q7, dq1..dq7, ddq1..ddq7, x, y,
        z, qw, qx, qy, qz, psi``, and ``segment`` for a sequence), numbers in their shortest
        round-trip form; written to ``path`` too if given."""
        out = io.StringIO()
        writer = csv.writer(out, lineterminator="\n")
        sequence = self.segment is not None
        writer.writerow(CSV_COLUMNS + (["segment"] if sequence else []))
        for k, p in enumerate(self.raw["waypoints"]):
            q = p["pose"]["quaternion"]
            row = (
                [p["t"], p["s"]]
                + list(p["joints"])
                + list(p["velocities"])
                + list(p["accelerations"])
                + list(p["pose"]["position"])
                + [q["w"], q["x"], q["y"], q["z"], p["arm_angle"]]
            )
            cells = [repr(float(x)) for x in row]
            if sequence:
                cells.append(str(int(p["segment"])))
            writer.writerow(cells)
        text = out.getvalue()
        if path is not None:
            with open(path, "w", encoding="utf-8") as f:
                f.write(text)
        return text

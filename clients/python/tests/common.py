"""Fixtures shared by the tests: the poses, lines and the iiwa14 pick and place, and an
independent forward kinematics of the LWA's DH model (table 3.1), written from the thesis'
parameters and not from the server's code."""

from __future__ import annotations

import math
import pathlib

import numpy as np

from swivel_client import DOWN, lin, ptp

#: The repository's test fixtures (URDFs).
REPO_DATA = pathlib.Path(__file__).resolve().parents[3] / "tests" / "data"

I3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
#: The thesis' X line (section 5.3): 0.4 m along -x at y = -0.6, z = 0.3.
X_START = {"position": [0.2, -0.6, 0.3], "rotation": I3}
X_GOAL = {"position": [-0.2, -0.6, 0.3], "rotation": I3}
DEG = math.pi / 180
#: The iiwa14's home: A2 30 deg, A4 -60 deg, A6 45 deg.
IIWA_HOME = [0.0, 30 * DEG, 0.0, -60 * DEG, 0.0, 45 * DEG, 0.0]


def pick_and_place() -> list[dict]:
    """The iiwa14 pick and place: PTP above the pick, LIN down 0.15 m and up, PTP above the
    place, LIN down; tool pointing down."""
    above_pick, pick = [0.55, 0.2, 0.35], [0.55, 0.2, 0.2]
    above_place, place = [0.45, -0.35, 0.40], [0.45, -0.35, 0.25]
    at = lambda p: {"position": p, "quaternion": DOWN}  # noqa: E731
    return [ptp(at(above_pick)), lin(at(pick)), lin(at(above_pick)), ptp(at(above_place)), lin(at(place))]


#: The LWA's DH parameters (table 3.1): T(i-1, i) = Rz(q_i) Tz(d_i) Rx(alpha_i).
LWA_D = [0.3, 0.0, 0.328, 0.0, 0.323, 0.0, 0.0824]
LWA_ALPHA = [-math.pi / 2, math.pi / 2, -math.pi / 2, math.pi / 2, -math.pi / 2, math.pi / 2, 0.0]


def lwa_fk(q: list[float]) -> np.ndarray:
    """The flange's 4x4 pose in the base frame by the product of the DH transforms."""
    t = np.eye(4)
    for qi, d, alpha in zip(q, LWA_D, LWA_ALPHA):
        c, s = math.cos(qi), math.sin(qi)
        rz = np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
        tz = np.eye(4)
        tz[2, 3] = d
        ca, sa = math.cos(alpha), math.sin(alpha)
        rx = np.array([[1, 0, 0, 0], [0, ca, -sa, 0], [0, sa, ca, 0], [0, 0, 0, 1]])
        t = t @ rz @ tz @ rx
    return t


def quaternion_matrix(w: float, x: float, y: float, z: float) -> np.ndarray:
    """The rotation matrix of a unit quaternion."""
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )

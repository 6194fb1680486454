"""Plan the iiwa14 pick and place and print its duration.

    SWIVEL_URL=http://127.0.0.1:8080 python examples/pick_and_place.py

From the arm's home, a PTP above the pick, down 15 cm and up again in straight lines, a PTP
above the place and down; the tool points down throughout, every joint accelerates at most
3 rad/s^2 (and moves at most at the iiwa14's own speeds). The plan is saved as a ROS 2
JointTrajectory (JSON) and as CSV beside the script's working directory.
"""

import json
import math
import os

from swivel_client import DOWN, Client, PlanningError, lin, ptp

DEG = math.pi / 180
HOME = [0.0, 30 * DEG, 0.0, -60 * DEG, 0.0, 45 * DEG, 0.0]


def at(x: float, y: float, z: float) -> dict:
    return {"position": [x, y, z], "quaternion": DOWN}


def main() -> None:
    with Client(os.environ.get("SWIVEL_URL", "http://127.0.0.1:8080")) as swivel:
        try:
            plan = swivel.sequence(
                start=HOME,
                robot="iiwa14",
                segments=[
                    ptp(at(0.55, 0.2, 0.35)),
                    lin(at(0.55, 0.2, 0.20)),
                    lin(at(0.55, 0.2, 0.35)),
                    ptp(at(0.45, -0.35, 0.40)),
                    lin(at(0.45, -0.35, 0.25)),
                ],
                limits={"joint_acceleration": [3.0] * 7},
            )
        except PlanningError as e:
            raise SystemExit(f"refused ({e.status} {e.code}): {e}")
        print(f"{len(plan)} waypoints, duration {plan.duration:.4f} s")
        for k, segment in enumerate(plan.segments or []):
            print(f"  segment {k} {segment['type']}: {segment['start_time']:.3f} to {segment['end_time']:.3f} s")
        with open("pick_and_place.joint_trajectory.json", "w") as f:
            json.dump(plan.to_joint_trajectory(), f)
        plan.to_csv("pick_and_place.csv")


if __name__ == "__main__":
    main()

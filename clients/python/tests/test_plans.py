"""Lines and sequences as Plan objects: their arrays, the JointTrajectory and CSV exports
against the server's own, limits, partial plans and refusals."""

from __future__ import annotations

import csv
import io

import httpx
import numpy as np
import pytest
from common import IIWA_HOME, X_GOAL, X_START, pick_and_place

from swivel_client import CSV_COLUMNS, Client, PlanningError, lin, ptp

ACCELERATION = [3.0] * 7


def post(server_url: str, path: str, body: dict, accept: str = "application/json") -> httpx.Response:
    r = httpx.post(server_url + path, json=body, headers={"accept": accept}, timeout=60)
    assert r.status_code == 200, r.text
    return r


def test_a_line_is_arrays_of_its_waypoints(client: Client) -> None:
    plan = client.line(X_START, X_GOAL, waypoints=50)
    assert len(plan) == 50
    assert plan.joints.shape == plan.velocities.shape == plan.accelerations.shape == (50, 7)
    assert plan.t[0] == 0.0 and plan.t[-1] == pytest.approx(plan.duration)
    assert np.all(np.diff(plan.t) > 0)
    assert plan.s[0] == 0.0 and plan.s[-1] == 1.0
    assert plan.segment is None and plan.fraction == 1.0 and not plan.partial
    assert plan.joint_names == [f"joint_{i}" for i in range(1, 8)]
    np.testing.assert_array_equal(plan.joints[7], plan.raw["waypoints"][7]["joints"])
    # The ends are the poses asked for.
    np.testing.assert_allclose(client.fk(plan.joints[0]).position, X_START["position"], atol=1e-9)
    np.testing.assert_allclose(client.fk(plan.joints[-1]).position, X_GOAL["position"], atol=1e-9)


def test_a_line_from_joints_to_a_matrix(client: Client) -> None:
    goal = client.fk(IIWA_HOME, robot="iiwa14").matrix
    goal[2, 3] -= 0.1
    plan = client.line(IIWA_HOME, goal, robot="iiwa14")
    np.testing.assert_array_equal(plan.joints[0], IIWA_HOME)
    np.testing.assert_allclose(client.fk(plan.joints[-1], robot="iiwa14").matrix, goal, atol=1e-9)
    assert plan.joint_names[0] == "A1"


def test_velocities_are_the_derivative_of_the_joints(client: Client) -> None:
    plan = client.line(X_START, X_GOAL, waypoints=2000)
    central = (plan.joints[2:] - plan.joints[:-2]) / (plan.t[2:] - plan.t[:-2])[:, None]
    np.testing.assert_allclose(central, plan.velocities[1:-1], atol=2e-3 * np.abs(plan.velocities).max())


@pytest.mark.parametrize("robot", [None, {"model": "lwa", "base": {"position": [0, 0, 0.5], "rotation": np.eye(3)}}])
def test_the_joint_trajectory_is_the_servers(client: Client, server_url: str, robot: dict | None) -> None:
    start = {"position": [0.2, -0.6, 0.3 + (0.5 if robot else 0.0)], "rotation": X_START["rotation"]}
    goal = {"position": [-0.2, -0.6, 0.3 + (0.5 if robot else 0.0)], "rotation": X_GOAL["rotation"]}
    plan = client.line(start, goal, robot=robot, waypoints=30)
    body = {"start": start, "goal": goal, "waypoints": 30, "format": "joint_trajectory"}
    if robot:
        body["robot"] = {"model": "lwa", "base": {"position": [0, 0, 0.5], "rotation": np.eye(3).tolist()}}
    server = post(server_url, "/v1/trajectories/line", body).json()
    mine = plan.to_joint_trajectory()
    assert mine == server
    assert server["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": "world" if robot else "base"}


def csv_rows(text: str) -> list[list[float]]:
    return [[float(x) for x in row] for row in list(csv.reader(io.StringIO(text)))[1:]]


def test_the_csv_has_the_servers_numbers(client: Client, server_url: str) -> None:
    plan = client.line(X_START, X_GOAL, waypoints=40)
    server = post(server_url, "/v1/trajectories/line", {"start": X_START, "goal": X_GOAL, "waypoints": 40}, "text/csv")
    mine = plan.to_csv()
    assert mine.splitlines()[0] == server.text.splitlines()[0] == ",".join(CSV_COLUMNS)
    assert csv_rows(mine) == csv_rows(server.text)


def test_the_iiwa14_pick_and_place_keeps_its_limits(client: Client, server_url: str) -> None:
    limits = {"joint_acceleration": ACCELERATION}
    plan = client.sequence(start=IIWA_HOME, segments=pick_and_place(), robot="iiwa14", limits=limits)
    assert plan.segment is not None
    assert plan.segment[0] == 0 and plan.segment[-1] == 4 and np.all(np.diff(plan.segment) >= 0)
    assert len(plan.segments or []) == 5
    speeds = np.array(client.robot("iiwa14")["joint_velocity_limits"])
    assert np.all(np.abs(plan.velocities) <= speeds * (1 + 1e-9))
    assert np.all(np.abs(plan.accelerations) <= np.array(ACCELERATION) * (1 + 1e-9))
    np.testing.assert_array_equal(plan.joints[0], IIWA_HOME)
    # Its CSV and JointTrajectory are the server's too.
    body = {"start": {"joints": IIWA_HOME}, "segments": pick_and_place(), "robot": {"model": "iiwa14"}, "limits": limits}
    assert csv_rows(plan.to_csv()) == csv_rows(post(server_url, "/v1/trajectories/sequence", body, "text/csv").text)
    server = post(server_url, "/v1/trajectories/sequence", {**body, "format": "joint_trajectory"}).json()
    assert plan.to_joint_trajectory() == server


def test_sequence_limits_are_sent(client: Client) -> None:
    slow = client.sequence(
        start=IIWA_HOME, segments=pick_and_place()[:2], robot="iiwa14",
        limits={"joint_acceleration": ACCELERATION, "joint_velocity": [0.3] * 7},
    )
    assert np.abs(slow.velocities).max() <= 0.3 * (1 + 1e-9)
    fast = client.sequence(
        start=IIWA_HOME, segments=pick_and_place()[:2], robot="iiwa14", limits={"joint_acceleration": ACCELERATION}
    )
    assert slow.duration > fast.duration


def test_a_fk_pose_and_a_matrix_are_goals_of_a_segment(client: Client) -> None:
    goal = client.fk([0.1, 0.5, 0.0, -1.2, 0.0, 0.9, 0.0], robot="iiwa14")
    down = goal.matrix.copy()
    down[2, 3] -= 0.05
    plan = client.sequence(
        start=IIWA_HOME, segments=[ptp(goal), lin(down)], robot="iiwa14", limits={"joint_acceleration": ACCELERATION}
    )
    np.testing.assert_allclose(client.fk(plan.joints[-1], robot="iiwa14").matrix, down, atol=1e-9)


def test_a_partial_plan_says_how_far_and_why(client: Client) -> None:
    far = {"position": [0.2, -0.9, 0.3], "rotation": X_START["rotation"]}
    near = {"position": [0.2, -0.3, 0.3], "rotation": X_START["rotation"]}
    plan = client.line(near, far, allow_partial=True)
    assert plan.partial and 0 < plan.fraction < 1
    assert plan.failure is not None and plan.failure["code"] == "out_of_reach"
    assert plan.s[-1] == pytest.approx(plan.fraction)


def test_a_refused_line_raises_planning_error(client: Client) -> None:
    far = {"position": [0.2, -0.9, 0.3], "rotation": X_START["rotation"]}
    near = {"position": [0.2, -0.3, 0.3], "rotation": X_START["rotation"]}
    with pytest.raises(PlanningError) as e:
        client.line(near, far)
    assert e.value.status == 422 and e.value.code == "out_of_reach"
    assert isinstance(e.value.problem["waypoint"], int) and 0 < e.value.problem["s"] < 1
    assert str(e.value) == e.value.problem["detail"]


def test_an_invalid_segment_points_into_the_request(client: Client) -> None:
    with pytest.raises(PlanningError) as e:
        client.sequence(start=IIWA_HOME, segments=[], robot="iiwa14", limits={"joint_acceleration": ACCELERATION})
    assert e.value.status == 422 and e.value.errors[0]["pointer"] == "/segments"

"""fk, ik, feasible, robots and the URDF import against the real server."""

from __future__ import annotations

import numpy as np
import pytest
from common import REPO_DATA, lwa_fk, quaternion_matrix

from swivel_client import Client, PlanningError

RNG = np.random.default_rng(20261218)
#: Joint vectors inside the LWA's table 5.1 limits (q2 within +-123 deg, q4 +-125, q6 +-170).
SAMPLES = [RNG.uniform(-1.0, 1.0, 7) * np.array([3.0, 2.1, 3.0, 2.1, 3.0, 2.9, 2.9]) for _ in range(5)]


@pytest.mark.parametrize("q", SAMPLES, ids=lambda q: "q0=%.3f" % q[0])
def test_fk_is_the_product_of_the_dh_transforms(client: Client, q: np.ndarray) -> None:
    fk = client.fk(q)
    truth = lwa_fk(list(q))
    np.testing.assert_allclose(fk.position, truth[:3, 3], atol=1e-12)
    np.testing.assert_allclose(fk.rotation, truth[:3, :3], atol=1e-12)
    np.testing.assert_allclose(fk.matrix, truth, atol=1e-12)
    np.testing.assert_allclose(fk.points["flange"], truth[:3, 3], atol=1e-12)
    np.testing.assert_allclose(quaternion_matrix(*fk.quaternion), fk.rotation, atol=1e-12)
    assert fk.quaternion.w >= 0
    assert fk.jacobian.shape == (6, 7)
    signs = {k: 1 if v >= 0 else -1 for k, v in zip(["shoulder", "elbow", "wrist"], q[[1, 3, 5]])}
    assert fk.configuration == signs


def test_fk_of_the_iiwa14_at_zero_is_the_stretched_arm(client: Client) -> None:
    # 0.36 + 0.42 + 0.40 + 0.126 m straight up (the README's table).
    fk = client.fk(np.zeros(7), robot="iiwa14")
    np.testing.assert_allclose(fk.position, [0.0, 0.0, 1.306], atol=1e-12)
    assert fk.arm_angle is None


def test_a_tool_given_in_the_robot_dict_moves_the_tcp_along_the_flange(client: Client) -> None:
    q = SAMPLES[0]
    flange = client.fk(q, robot="iiwa14")
    tool = {"position": [0.0, 0.0, 0.1], "rotation": np.eye(3)}
    tcp = client.fk(q, robot={"model": "iiwa14", "tool": tool})
    np.testing.assert_allclose(tcp.position, flange.position + flange.rotation @ [0, 0, 0.1], atol=1e-12)


def test_ik_solutions_at_an_arm_angle_reach_the_pose(client: Client) -> None:
    target = client.fk(SAMPLES[1])
    ik = client.ik(target.matrix, arm_angle=0.3)
    assert len(ik) == 8 and ik.reason is None
    for solution in ik:
        assert solution.arm_angle == pytest.approx(0.3, abs=1e-12)
        np.testing.assert_allclose(client.fk(solution.joints).matrix, target.matrix, atol=1e-9)


def test_ik_with_a_seed_answers_the_nearest_first(client: Client) -> None:
    q = SAMPLES[2]
    ik = client.ik(client.fk(q), seed=q)
    distances = [s.distance for s in ik]
    assert distances == sorted(distances)
    np.testing.assert_allclose(ik[0].joints, q, atol=1e-9)
    assert all(s.within_limits for s in ik)


def test_an_fk_pose_is_a_goal_as_it_is(client: Client) -> None:
    # The answer's pose carries both rotation and quaternion (issue 25 point 5).
    fk = client.fk(SAMPLES[3])
    assert set(fk.pose) == {"position", "rotation", "quaternion"}
    by_dict = client.ik(fk.pose, arm_angle=0.0)
    by_matrix = client.ik(fk.matrix, arm_angle=0.0)
    for a, b in zip(by_dict, by_matrix):
        np.testing.assert_allclose(a.joints, b.joints, atol=1e-12)


def test_a_rotation_and_quaternion_that_disagree_are_refused_with_a_pointer(client: Client) -> None:
    fk = client.fk(SAMPLES[3])
    pose = fk.pose
    pose["quaternion"] = {"w": 1.0, "x": 0.0, "y": 0.0, "z": 0.0}
    with pytest.raises(PlanningError) as e:
        client.ik(pose, arm_angle=0.0)
    assert e.value.status == 422
    assert e.value.code == "invalid-request"
    assert e.value.errors[0]["pointer"] == "/pose/quaternion"
    assert str(e.value) == e.value.problem["detail"]


def test_ik_takes_arm_angle_or_seed_not_both(client: Client) -> None:
    with pytest.raises(ValueError):
        client.ik(client.fk(SAMPLES[0]), arm_angle=0.0, seed=SAMPLES[0])


def test_feasible_intervals_hold_within_limits_solutions(client: Client) -> None:
    pose = {"position": [-0.003, 0.3, 0.5], "rotation": np.eye(3)}
    answer = client.feasible(pose)
    first = answer["configurations"][0]
    lo, hi = first["intervals"][0]
    ik = client.ik(pose, arm_angle=(lo + hi) / 2, configuration=first["configuration"])
    assert ik[0].within_limits


def test_robots_lists_the_models_and_one_is_named(client: Client) -> None:
    names = [r["name"] for r in client.robots()]
    assert {"lwa", "lwa-strict", "iiwa7", "iiwa14"} <= set(names)
    iiwa = client.robot("iiwa14")
    assert iiwa["joint_names"] == [f"A{i}" for i in range(1, 8)]
    with pytest.raises(PlanningError) as e:
        client.robot("no-such-arm")
    assert e.value.status == 404


def test_an_imported_urdf_is_the_model_it_describes(client: Client) -> None:
    description = client.import_urdf((REPO_DATA / "iiwa14.urdf").read_text())
    for q in SAMPLES:
        q = np.clip(q, -2.0, 2.0)
        np.testing.assert_allclose(
            client.fk(q, robot=description).matrix, client.fk(q, robot="iiwa14").matrix, atol=1e-9
        )


def test_a_truncated_urdf_is_a_400_with_its_line(client: Client) -> None:
    text = (REPO_DATA / "iiwa14.urdf").read_text()
    with pytest.raises(PlanningError) as e:
        client.import_urdf(text[: len(text) // 2])
    assert e.value.status == 400
    assert e.value.code == "malformed-document"
    assert "line" in str(e.value)


def test_a_refused_request_raises_with_the_problem(client: Client) -> None:
    with pytest.raises(PlanningError) as e:
        client.fk(np.zeros(7), robot="no-such-arm")
    assert e.value.status == 422
    assert e.value.errors[0]["pointer"] == "/robot/model"


def test_transport_failures_raise_httpx_errors() -> None:
    import httpx

    # Port 9 (discard) on loopback: nothing listens there in the test environment.
    with Client("http://127.0.0.1:9", timeout=5) as c, pytest.raises(httpx.TransportError):
        c.health()


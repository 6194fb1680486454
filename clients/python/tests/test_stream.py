"""Plans over the WebSocket: the same numbers as REST, cancelled when closed early; and the
asyncio client."""

from __future__ import annotations

import asyncio

import numpy as np
import pytest
from common import IIWA_HOME, X_GOAL, X_START, pick_and_place

from swivel_client import AsyncClient, Client, PlanningError

LIMITS = {"joint_acceleration": [3.0] * 7}


def stacked(waypoints: list, member: str) -> np.ndarray:
    return np.array([getattr(w, member) for w in waypoints])


def test_a_streamed_line_is_the_rest_plan(client: Client) -> None:
    plan = client.line(X_START, X_GOAL, waypoints=120)
    stream = client.stream_line(X_START, X_GOAL, waypoints=120)
    assert stream.waypoints == 120 and stream.duration == plan.duration
    waypoints = list(stream)
    for member in ["t", "s", "joints", "velocities", "accelerations"]:
        np.testing.assert_array_equal(stacked(waypoints, member), getattr(plan, member))
    assert stream.summary == plan.summary and not stream.cancelled


def test_a_streamed_sequence_is_the_rest_plan(client: Client) -> None:
    plan = client.sequence(start=IIWA_HOME, segments=pick_and_place(), robot="iiwa14", limits=LIMITS)
    with client.stream_sequence(start=IIWA_HOME, segments=pick_and_place(), robot="iiwa14", limits=LIMITS) as stream:
        waypoints = list(stream)
    assert len(waypoints) == len(plan)
    np.testing.assert_array_equal(stacked(waypoints, "joints"), plan.joints)
    np.testing.assert_array_equal(stacked(waypoints, "accelerations"), plan.accelerations)
    np.testing.assert_array_equal(np.array([w.segment for w in waypoints]), plan.segment)


def test_closing_a_stream_cancels_the_plan(client: Client) -> None:
    stream = client.stream_line(X_START, X_GOAL, waypoints=5000, duration=50.0, pace="realtime")
    first = [w for _, w in zip(range(3), stream)]
    assert [w.index for w in first] == [0, 1, 2]
    stream.close()
    assert stream.cancelled and stream.summary is None
    # The socket's plan is gone: the iterator is over.
    assert list(stream) == []


def test_a_refused_stream_raises_at_once(client: Client) -> None:
    far = {"position": [0.2, -0.9, 0.3], "rotation": X_START["rotation"]}
    with pytest.raises(PlanningError) as e:
        client.stream_line(X_START, far)
    assert e.value.code == "out_of_reach" and e.value.status == 422


def test_the_async_client_answers_as_the_blocking_one(client: Client, server_url: str) -> None:
    async def run() -> tuple:
        async with AsyncClient(server_url) as a:
            fk = await a.fk(IIWA_HOME, robot="iiwa14")
            plan = await a.line(X_START, X_GOAL, waypoints=60)
            async with a.stream_line(X_START, X_GOAL, waypoints=60) as s:
                streamed = [w async for w in s]
            early = a.stream_line(X_START, X_GOAL, waypoints=5000, duration=50.0, pace="realtime")
            async with early:
                async for w in early:
                    break
            try:
                await a.line(X_START, {"position": [0.2, -0.9, 0.3], "rotation": X_START["rotation"]})
            except PlanningError as e:
                refused = e
            return fk, plan, streamed, early.cancelled, refused

    fk, plan, streamed, cancelled, refused = asyncio.run(run())
    np.testing.assert_array_equal(fk.matrix, client.fk(IIWA_HOME, robot="iiwa14").matrix)
    np.testing.assert_array_equal(plan.joints, client.line(X_START, X_GOAL, waypoints=60).joints)
    np.testing.assert_array_equal(stacked(streamed, "joints"), plan.joints)
    assert cancelled
    assert refused.code == "out_of_reach"

"""The example script runs against the server and prints the plan's duration."""

from __future__ import annotations

import os
import pathlib
import re
import subprocess
import sys

from common import IIWA_HOME, pick_and_place

from swivel_client import Client

EXAMPLE = pathlib.Path(__file__).resolve().parents[1] / "examples" / "pick_and_place.py"


def test_the_pick_and_place_example_prints_the_duration(server_url: str, client: Client, tmp_path: pathlib.Path) -> None:
    out = subprocess.run(
        [sys.executable, str(EXAMPLE)],
        env={**os.environ, "SWIVEL_URL": server_url},
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
        check=True,
    ).stdout
    duration = float(re.search(r"duration ([0-9.]+) s", out).group(1))  # type: ignore[union-attr]
    plan = client.sequence(
        start=IIWA_HOME, segments=pick_and_place(), robot="iiwa14", limits={"joint_acceleration": [3.0] * 7}
    )
    assert abs(duration - plan.duration) < 5e-4
    assert (tmp_path / "pick_and_place.csv").read_text().count("\n") == len(plan) + 1

"""The real release server for the tests: ``target/release/swivel serve --addr 127.0.0.1:0``
(or the binary ``SWIVEL_BIN`` names), started once per session. No mocks: every test talks
HTTP or WebSocket to it."""

from __future__ import annotations

import os
import pathlib
import subprocess
from collections.abc import Iterator

import pytest

from swivel_client import Client

#: The repository's root (clients/python/tests/../../..).
REPO = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def server_url() -> Iterator[str]:
    binary = os.environ.get("SWIVEL_BIN", str(REPO / "target" / "release" / "swivel"))
    if not os.path.exists(binary):
        pytest.fail(f"no server binary at {binary}: cargo build --release (or set SWIVEL_BIN)")
    process = subprocess.Popen(
        [binary, "serve", "--addr", "127.0.0.1:0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    assert process.stdout is not None
    first = process.stdout.readline().strip()
    if not first.startswith("listening on "):
        process.kill()
        pytest.fail(f"the server did not start: {first!r}")
    try:
        yield first.removeprefix("listening on ")
    finally:
        process.terminate()
        process.wait(timeout=30)
        process.stdout.close()


@pytest.fixture()
def client(server_url: str) -> Iterator[Client]:
    with Client(server_url) as c:
        yield c

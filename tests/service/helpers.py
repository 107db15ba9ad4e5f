"""Helpers shared by the service tests: a recording executor and an API client wrapper."""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterator
from typing import Any

import pytest
from fastapi.testclient import TestClient

from processes import free_port, stop_group  # noqa: F401  (used by the service tests)

TERMINAL = {"succeeded", "failed", "cancelled"}

FAST = {"preset": "moving-force-benchmark"}
"""The cheapest run (~0.02 s once compiled)."""

WITH_LOCATIONS = "sprung-mass-benchmark"
"""A cheap preset whose summary has a comfort location (car_body): for sweep tables."""

MEDIUM = {"preset": "paper-example", "overrides": {"simulation.speed": 4.0, "bridge.spans": 2}}
"""41 000 steps, about 1.2 s of kernel time here: long enough to see a run running and kill its
worker before it ends (the 5 m/s run this once was had become 0.35 s, as the kernel grew faster)."""

SLOW = {"preset": "paper-example", "overrides": {"simulation.speed": 2.0, "bridge.spans": 2}}
"""82 000 steps, about 2 s of kernel time here: long enough to watch progress and cancel it."""


class RecordingExecutor:
    """Executes nothing; remembers what was submitted (route tests check the HTTP contract only)."""

    kind = "local"

    def __init__(self) -> None:
        self.submitted: list[str] = []
        self.priority: list[str] = []  # the ids submitted to the interactive lane
        self.started = self.closed = False

    def start(self) -> None:
        self.started = True

    def submit(self, run_id: str, priority: bool = False) -> None:
        self.submitted.append(run_id)
        if priority:
            self.priority.append(run_id)

    def workers(self) -> int:
        return 1

    def owns(self, worker: str | None) -> bool:
        return True

    def close(self) -> None:
        self.closed = True


class Api:
    """A TestClient (or httpx client) with the few calls the tests repeat."""

    def __init__(self, client: Any) -> None:
        self.c = client

    def submit(self, body: dict, expect: int = 202) -> dict:
        r = self.c.post("/api/runs", json=body)
        assert r.status_code == expect, r.text
        return r.json()

    def run(self, run_id: str) -> dict:
        r = self.c.get(f"/api/runs/{run_id}")
        assert r.status_code == 200, r.text
        return r.json()

    def wait(self, run_id: str, statuses: set[str] = TERMINAL, timeout: float = 120.0) -> dict:
        deadline = time.monotonic() + timeout
        while True:
            run = self.run(run_id)
            if run["status"] in statuses:
                return run
            if time.monotonic() > deadline:
                pytest.fail(
                    f"run {run_id} still {run['status']} (progress {run['progress']}) after {timeout} s"
                )
            time.sleep(0.05)

    def wait_running(self, run_id: str, timeout: float = 120.0) -> dict:
        deadline = time.monotonic() + timeout
        while True:
            run = self.run(run_id)
            if run["status"] == "running" and run["progress"] > 0:
                return run
            if run["status"] in TERMINAL:
                pytest.fail(
                    f"run {run_id} ended ({run['status']}: {run['error']}) before it was seen running"
                )
            if time.monotonic() > deadline:
                pytest.fail(f"run {run_id} not running after {timeout} s (status {run['status']})")
            time.sleep(0.05)


def sse_events(client: TestClient, url: str, timeout: float = 120.0) -> Iterator[tuple[str, Any]]:
    """(event, data) pairs of a Server-Sent Events stream until the server closes it."""
    deadline = time.monotonic() + timeout
    with client.stream("GET", url) as r:
        assert r.status_code == 200, r.read()
        assert r.headers["content-type"].startswith("text/event-stream")
        event, data = None, []
        for line in r.iter_lines():
            if time.monotonic() > deadline:
                pytest.fail(f"event stream {url} still open after {timeout} s")
            if line == "":
                if event is not None or data:
                    yield event or "message", json.loads("\n".join(data)) if data else None
                event, data = None, []
            elif line.startswith("event:"):
                event = line[6:].strip()
            elif line.startswith("data:"):
                data.append(line[5:].strip())


def start_server(data_dir: str, port: int, workers: int = 1, **env: str):  # noqa: ANN201 - Popen
    """`railcomfort serve` in its own process session (so that it and its workers can be killed)."""
    import os
    import subprocess
    import sys

    full_env = {k: v for k, v in os.environ.items() if not k.startswith("RAILCOMFORT_")}
    full_env.update(
        {"RAILCOMFORT_DATA_DIR": data_dir, **{f"RAILCOMFORT_{k.upper()}": v for k, v in env.items()}}
    )
    log = open(os.path.join(data_dir, f"server-{port}-{time.time_ns()}.log"), "w")  # noqa: SIM115
    return subprocess.Popen(
        [sys.executable, "-m", "railcomfort.service", "--port", str(port), "--workers", str(workers)],
        env=full_env,
        stdout=log,
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )


def wait_healthy(base_url: str, proc, timeout: float = 120.0) -> None:  # noqa: ANN001
    import httpx

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            pytest.fail(f"the server exited with code {proc.returncode} while starting")
        try:
            if httpx.get(f"{base_url}/api/health", timeout=2).status_code == 200:
                return
        except httpx.HTTPError:
            pass
        time.sleep(0.2)
    pytest.fail(f"the server at {base_url} was not healthy after {timeout} s")


Factory = Callable[..., tuple[TestClient, RecordingExecutor]]
"""``make_client(**settings)`` → a started TestClient over an app whose executor records and runs nothing."""

"""Load benchmark of the REST service: concurrent submissions and status polls on loopback.

Starts a local server (``python -m railcomfort.service``, embedded SQLite + local worker
processes) on a free 127.0.0.1 port, unless ``--url`` names one already running on this
machine; then ``--clients`` concurrent clients submit ``--runs`` cheap runs
(moving-force-benchmark) and poll their status until every run has finished, bounded by
``--timeout`` seconds. Prints requests per second, p50/p99 latency per request kind, the
jobs completed, and checks that no run was lost (every submitted id ends succeeded).

    .venv/bin/python benchmarks/load.py [--runs 300] [--clients 32] [--workers 2]

``--reads SECONDS`` measures reads instead (issue 11 item 5): ``--clients`` clients poll
``GET /api/runs/{id}`` and ``GET /api/runs`` for that long, with ``--busy`` long runs keeping the
workers busy (0: an idle machine); prints requests per second and p50/p99 per kind, and the load
average. The read clients are minimal keep-alive HTTP/1.1 connections (``--httpx`` for httpx ones,
which cost the client about as much CPU per request as the server spends).

    .venv/bin/python benchmarks/load.py --reads 20 --clients 200 --busy 2
    .venv/bin/python benchmarks/load.py --reads 20 --clients 32 --busy 0 --only-run
"""

from __future__ import annotations

import argparse
import asyncio
import ipaddress
import os
import random
import socket
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from functools import partial
from urllib.parse import urlparse

import httpx

BODY = {"preset": "moving-force-benchmark"}
TERMINAL = {"succeeded", "failed", "cancelled"}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def loopback_only(url: str) -> None:
    host = urlparse(url).hostname or ""
    ok = host == "localhost"
    try:
        ok = ok or ipaddress.ip_address(host).is_loopback
    except ValueError:
        pass
    if not ok:
        sys.exit(f"load.py sends traffic to loopback addresses only, not {host!r}")


def start_server(workers: int, settings: dict[str, str] | None = None) -> tuple[subprocess.Popen, str, str]:
    """A local server with ``workers`` and the service's defaults but for ``settings``
    (``RAILCOMFORT_<NAME>`` → value); returns the process, its URL and its data directory."""
    data = tempfile.mkdtemp(prefix="railcomfort-load-")
    port = free_port()
    env = {k: v for k, v in os.environ.items() if not k.startswith("RAILCOMFORT_")}
    env.update(settings or {})
    env["RAILCOMFORT_DATA_DIR"] = data
    env["RAILCOMFORT_LOG_LEVEL"] = "warning"
    env.setdefault("NUMBA_CACHE_DIR", os.path.join(os.path.dirname(__file__), "..", ".numba-cache"))
    proc = subprocess.Popen(
        [sys.executable, "-m", "railcomfort.service", "--port", str(port), "--workers", str(workers)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=open(os.path.join(data, "server.log"), "w"),  # noqa: SIM115
        start_new_session=True,
    )
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            sys.exit(f"the server exited ({proc.returncode}); see {data}/server.log")
        try:
            if httpx.get(f"{url}/api/health", timeout=2).status_code == 200:
                return proc, url, data
        except httpx.HTTPError:
            pass
        time.sleep(0.2)
    proc.kill()
    sys.exit("the server did not become healthy within 120 s")


class Stats:
    def __init__(self) -> None:
        self.latency: dict[str, list[float]] = defaultdict(list)
        self.errors: dict[str, int] = defaultdict(int)
        self.retries = 0

    async def call(self, kind: str, send) -> httpx.Response | None:  # noqa: ANN001 - () -> awaitable
        t0 = time.perf_counter()
        try:
            try:
                r = await send()
            except (httpx.ReadError, httpx.RemoteProtocolError):
                # a keep-alive connection the server had just closed: a GET is safe to send again
                # (the server never read it); a POST is not retried
                if not kind.startswith("GET"):
                    raise
                self.retries += 1
                r = await send()
        except httpx.HTTPError as exc:
            self.errors[f"{kind}: {type(exc).__name__}"] += 1
            return None
        self.latency[kind].append(time.perf_counter() - t0)
        if r.status_code >= 500:
            self.errors[f"{kind}: HTTP {r.status_code}"] += 1
        return r


def pct(values: list[float], q: float) -> float:
    s = sorted(values)
    return s[min(len(s) - 1, int(round(q * (len(s) - 1))))] if s else float("nan")


async def load(url: str, runs: int, clients: int, timeout: float) -> int:
    stats = Stats()
    ids: list[str] = []
    to_submit = list(range(runs))
    limits = httpx.Limits(max_connections=clients, max_keepalive_connections=clients)
    deadline = time.monotonic() + timeout
    t_start = time.perf_counter()
    async with httpx.AsyncClient(base_url=url, timeout=30, limits=limits) as c:

        async def submitter() -> None:
            while to_submit and time.monotonic() < deadline:
                to_submit.pop()
                r = await stats.call("POST /api/runs", partial(c.post, "/api/runs", json=BODY))
                if r is not None and r.status_code == 202:
                    ids.append(r.json()["id"])
                # a client that submitted also polls a few times, as a dashboard would
                for _ in range(2):
                    if ids:
                        run_id = random.choice(ids)
                        await stats.call("GET /api/runs/{id}", partial(c.get, f"/api/runs/{run_id}"))
                await stats.call("GET /api/runs", partial(c.get, "/api/runs?limit=20"))

        await asyncio.gather(*(submitter() for _ in range(clients)))
        t_submitted = time.perf_counter()

        pending = set(ids)
        status: dict[str, str] = {}

        async def poller(chunk: list[str]) -> None:
            for run_id in chunk:
                while time.monotonic() < deadline:
                    r = await stats.call("GET /api/runs/{id}", partial(c.get, f"/api/runs/{run_id}"))
                    if r is not None and r.status_code == 200 and r.json()["status"] in TERMINAL:
                        status[run_id] = r.json()["status"]
                        pending.discard(run_id)
                        break
                    await asyncio.sleep(0.05)

        chunks = [ids[i::clients] for i in range(clients)]
        await asyncio.gather(*(poller(ch) for ch in chunks if ch))
        t_done = time.perf_counter()
        listed = (await c.get("/api/runs", params={"limit": 1})).json()["count"]

    requests = sum(len(v) for v in stats.latency.values())
    succeeded = sum(1 for s in status.values() if s == "succeeded")
    print(f"runs submitted        {len(ids)} of {runs} (clients {clients})")
    print(f"submission phase      {t_submitted - t_start:.2f} s")
    print(f"all runs finished in  {t_done - t_start:.2f} s  ->  {succeeded / (t_done - t_start):.1f} jobs/s")
    print(
        f"requests              {requests} in {t_done - t_start:.2f} s  ->  {requests / (t_done - t_start):.0f} req/s"
    )
    for kind, lat in sorted(stats.latency.items()):
        print(
            f"  {kind:22s} n={len(lat):5d}  p50 {1e3 * pct(lat, 0.5):7.1f} ms  p99 {1e3 * pct(lat, 0.99):7.1f} ms"
        )
    print(f"jobs completed        {succeeded} succeeded, {len(status) - succeeded} failed/cancelled")
    lost = len(ids) - len(status)
    print(
        f"lost                  {lost} (not finished within {timeout:.0f} s); rows in the database: {listed}"
    )
    print(f"transport retries     {stats.retries} (GETs resent after a closed keep-alive connection)")
    if stats.errors:
        print("errors                " + ", ".join(f"{k} × {v}" for k, v in stats.errors.items()))
    ok = lost == 0 and succeeded == len(ids) == runs and listed >= runs and not stats.errors
    print("RESULT                " + ("OK: nothing lost" if ok else "FAILED"))
    return 0 if ok else 1


BUSY = {"preset": "paper-example", "overrides": {"simulation.speed": 2.0, "bridge.spans": 2}}


class RawConnection:
    """One keep-alive HTTP/1.1 connection with GET only: a load generator light enough that, on a
    2-core machine shared with the server, the figures are the server's and not httpx's (an httpx
    request costs the client about as much CPU as the server spends answering it from its cache)."""

    def __init__(self, host: str, port: int) -> None:
        self.host, self.port = host, port
        self.reader: asyncio.StreamReader | None = None
        self.writer: asyncio.StreamWriter | None = None

    async def get(self, path: str) -> tuple[int, bytes]:
        for attempt in (0, 1):
            if self.writer is None:
                self.reader, self.writer = await asyncio.open_connection(self.host, self.port)
            try:
                return await self._get(path)
            except (ConnectionError, asyncio.IncompleteReadError):
                self.writer.close()
                self.reader = self.writer = None
                if attempt:
                    raise
        raise AssertionError("unreachable")

    async def _get(self, path: str) -> tuple[int, bytes]:
        assert self.reader is not None and self.writer is not None
        self.writer.write(
            f"GET {path} HTTP/1.1\r\nHost: {self.host}:{self.port}\r\nAccept-Encoding: gzip\r\n\r\n".encode()
        )
        head = await self.reader.readuntil(b"\r\n\r\n")
        lines = head.decode("latin-1").split("\r\n")
        status = int(lines[0].split()[1])
        headers = {k.strip().lower(): v.strip() for k, _, v in (ln.partition(":") for ln in lines[1:] if ln)}
        if "content-length" in headers:
            body = await self.reader.readexactly(int(headers["content-length"]))
        else:  # chunked
            parts = []
            while True:
                size = int((await self.reader.readline()).strip(), 16)
                chunk = await self.reader.readexactly(size + 2)
                if size == 0:
                    break
                parts.append(chunk[:-2])
            body = b"".join(parts)
        if headers.get("connection", "").lower() == "close":
            self.writer.close()
            self.reader = self.writer = None
        return status, body


def cpu_seconds(pid: int | None) -> float | None:
    """User + system CPU time of a process [s] (Linux), None if unknown."""
    if pid is None:
        return None
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return None


async def reads(
    url: str,
    seconds: float,
    clients: int,
    busy: int,
    only_run: bool,
    raw: bool = True,
    server_pid: int | None = None,
) -> int:
    stats = Stats()
    limits = httpx.Limits(max_connections=clients, max_keepalive_connections=clients)
    u = urlparse(url)
    async with httpx.AsyncClient(base_url=url, timeout=30, limits=limits) as c:
        ids = [(await c.post("/api/runs", json=BODY)).json()["id"] for _ in range(20)]
        busy_ids = [(await c.post("/api/runs", json=BUSY)).json()["id"] for _ in range(busy)]
        for _ in range(50 if busy else 0):  # queued work behind the busy workers, as in the issue
            await c.post("/api/runs", json=BODY)
        await asyncio.sleep(2.0)
        deadline = time.monotonic() + seconds
        t0 = time.perf_counter()
        cpu0 = cpu_seconds(server_pid)

        async def client(k: int) -> None:
            conn = RawConnection(u.hostname or "127.0.0.1", u.port or 80) if raw else None

            async def send(path: str):  # noqa: ANN202 - status holder
                if conn is None:
                    return await c.get(path)
                status, _ = await conn.get(path)
                return httpx.Response(status)

            while time.monotonic() < deadline:
                run_id = ids[k % len(ids)]
                await stats.call("GET /api/runs/{id}", partial(send, f"/api/runs/{run_id}"))
                if not only_run:
                    await stats.call("GET /api/runs", partial(send, "/api/runs?limit=20"))

        await asyncio.gather(*(client(k) for k in range(clients)))
        wall = time.perf_counter() - t0
        cpu1 = cpu_seconds(server_pid)
        running = [(await c.get(f"/api/runs/{i}")).json()["status"] for i in busy_ids]
    n = sum(len(v) for v in stats.latency.values())
    print(
        f"reads                 {n} in {wall:.1f} s -> {n / wall:.0f} req/s ({clients} clients, busy runs: {running})"
    )
    if cpu0 is not None and cpu1 is not None and n:
        used = cpu1 - cpu0
        print(
            f"web process CPU       {used:.1f} s = {1e3 * used / n:.2f} ms per request, {used / wall:.0%} of a core "
            f"(the ceiling on an idle core: {n / used:.0f} req/s)"
        )
    load1, load5, _ = os.getloadavg()
    print(
        f"load average          {load1:.2f} (1 min), {load5:.2f} (5 min); client: {'raw HTTP/1.1' if raw else 'httpx'}"
    )
    for kind, lat in sorted(stats.latency.items()):
        print(
            f"  {kind:22s} n={len(lat):6d}  p50 {1e3 * pct(lat, 0.5):7.1f} ms  p99 {1e3 * pct(lat, 0.99):7.1f} ms"
        )
    if stats.errors:
        print("errors                " + ", ".join(f"{k} × {v}" for k, v in stats.errors.items()))
    return 0 if not stats.errors else 1


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--runs", type=int, default=300)
    p.add_argument("--clients", type=int, default=32)
    p.add_argument("--workers", type=int, default=2, help="worker processes of the started server")
    p.add_argument("--timeout", type=float, default=300.0, help="bound on the whole benchmark [s]")
    p.add_argument("--url", help="an already running server on this machine (loopback only)")
    p.add_argument("--reads", type=float, default=0.0, help="measure reads for this many seconds instead")
    p.add_argument("--busy", type=int, default=2, help="long runs that keep the workers busy during --reads")
    p.add_argument("--only-run", action="store_true", help="--reads: GET /api/runs/{id} only")
    p.add_argument(
        "--httpx", action="store_true", help="--reads: httpx clients instead of the raw HTTP/1.1 ones"
    )
    a = p.parse_args()
    proc = None
    if a.url:
        loopback_only(a.url)
        url = a.url.rstrip("/")
    else:
        proc, url, data = start_server(a.workers)
        print(f"server                {url} (data dir {data}, {a.workers} workers)")
    try:
        if a.reads > 0:
            pid = proc.pid if proc is not None else None
            code = asyncio.run(reads(url, a.reads, a.clients, a.busy, a.only_run, not a.httpx, pid))
        else:
            code = asyncio.run(load(url, a.runs, a.clients, a.timeout))
    finally:
        if proc is not None:
            os.killpg(proc.pid, 15)
            try:
                proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, 9)
    sys.exit(code)


if __name__ == "__main__":
    main()

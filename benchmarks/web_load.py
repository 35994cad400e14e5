"""Load on one server: 50 simulated people answering 20 comparisons each, on loopback.

Each client starts a session on the Driver task and answers every query as a
Boltzmann-rational person would (beta 1, from the features of the trajectories it is
shown), then the store is checked: every acknowledged answer is there exactly once. Two
runs: clients that think (an exponential pause with a mean of 1 s before each answer,
still quicker than a person watching two animations) and clients that answer at once
(a closed loop that measures how many answers per second the server sustains; its
latency is queueing). Latency is the wall time of each answer request, belief update and
next query included.

    python benchmarks/web_load.py [--clients 50] [--answers 20] [--think 1.0]
"""

import argparse
import asyncio
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

import numpy as np

from rewardlearn.envs.driver import driver_features
from rewardlearn.humans import SessionStore


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def start_server(db, port: int, answers: int, workers: int = 1) -> subprocess.Popen:
    """``rewardlearn serve`` on ``db`` (a path or a URL), once it answers on ``port``."""
    process = subprocess.Popen(
        [sys.executable, "-m", "rewardlearn", "serve", "--db", str(db), "--port", str(port),
         "--queries", str(answers), "--workers", str(workers)],
        stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT,
    )  # fmt: skip
    for _ in range(900):
        try:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/config", timeout=1):
                return process
        except OSError:
            if process.poll() is not None:
                raise RuntimeError("the server exited") from None
            time.sleep(0.1)
    raise RuntimeError("server did not start")


async def person(client, truth, rng, answers, think, latencies, server_times, acknowledged):
    response = await client.post("/api/sessions", json={})
    token = response.json()["token"]
    state = (await client.get(f"/api/sessions/{token}")).json()
    given = []
    for _ in range(answers):
        query = state["query"]
        features = driver_features(np.array([o["states"] for o in query["options"]]))
        utilities = np.append(features @ truth, np.log(0.5) + (features @ truth).mean())
        p = np.exp(utilities - utilities.max())
        choice = int(rng.choice(3, p=p / p.sum()))
        if think:
            await asyncio.sleep(rng.exponential(think))
        started = time.perf_counter()
        response = await client.post(
            f"/api/sessions/{token}/answers",
            json={
                "query_id": query["id"],
                "answer": {"choice": "equal" if choice == 2 else choice},
            },
        )
        latencies.append(time.perf_counter() - started)
        response.raise_for_status()
        server_times.append(float(response.headers["server-timing"].split("dur=")[1]) / 1e3)
        given.append({"choice": choice})
        state = response.json()
    acknowledged[token] = given


async def run(port, clients, answers, think):
    import httpx

    rng = np.random.default_rng(0)
    latencies, server_times, acknowledged = [], [], {}
    limits = httpx.Limits(max_connections=clients, max_keepalive_connections=clients)
    async with httpx.AsyncClient(
        base_url=f"http://127.0.0.1:{port}", limits=limits, timeout=120
    ) as client:
        started = time.perf_counter()
        await asyncio.gather(*[
            person(client, truth / np.linalg.norm(truth), np.random.default_rng(i), answers, think,
                   latencies, server_times, acknowledged)
            for i, truth in enumerate(rng.normal(size=(clients, 4)))
        ])  # fmt: skip
        elapsed = time.perf_counter() - started
    return np.array(latencies), np.array(server_times), acknowledged, elapsed


def check(db: Path, acknowledged: dict) -> tuple[int, int]:
    store = SessionStore(db)
    lost = duplicated = 0
    for token, given in acknowledged.items():
        stored = [answer for _, _, answer in store.answers(token)]
        lost += sum(1 for answer in given if answer not in stored) + max(
            len(given) - len(stored), 0
        )
        duplicated += max(len(stored) - len(given), 0)
    store.close()
    return lost, duplicated


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clients", type=int, default=50)
    parser.add_argument("--answers", type=int, default=20)
    parser.add_argument("--think", type=float, default=1.0, help="mean think time (s)")
    arguments = parser.parse_args()
    for think in (arguments.think, 0.0):
        with tempfile.TemporaryDirectory() as folder:
            db, port = Path(folder) / "sessions.db", free_port()
            server = start_server(db, port, arguments.answers)
            try:
                latencies, server_times, acknowledged, elapsed = asyncio.run(
                    run(port, arguments.clients, arguments.answers, think)
                )
            finally:
                server.terminate()
                server.wait()
            lost, duplicated = check(db, acknowledged)
        p50, p95, p99 = np.percentile(latencies, [50, 95, 99]) * 1e3
        label = f"think time {think:.1f} s" if think else "no think time (closed loop)"
        print(f"{arguments.clients} clients x {arguments.answers} answers, {label}:")
        print(f"  {len(latencies)} answers in {elapsed:.1f} s = {len(latencies) / elapsed:.0f}/s; "
              f"latency p50 {p50:.1f} ms, p95 {p95:.1f} ms (target 100), p99 {p99:.1f} ms, "
              f"max {latencies.max() * 1e3:.0f} ms")  # fmt: skip
        s50, s95 = np.percentile(server_times, [50, 95]) * 1e3
        print(f"  in the server (Server-Timing): p50 {s50:.1f} ms, p95 {s95:.1f} ms")
        print(f"  lost {lost}, duplicated {duplicated}")


if __name__ == "__main__":
    main()

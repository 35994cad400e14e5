"""Load on many server processes: 200 paced people, ``serve --workers 4`` on PostgreSQL vs SQLite.

Each simulated person starts a session on the Driver task and answers its comparisons over
HTTP (httpx, asynchronous, one keep-alive connection per person, as a browser keeps one), as
a Boltzmann-rational person would, pausing before each answer (an exponential think time,
mean ``--think`` seconds). Three servers take the same load in turn: one process on an
SQLite file (the embedded default), four processes on one SQLite file (WAL: one writer at a
time), and four processes on one PostgreSQL database. Afterwards the store is read back:
every acknowledged answer must be stored exactly once, as sent, and no session may have a
gap or a duplicate in its queries or answers. Latency is the wall time of each answer
request (belief update and next query included).

    python benchmarks/postgres_load.py [--db postgresql://...] [--people 200] [--answers 5]
        [--think 2.0] [--workers 4]

Without ``--db`` (or REWARDLEARN_POSTGRES_URL) a throwaway cluster is started with Debian's
``initdb``, as the tests do. Each run's tables go to a new schema, dropped afterwards.
"""

import argparse
import asyncio
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from rewardlearn.humans import open_store
from web_load import free_port, person, start_server

TESTS = Path(__file__).resolve().parents[1] / "tests"


def stop_server(process: subprocess.Popen) -> None:
    process.send_signal(signal.SIGINT)  # uvicorn's supervisor stops its workers
    try:
        process.wait(timeout=30)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


async def load(port: int, people: int, answers: int, think: float):
    import httpx

    rng = np.random.default_rng(0)
    latencies, server_times, acknowledged = [], [], {}

    async def one(i, truth):  # a connection of its own, as a person's browser keeps one
        async with httpx.AsyncClient(base_url=f"http://127.0.0.1:{port}", timeout=300) as client:
            await person(client, truth / np.linalg.norm(truth), np.random.default_rng(i),
                         answers, think, latencies, server_times, acknowledged)  # fmt: skip

    started = time.perf_counter()
    await asyncio.gather(*[one(i, truth) for i, truth in enumerate(rng.normal(size=(people, 4)))])
    elapsed = time.perf_counter() - started
    return np.array(latencies), np.array(server_times), acknowledged, elapsed


def verify(db: str, acknowledged: dict) -> dict:
    """Counts of what went wrong: lost, duplicated, changed answers, sessions with gaps."""
    store = open_store(db, read_only=True)
    found = {"lost": 0, "duplicated": 0, "changed": 0, "gaps": 0, "extra queries": 0}
    for token, given in acknowledged.items():
        stored = store.answers(token)  # raises for a gap in the stored ids
        ids = [query_id for query_id, _, _ in stored]
        found["gaps"] += ids != list(range(len(ids)))
        found["lost"] += max(len(given) - len(stored), 0)
        found["duplicated"] += max(len(stored) - len(given), 0) + len(ids) - len(set(ids))
        found["changed"] += sum(a != b for (_, _, a), b in zip(stored, given, strict=False))
        found["extra queries"] += len(store.queries(token)) - len(given)
    found["unacknowledged sessions"] = len(set(store.sessions()) - set(acknowledged))
    store.close()
    return found


def postgres_server(url: str | None):
    """A server URL, and a function that stops it (a throwaway cluster if none is given)."""
    sys.path.insert(0, str(TESTS))
    from postgres_server import Cluster, find_initdb

    if url:
        return url, lambda: None
    initdb = find_initdb()
    if initdb is None:
        raise SystemExit("no PostgreSQL: pass --db postgresql://... or install postgresql")
    cluster = Cluster(initdb)
    return cluster.start(), cluster.stop


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--db", default=os.environ.get("REWARDLEARN_POSTGRES_URL"),
        help="a PostgreSQL server's URL (default: a throwaway cluster)",
    )  # fmt: skip
    parser.add_argument("--people", type=int, default=200)
    parser.add_argument("--answers", type=int, default=5, help="answers per person")
    parser.add_argument("--think", type=float, default=2.0, help="mean think time (s)")
    parser.add_argument("--workers", type=int, default=4)
    arguments = parser.parse_args()
    server_url, stop_postgres = postgres_server(arguments.db)
    from postgres_server import drop_schema, with_schema

    print(f"{arguments.people} people x {arguments.answers} answers, think time "
          f"{arguments.think:.1f} s (mean), Driver comparisons, "
          f"{os.cpu_count()} CPUs:")  # fmt: skip
    try:
        with tempfile.TemporaryDirectory() as folder:
            for label, workers in (("SQLite", 1), ("SQLite", arguments.workers),
                                   ("PostgreSQL", arguments.workers)):  # fmt: skip
                schema = None
                if label == "SQLite":
                    db = str(Path(folder) / f"sessions-{workers}.db")
                else:
                    schema, db = with_schema(server_url)
                port = free_port()
                server = start_server(db, port, arguments.answers, workers)
                try:
                    latencies, server_times, acknowledged, elapsed = asyncio.run(
                        load(port, arguments.people, arguments.answers, arguments.think)
                    )
                finally:
                    stop_server(server)
                found = verify(db, acknowledged)
                if schema is not None:
                    drop_schema(server_url, schema)
                p50, p95, p99 = np.percentile(latencies, [50, 95, 99]) * 1e3
                print(f"  {label:10} {workers} process{'es' * (workers > 1):2}: "
                      f"{len(latencies)} answers in {elapsed:.1f} s = "
                      f"{len(latencies) / elapsed:.1f} answers/s; latency p50 {p50:.0f} ms, "
                      f"p95 {p95:.0f} ms, p99 {p99:.0f} ms")  # fmt: skip
                s50, s95 = np.percentile(server_times, [50, 95]) * 1e3
                print(f"    in the app (Server-Timing): p50 {s50:.0f} ms, p95 {s95:.0f} ms")
                print("    " + ", ".join(f"{k} {v}" for k, v in found.items()), flush=True)
    finally:
        stop_postgres()


if __name__ == "__main__":
    main()

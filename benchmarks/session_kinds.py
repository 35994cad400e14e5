"""Time to answer one query of each kind, in process: check, store, update, pick the next.

For each domain and query kind, a session of 12 answers (the first two are a warm-up);
prints the wall-clock median and slowest of the other ten, and the process CPU time per
answer (p50 / p95) beside the goals: Driver comparisons <= 3 ms of CPU (so one process
sustains >= 300 answers/s, printed), gridworld demonstrations <= 50 ms, critiques <= 20 ms.
The answers are fixed, not sampled, so the figures measure the machinery, not a teacher;
the process's peak resident memory is printed last. BLAS runs one thread, as in each
process of ``rewardlearn serve --workers N`` (set OPENBLAS_NUM_THREADS to override): on a
busy 2-core machine its idle threads otherwise spin and multiply the CPU time per answer.

    python benchmarks/session_kinds.py
"""

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")  # before numpy loads BLAS; as serve --workers does

import resource  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from rewardlearn.humans import SessionManager  # noqa: E402
from rewardlearn.humans.domains import make_domain  # noqa: E402

ANSWERS = {
    "comparison": lambda k, query, domain: {"choice": (0, 1, "equal")[k % 3]},
    "choice": lambda k, query, domain: {"choice": k % 3},
    "ranking": lambda k, query, domain: {"order": [2, 0, 1]},
    "rating": lambda k, query, domain: {"rating": 1 + k % 5},
    "critique": lambda k, query, domain: {"bad": [k % query["steps"]]},
    "estop": lambda k, query, domain: {"stop": k % query["steps"]},
    "demonstration": lambda k, query, domain: {"path": walk(domain, query["start"], 5)},
    "language": lambda k, query, domain: {"sentence": ("Drive faster.", "Slow down.")[k % 2]},
}


def walk(domain, start: int, steps: int) -> list[int]:
    path = [start]
    for _ in range(steps):
        path.append(max(domain.neighbours(path[-1])))
    return path


GOALS_MS = {("driver", "comparison"): 3.0, ("gridworld", "demonstration"): 50.0,
            ("gridworld", "critique"): 20.0}  # fmt: skip
"""Goals for the process CPU time of one answer."""


def main() -> None:
    print(
        f"{'domain':10s} {'query':14s} {'median ms':>10s} {'max ms':>8s} "
        f"{'CPU p50 ms':>11s} {'CPU p95 ms':>11s} {'goal ms':>8s}"
    )
    with tempfile.TemporaryDirectory() as folder:
        for env in ("driver", "gridworld"):
            domain = make_domain(env)
            manager = SessionManager(Path(folder) / f"{env}.db", {"env": env, "queries": 12})
            for kind in domain.query_kinds:
                token = manager.create(query=kind, seed=0)
                state = manager.state(token)
                times, cpu = [], []
                for k in range(12):
                    answer = ANSWERS[kind](k, state["query"], domain)
                    started, started_cpu = time.perf_counter(), time.process_time()
                    state = manager.answer(token, state["query"]["id"], answer)
                    times.append(time.perf_counter() - started)
                    cpu.append(time.process_time() - started_cpu)
                kept, kept_cpu = np.array(times[2:]) * 1e3, np.array(cpu[2:]) * 1e3
                p50, p95 = np.percentile(kept_cpu, [50, 95])
                goal = GOALS_MS.get((env, kind))
                print(
                    f"{env:10s} {kind:14s} {np.median(kept):10.1f} {kept.max():8.1f} "
                    f"{p50:11.1f} {p95:11.1f} {'' if goal is None else f'{goal:8.0f}'}"
                )
                if (env, kind) == ("driver", "comparison"):
                    print(f"  one process sustains {1e3 / p50:.0f} Driver comparison answers/s "
                          "of CPU (goal >= 300)")  # fmt: skip
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3
    print(f"peak resident memory: {peak:.0f} MB")


if __name__ == "__main__":
    main()

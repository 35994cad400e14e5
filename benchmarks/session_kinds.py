"""Time to answer one query of each kind, in process: check, store, update, pick the next.

For each domain and query kind, a session of 12 answers (the first two are a warm-up);
prints the median and the slowest of the other ten. The answers are fixed, not sampled,
so the figures measure the machinery, not a teacher.

    python benchmarks/session_kinds.py
"""

import tempfile
import time
from pathlib import Path

import numpy as np

from rewardlearn.humans import SessionManager
from rewardlearn.humans.domains import make_domain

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


def main() -> None:
    print(f"{'domain':10s} {'query':14s} {'median ms':>10s} {'max ms':>8s}")
    with tempfile.TemporaryDirectory() as folder:
        for env in ("driver", "gridworld"):
            domain = make_domain(env)
            manager = SessionManager(Path(folder) / f"{env}.db", {"env": env, "queries": 12})
            for kind in domain.query_kinds:
                token = manager.create(query=kind, seed=0)
                state = manager.state(token)
                times = []
                for k in range(12):
                    answer = ANSWERS[kind](k, state["query"], domain)
                    started = time.perf_counter()
                    state = manager.answer(token, state["query"]["id"], answer)
                    times.append(time.perf_counter() - started)
                kept = np.array(times[2:]) * 1e3
                print(f"{env:10s} {kind:14s} {np.median(kept):10.1f} {kept.max():8.1f}")


if __name__ == "__main__":
    main()

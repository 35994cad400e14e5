"""Inference speed on this machine; prints one line per figure.

Run: python benchmarks/inference.py

Targets (2-core machine): 10,000 Metropolis-Hastings steps over 10,000 comparisons with
d = 8 in <= 2 s; the likelihood of 1,000 weight samples over 10,000 comparisons in <= 50 ms.
"""

from __future__ import annotations

import time

import numpy as np

import rewardlearn as rl
from rewardlearn.feedback import Comparison
from rewardlearn.humans import BoltzmannTeacher
from rewardlearn.inference import posterior


def main() -> None:
    rng = np.random.default_rng(0)
    w = rng.normal(size=8)
    w /= np.linalg.norm(w)
    answers = BoltzmannTeacher(w, rng=1).answer(Comparison(rng.normal(size=(10_000, 2, 8))))
    samples = rng.normal(size=(1000, 8))
    answers.log_likelihood(samples)
    repeats = 10
    start = time.perf_counter()
    for _ in range(repeats):
        answers.log_likelihood(samples)
    seconds = (time.perf_counter() - start) / repeats
    print(
        f"likelihood of 1,000 weight samples over 10,000 comparisons (d = 8): "
        f"{seconds * 1e3:.1f} ms (target 50 ms)"
    )
    start = time.perf_counter()
    belief = posterior(answers, n_samples=9_000, burn_in=1_000, n_chains=1, thin=1, rng=2)
    seconds = time.perf_counter() - start
    print(
        f"10,000 Metropolis-Hastings steps over 10,000 comparisons (d = 8, 1 chain): "
        f"{seconds:.2f} s (target 2 s); acceptance {belief.acceptance_rate:.2f}, alignment "
        f"{rl.metrics.alignment(belief.mean(), w):.3f}"
    )


if __name__ == "__main__":
    main()

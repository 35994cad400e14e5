"""Acquisition speed and memory on this machine; prints one line per figure.

Run: python benchmarks/active.py

Targets (2-core machine): mutual information over 780 candidate pairs with 100 posterior
samples <= 5 ms; over 100,000 pairs with 1,000 samples <= 2 s with bounded memory (<= 1 GB).
"""

from __future__ import annotations

import time
import tracemalloc

import numpy as np

from rewardlearn.active import mutual_information, volume_removal_rss17
from rewardlearn.feedback import Comparison


def timed(function, repeat: int) -> float:
    function()
    start = time.perf_counter()
    for _ in range(repeat):
        function()
    return (time.perf_counter() - start) / repeat


def main() -> None:
    rng = np.random.default_rng(0)
    small = Comparison(rng.normal(size=(780, 2, 4)))
    samples = rng.normal(size=(100, 4))
    seconds = timed(lambda: mutual_information(small, samples), 50)
    print(f"mutual information, 780 pairs x 100 samples: {seconds * 1e3:.2f} ms (target 5 ms)")
    seconds = timed(lambda: volume_removal_rss17(small, samples), 50)
    print(f"volume removal (RSS 2017), 780 pairs x 100 samples: {seconds * 1e3:.2f} ms")

    large = Comparison(rng.normal(size=(100_000, 2, 8)))
    samples = rng.normal(size=(1000, 8))
    seconds = timed(lambda: mutual_information(large, samples), 2)
    tracemalloc.start()
    mutual_information(large, samples)
    peak = tracemalloc.get_traced_memory()[1] / 1e6
    tracemalloc.stop()
    print(
        f"mutual information, 100,000 pairs x 1,000 samples (d = 8): {seconds:.2f} s, peak "
        f"memory {peak:.0f} MB beyond the pool (targets 2 s, 1 GB)"
    )


if __name__ == "__main__":
    main()

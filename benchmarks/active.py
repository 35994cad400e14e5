"""Acquisition speed and memory on this machine; prints one line per figure.

Run: python benchmarks/active.py

Targets (2-core machine): mutual information over 780 candidate pairs with 100 posterior
samples <= 5 ms; over 100,000 pairs with 1,000 samples <= 0.5 s with bounded memory (<= 1 GB),
printed beside the previous single-threaded implementation (:func:`previous_pairwise_mi`,
kept here) measured in the same run, and both peaks of memory.
Also the seconds per query of ``rewardlearn experiment active`` (score the pool, answer,
update the posterior) with its default pool of 400 trajectories and 10,000 pairs on Driver, and
on FeatureGrid-5x5-v0 with state queries (ActiveVaR, Brown, Cui & Niekum CoRL 2018) and
critiques, 1,000 posterior samples each.
"""

from __future__ import annotations

import time
import tracemalloc

import numpy as np

from rewardlearn.active import mutual_information, volume_removal_rss17
from rewardlearn.active.experiment import alignment_curves
from rewardlearn.feedback import Comparison


def previous_pairwise_mi(query: Comparison, W: np.ndarray) -> np.ndarray:
    """Bradley-Terry mutual information as computed before the threaded path: the baseline."""
    difference = query.beta * (query.options[:, 0] - query.options[:, 1])
    scores = np.empty(query.n_answers)
    width = max(1, 262_144 // len(W))
    for start in range(0, query.n_answers, width):
        margins = W @ difference[start : start + width].T
        a = np.abs(margins)
        q = np.exp(-a)
        q += 1.0
        np.reciprocal(q, out=q)
        entropy = np.log(q)
        np.negative(entropy, out=entropy)
        a *= 1.0 - q
        entropy += a
        p = np.where(margins >= 0, q, 1.0 - q).mean(axis=0)
        with np.errstate(divide="ignore", invalid="ignore"):
            pair = np.stack([p, 1 - p], axis=-1)
            h = -np.where(pair > 0, pair * np.log(pair), 0.0).sum(axis=-1)
        scores[start : start + width] = h - entropy.mean(axis=0)
    return np.maximum(scores, 0.0)


def peak_mb(function) -> float:
    tracemalloc.start()
    function()
    peak = tracemalloc.get_traced_memory()[1] / 1e6
    tracemalloc.stop()
    return peak


def timed(function, repeat: int) -> float:
    function()
    start = time.perf_counter()
    for _ in range(repeat):
        function()
    return (time.perf_counter() - start) / repeat


def seconds_per_query(name: str, queries: int = 6, **settings) -> float:
    """Wall time between answers after the first, over one seed."""
    stamps = []
    alignment_curves(
        [name], queries=queries, seeds=1, progress=lambda: stamps.append(time.perf_counter()),
        **settings,
    )  # fmt: skip
    return (stamps[-1] - stamps[0]) / (len(stamps) - 1)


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
    now = lambda: mutual_information(large, samples)  # noqa: E731
    before = lambda: previous_pairwise_mi(large, samples)  # noqa: E731
    assert np.array_equal(now(), before()), "the two implementations disagree"
    seconds, baseline = timed(now, 3), timed(before, 3)
    peak, peak_before = peak_mb(now), peak_mb(before)
    print(
        f"mutual information, 100,000 pairs x 1,000 samples (d = 8): {seconds:.2f} s (goal "
        f"0.5 s; previous implementation {baseline:.2f} s in this run, {baseline / seconds:.1f}x), "
        f"peak memory {peak:.0f} MB beyond the pool (previous {peak_before:.0f} MB; limit 1 GB)"
    )

    seconds = seconds_per_query("mutual_information")
    print(f"experiment, Driver, 10,000 pairs, mutual information: {seconds * 1e3:.0f} ms per query")
    seconds = seconds_per_query("mutual_information", query="optimised", queries=4)
    print(f"experiment, Driver, optimised pairs (3 restarts): {seconds:.2f} s per query")
    for query, name in (("state", "active_var"), ("critique", "max_entropy")):
        seconds = seconds_per_query(name, env="FeatureGrid-5x5-v0", query=query)
        print(f"experiment, FeatureGrid-5x5-v0, {query} queries by {name}: {seconds:.2f} s/query")


if __name__ == "__main__":
    main()

"""Pools of candidate queries: which trajectories each choice-type query shows."""

from __future__ import annotations

import functools

import numpy as np

from rewardlearn.feedback.choices import Choice, Ranking, WeakComparison
from rewardlearn.humans.domains import make_domain

__all__ = ["members", "pool", "pool_members", "spread_subset"]


def spread_subset(samples: np.ndarray, k: int) -> np.ndarray:
    """About k evenly spaced particles.

    Resampled particles are ordered by their ancestors, so the first k would favour a few.
    """
    return samples[:: -(-len(samples) // k)]


def pool_members(settings: dict) -> np.ndarray:
    """``(m, K)`` trajectory indices of each query of a session's pool."""
    return members(settings["env"], int(settings["pool_seed"]), settings["query"],
                    settings["options"])  # fmt: skip


@functools.lru_cache(maxsize=32)
def members(env: str, pool_seed: int, kind: str, options: int) -> np.ndarray:
    """``(m, K)`` trajectory indices of each query of the pool."""
    n = len(make_domain(env, pool_seed).features)
    if kind == "comparison":
        return np.stack(np.triu_indices(n, k=1), axis=1)
    rng = np.random.default_rng([pool_seed, options])
    subsets = np.argsort(rng.random((600, n)), axis=1)[:, :options]
    return np.unique(np.sort(subsets, axis=1), axis=0)


@functools.lru_cache(maxsize=32)
def pool(env, pool_seed, kind, options, beta, tie) -> Choice:
    """The pool of candidate queries as one batched feedback object (answers left out)."""
    features = make_domain(env, pool_seed).features[members(env, pool_seed, kind, options)]
    if kind == "comparison":
        return WeakComparison(features, beta=beta, tie=tie)
    return (Ranking if kind == "ranking" else Choice)(features, beta=beta)

"""Pools of candidate queries: which trajectories each pool query shows.

A kind's :meth:`~rewardlearn.humans.kinds.pooled.PoolKind.pool_members` says which subsets
of the domain's trajectories it asks about, and its
:meth:`~rewardlearn.humans.kinds.pooled.PoolKind.batch` the feedback object they make.
"""

from __future__ import annotations

import functools

import numpy as np

from rewardlearn.feedback.choices import Choice
from rewardlearn.humans.domains import make_domain

__all__ = ["members", "pool", "pool_members", "spread_subset"]


def spread_subset(samples: np.ndarray, k: int) -> np.ndarray:
    """About k evenly spaced particles.

    Resampled particles are ordered by their ancestors, so the first k would favour a few.
    """
    return samples[:: -(-len(samples) // k)]


def pool_members(settings) -> np.ndarray:
    """``(m, K)`` trajectory indices of each query of a session's pool.

    Args:
        settings: A :class:`rewardlearn.humans.settings.SessionSettings` or its dict.
    """
    values = settings if isinstance(settings, dict) else settings.to_dict()
    return members(values["env"], int(values["pool_seed"]), values["query"], values["options"])


@functools.lru_cache(maxsize=32)
def members(env: str, pool_seed: int, kind: str, options: int) -> np.ndarray:
    """``(m, K)`` trajectory indices of each query of the pool."""
    from rewardlearn.humans.kinds import get_kind

    n = len(make_domain(env, pool_seed).features)
    return get_kind(kind).pool_members(n, pool_seed, options)


@functools.lru_cache(maxsize=32)
def pool(env, pool_seed, kind, options, beta, tie) -> Choice:
    """The pool of candidate queries as one batched feedback object (answers left out)."""
    from rewardlearn.humans.kinds import get_kind

    features = make_domain(env, pool_seed).features[members(env, pool_seed, kind, options)]
    return get_kind(kind).batch(features, None, beta, tie)

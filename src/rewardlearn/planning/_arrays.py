"""Backups shared by the planners, on the internal layout of :mod:`rewardlearn.envs.shapes`.

One sparse product ``backup_matrix @ V`` backs up every reward of a batch at once, and
reductions over actions run over contiguous blocks.
"""

from __future__ import annotations

import numpy as np

from rewardlearn.envs.mdp import TabularMDP
from rewardlearn.envs.shapes import (  # noqa: F401 - the planners import them from here
    VALUE_LIMIT,
    check_value_range,
    effective_steps,
    policy_to_internal,
    resolve_horizon,
    reward_table,
    reward_to_internal,
    to_public,
    unambiguous_batch,
    values_to_internal,
)


def discounted_backup_matrix(mdp: TabularMDP, gamma: float | None = None):
    """``gamma * backup_matrix``, so a backup is one product with no separate scaling."""
    return mdp.backup_matrix * (mdp.gamma if gamma is None else gamma)


def backup(matrix, V: np.ndarray, n_actions: int) -> np.ndarray:
    """``matrix @ V`` read as ``(A, S, n)``; ``matrix`` is (a multiple of) the backup matrix."""
    S, n = V.shape
    if n == 1:
        return (matrix @ V[:, 0]).reshape(n_actions, S, 1)
    return (matrix @ V).reshape(n_actions, S, n)


def push_forward(mdp: TabularMDP, joint: np.ndarray) -> np.ndarray:
    """Next-state distribution ``(S, n)`` from state-action mass ``joint`` ``(A, S, n)``."""
    A, S, n = joint.shape
    flat = joint.reshape(A * S, n)
    if n == 1:
        return (mdp.forward_matrix @ flat[:, 0]).reshape(S, 1)
    return mdp.forward_matrix @ flat


def iteration_bound(gamma: float, tol: float, scale: float) -> int:
    """Iterations after which a gamma-contraction started within ``scale`` has residual < tol.

    The residual after k steps is at most ``(1 + gamma) * gamma**k * scale``, where ``scale``
    bounds the initial distance to the fixed point.
    """
    if gamma == 0.0 or scale == 0.0:
        return 2
    k = np.log(tol / ((1.0 + gamma) * scale)) / np.log(gamma)
    return int(min(max(np.ceil(k), 1) + 2, 10_000_000))


def span_stop(change: np.ndarray, gamma: float, tol: float) -> tuple[float, np.ndarray | None]:
    """Span-seminorm stopping test with the MacQueen extrapolation (Puterman 1994, section 6.6).

    For a monotone operator with ``T(V + c) = T V + gamma c`` (a Bellman operator whose
    transitions are stochastic), if ``change = T V - V`` then
    ``V' = T V + gamma / (1 - gamma) * (min change + max change) / 2`` has Bellman residual at
    most ``gamma * span(change) / 2`` and lies within ``gamma span / (2 (1 - gamma))`` of the
    fixed point. The span often shrinks far faster than the sup norm.

    Args:
        change: ``(S, n)`` last change of the iterate, per batch column.
        gamma: Discount factor.
        tol: Target Bellman residual.

    Returns:
        The residual bound (max over columns) and, when it is below ``tol``, the
        ``(n,)`` offsets to add to ``T V``; otherwise None.
    """
    low, high = change.min(axis=0), change.max(axis=0)
    bound = float(np.max(high - low)) * gamma / 2.0
    if bound >= tol:
        return bound, None
    return bound, gamma / (1.0 - gamma) * (low + high) / 2.0


CHUNK_ELEMENTS = 131_072
"""Entries of one ``(A, S, k)`` work array in a batch chunk: about 1 MB, so the arrays of a
backup stay in a core's cache. Measured on 16x16 grids, chunks of this size back up a batch
of 1,000 rewards about 1.7 times faster than one array of the whole batch."""


def column_chunks(n: int, row_size: int) -> list[slice]:
    """Slices of the batch axis such that ``row_size * chunk`` is about ``CHUNK_ELEMENTS``."""
    width = max(1, CHUNK_ELEMENTS // max(row_size, 1))
    return [slice(start, min(start + width, n)) for start in range(0, n, width)]

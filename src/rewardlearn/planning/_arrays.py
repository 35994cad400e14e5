"""Backups shared by the planners, on the internal layout of :mod:`rewardlearn.envs.shapes`.

One sparse product ``backup_matrix @ V`` backs up every reward of a batch at once, and
reductions over actions run over contiguous blocks.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import _sparsetools

from rewardlearn._validation import PROBABILITY_ATOL, as_float_array
from rewardlearn.envs.mdp import TabularMDP
from rewardlearn.envs.shapes import (  # noqa: F401 - the planners import them from here
    VALUE_LIMIT,
    check_value_range,
    effective_steps,
    resolve_horizon,
    reward_table,
    reward_to_internal,
    to_public,
    unambiguous_batch,
    values_to_internal,
)


def policy_to_internal(mdp: TabularMDP, policy, horizon: int | None) -> tuple[np.ndarray, bool]:
    """``rewardlearn.envs.shapes.policy_to_internal`` in fewer passes, with identical results.

    The row sums are computed once (for the check and the rescaling) and the rescaled
    policy is written straight into the internal layout.
    """
    pi = _policy_array(mdp, policy, horizon)
    sums = _checked_sums(pi, pi.sum(axis=-1))
    if pi.ndim == 2:
        internal = (pi / sums[:, None]).T[:, :, None]
        return (internal if horizon is None else internal[None]), False
    if horizon is None:  # (n, S, A) -> (A, S, n)
        order, sums = (2, 1, 0), sums.T[None]
    elif pi.ndim == 3:  # (H, S, A) -> (H, A, S, 1)
        order, sums = (0, 2, 1), sums[:, None, :]
    else:  # (n, H, S, A) -> (H, A, S, n)
        order, sums = (1, 3, 2, 0), sums.transpose(1, 2, 0)[:, None]
    view = pi.transpose(order)
    internal = np.empty(view.shape)
    np.divide(view, sums, out=internal)
    if horizon is not None and pi.ndim == 3:
        return internal[..., None], False
    return internal, True


def _policy_array(mdp: TabularMDP, policy, horizon: int | None) -> np.ndarray:
    S, A = mdp.n_states, mdp.n_actions
    pi = as_float_array(policy, "policy", ndim=(2, 3) if horizon is None else (2, 3, 4))
    if pi.shape[-2:] != (S, A):
        raise ValueError(
            f"policy: expected the last two dimensions (S, A) = ({S}, {A}), got {pi.shape}"
        )
    if pi.min() < 0:
        raise ValueError("policy: action probabilities must be non-negative")
    if horizon is not None and pi.ndim > 2 and pi.shape[-3] not in (1, horizon):
        raise ValueError(
            f"policy: a time-indexed policy needs {horizon} steps (the horizon) or 1, got "
            f"{pi.shape[-3]}; with a horizon, pass a batch of stationary policies as (n, 1, S, A)"
        )
    return pi


def _checked_sums(pi: np.ndarray, sums: np.ndarray) -> np.ndarray:
    """``sums``, the action totals of ``pi``, once each is checked to be 1 within tolerance."""
    error = np.subtract(sums, 1.0)
    np.abs(error, out=error)
    if not error.max() <= 10 * PROBABILITY_ATOL:  # NaN fails too
        index = tuple(int(i) for i in np.argwhere(~(error <= 10 * PROBABILITY_ATOL))[0])
        raise ValueError(
            f"policy: each state's action probabilities must sum to 1, found "
            f"{float(sums[index]):.12g} at index {index}"
        )
    return sums


def state_major_policy(mdp: TabularMDP, policy, horizon: int) -> tuple[np.ndarray, np.ndarray]:
    """One policy over a horizon, checked as by :func:`policy_to_internal`, in its own layout.

    The policy is stationary ``(S, A)`` or time-indexed ``(H or 1, S, A)``.

    Returns:
        The policy as ``(H or 1, S, A)`` (a view where possible) and its action totals
        ``(H or 1, S)``, each within ``10 * PROBABILITY_ATOL`` of 1: dividing by them is
        what normalises the policy. The totals come from one matrix product, far faster
        than a reduction over the short action axis.
    """
    pi = _policy_array(mdp, policy, horizon)
    if pi.ndim == 4:
        raise ValueError("policy: expected one policy, (S, A) or (H, S, A)")
    sums = _checked_sums(pi, pi @ np.ones(pi.shape[-1]))  # indices as given, in errors
    return pi.reshape(-1, *pi.shape[-2:]), sums.reshape(-1, pi.shape[-2])


def discounted_backup_matrix(mdp: TabularMDP, gamma: float | None = None):
    """``gamma * backup_matrix``, so a backup is one product with no separate scaling."""
    if gamma is None or gamma == mdp.gamma:
        return mdp.discounted_backup_matrix
    return mdp.backup_matrix * gamma


def backup(matrix, V: np.ndarray, n_actions: int) -> np.ndarray:
    """``matrix @ V`` read as ``(A, S, n)``; ``matrix`` is (a multiple of) the backup matrix."""
    S, n = V.shape
    if n == 1:
        return (matrix @ V[:, 0]).reshape(n_actions, S, 1)
    return (matrix @ V).reshape(n_actions, S, n)


def product_into(matrix, x: np.ndarray, out: np.ndarray) -> np.ndarray:
    """``out[...] = matrix @ x`` for a CSR ``matrix`` and C-contiguous ``x`` ``(m,)`` or ``(m, n)``.

    The same arithmetic as ``matrix @ x`` (each row summed in order from zero), without
    allocating the result or scipy's per-call dispatch: planners call it once per step.
    """
    rows, cols = matrix.shape
    if not out.flags.c_contiguous:  # the kernels write through a flat view
        raise ValueError("out: expected a C-contiguous array")
    out.fill(0.0)
    if x.ndim == 1:
        _sparsetools.csr_matvec(rows, cols, matrix.indptr, matrix.indices, matrix.data, x, out)
    else:
        _sparsetools.csr_matvecs(
            rows, cols, x.shape[1], matrix.indptr, matrix.indices, matrix.data, x.ravel(),
            out.reshape(-1),
        )  # fmt: skip
    return out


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

"""Value iteration, batched over rewards (Bellman 1957; Puterman 1994, section 6.3)."""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from functools import partial

import numpy as np

from rewardlearn._validation import (
    as_float_array,
    check_axis,
    check_bool,
    check_nonnegative,
    check_optional_positive_int,
    check_tol,
)
from rewardlearn.envs.mdp import TabularMDP, check_tabular_mdp
from rewardlearn.exceptions import ConvergenceWarning
from rewardlearn.planning._arrays import (
    backup,
    check_value_range,
    column_chunks,
    discounted_backup_matrix,
    iteration_bound,
    resolve_horizon,
    reward_to_internal,
    to_public,
    values_to_internal,
)
from rewardlearn.planning._iterate import iterate

__all__ = ["PlanningResult", "greedy_policy", "value_iteration"]


@dataclass(frozen=True)
class PlanningResult:
    """What a planner returns.

    Shapes carry a leading ``n`` when the reward was a batch, and a time axis ``H`` for a
    finite horizon: ``V`` is ``([n,] [H,] S)``, ``Q`` and ``policy`` are ``([n,] [H,] S, A)``.

    Attributes:
        V: State values, ``V = max_a Q`` (or the soft maximum).
        Q: State-action values.
        policy: Action probabilities.
        n_iter: Backups performed (H for a finite horizon).
        residual: The stopping statistic, a bound on the Bellman residual of ``V`` (0 for a
            finite horizon, which is exact).
        converged: Whether ``residual < tol`` was reached.
    """

    V: np.ndarray
    Q: np.ndarray
    policy: np.ndarray
    n_iter: int
    residual: float
    converged: bool


def greedy_policy(Q, *, tie_tol: float = 0.0, axis: int = -1) -> np.ndarray:
    """The greedy policy of ``Q``, sharing probability equally among tied actions.

    Args:
        Q: Action values, e.g. ``(S, A)`` or ``(n, S, A)``.
        tie_tol: Actions within ``tie_tol`` of the best count as tied.
        axis: The action axis.

    Returns:
        Probabilities of the same shape as ``Q``.
    """
    Q = as_float_array(Q, "Q")
    if Q.ndim == 0 or Q.size == 0:
        raise ValueError(f"Q: expected action values with an action axis, got shape {Q.shape}")
    axis = check_axis(axis, Q.ndim)
    return _greedy(Q, check_nonnegative(tie_tol, "tie_tol", "tolerance"), axis)


def _greedy(Q: np.ndarray, tie_tol: float, axis: int) -> np.ndarray:
    best = Q.max(axis=axis, keepdims=True) - tie_tol <= Q
    return best / best.sum(axis=axis, keepdims=True)


def default_tie_tol(Q: np.ndarray, gamma: float, tol: float | None) -> float:
    """Ties to within rounding, widened by the value error left by stopping at ``tol``."""
    rounding = 1e-10 * (1.0 + float(np.max(np.abs(Q), initial=0.0)))
    if tol is None:
        return rounding
    return max(rounding, 2.0 * gamma * tol / (1.0 - gamma))


def value_iteration(
    mdp: TabularMDP,
    reward,
    *,
    tol: float = 1e-8,
    max_iter: int | None = None,
    V0=None,
    horizon: int | None = None,
    tie_tol: float | None = None,
    extrapolate: bool = True,
) -> PlanningResult:
    """Optimal values and greedy policies for one reward or a batch of rewards.

    Discounted infinite horizon: iterates ``V <- max_a [R + gamma P V]`` from ``V0``. The
    returned ``V`` has Bellman residual ``||T V - V||_inf < tol``, so it lies within
    ``tol / (1 - gamma)`` of V*. Without terminal states the iteration stops on the span of
    the change and extrapolates (Puterman 1994, section 6.6), which is exact to the same
    tolerance and usually needs far fewer backups; with terminal states it stops on the
    sup norm of the change. Finite horizon H: exact backward induction with ``V_H = 0``.

    Args:
        mdp: The MDP.
        reward: ``(S,)``, ``(S, A)``, or a batch ``(n, S)`` / ``(n, S, A)``.
        tol: Target Bellman residual.
        max_iter: Iteration cap; by default the number the contraction bound guarantees.
        V0: Warm start ``(S,)`` or ``(n, S)`` (infinite horizon only).
        horizon: Finite horizon; defaults to ``mdp.horizon``.
        tie_tol: Tolerance for tied actions in the greedy policy; by default rounding error
            plus ``2 * gamma * tol / (1 - gamma)``.
        extrapolate: Stop on the span of the change and extrapolate where the MDP allows it
            (no terminal states); False gives the classic sup-norm stopping rule.

    Returns:
        A :class:`PlanningResult`.
    """
    check_tabular_mdp(mdp)
    tol = check_tol(tol)
    max_iter = check_optional_positive_int(max_iter, "max_iter")
    if tie_tol is not None:
        tie_tol = check_nonnegative(tie_tol, "tie_tol", "tolerance")
    extrapolate = check_bool(extrapolate, "extrapolate")
    R, batched = reward_to_internal(mdp, reward)
    H = resolve_horizon(mdp, horizon)
    check_value_range(mdp, R, H)
    if H is not None:
        if V0 is not None:
            values_to_internal(mdp, V0, R.shape[-1])  # checked, though a horizon needs no start
        V, Q = _backward_induction(mdp, R, H)
        tie = default_tie_tol(Q, mdp.gamma, None) if tie_tol is None else tie_tol
        policy = _greedy(Q, tie, -3)
        return PlanningResult(
            to_public(V, batched), to_public(Q, batched, actions=True),
            to_public(policy, batched, actions=True), H, 0.0, True,
        )  # fmt: skip
    if mdp.gamma >= 1.0:
        raise ValueError("gamma: an infinite-horizon problem needs gamma < 1 (or give a horizon)")
    V, Q, iteration, residual = _chunked_fixed_point(mdp, R, V0, tol, max_iter, extrapolate)
    converged = residual < tol
    if not converged:
        warnings.warn(
            f"value_iteration stopped after {iteration} iterations with residual {residual:.3g} "
            f"> tol {tol:g}",
            ConvergenceWarning,
            stacklevel=2,
        )
    tie = default_tie_tol(Q, mdp.gamma, tol) if tie_tol is None else tie_tol
    policy = _greedy(Q, tie, 0)
    return PlanningResult(
        to_public(V, batched), to_public(Q, batched, actions=True),
        to_public(policy, batched, actions=True), iteration, residual, converged,
    )  # fmt: skip


def _chunked_fixed_point(
    mdp: TabularMDP, R: np.ndarray, V0, tol: float, max_iter: int | None, extrapolate: bool
) -> tuple[np.ndarray, np.ndarray, int, float]:
    """Discounted value iteration on internal arrays, ``V (S, n)`` and ``Q (A, S, n)``.

    The batch is processed in cache-sized chunks (see ``column_chunks``), each stopping as
    soon as its own rewards have converged.
    """
    gamma, S, A, n = mdp.gamma, mdp.n_states, mdp.n_actions, R.shape[-1]
    V = np.zeros((S, n)) if V0 is None else values_to_internal(mdp, V0, n)
    if max_iter is None:
        scale = np.max(np.abs(V), initial=0.0) + np.max(np.abs(R)) / (1.0 - gamma)
        max_iter = iteration_bound(gamma, tol, scale)
    matrix = discounted_backup_matrix(mdp)
    options = {
        "gamma": gamma, "tol": tol, "max_iter": max_iter,
        "extrapolate": extrapolate and not mdp.terminal.any(),
    }  # fmt: skip
    Q = np.empty((A, S, n))
    iterations, residual = 0, 0.0
    for cols in column_chunks(n, A * S):
        done = iterate(partial(_hard_step, matrix, R[..., cols], A), V[:, cols], **options)
        V[:, cols] = done.source + done.change
        Q[..., cols] = done.extras
        iterations, residual = max(iterations, done.n_iter), max(residual, done.residual)
    return V, Q, iterations, residual


def _hard_step(matrix, R: np.ndarray, A: int, V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One Bellman optimality backup: the change of V and the action values ``(A, S, k)``."""
    Q = backup(matrix, V, A)
    Q += R
    return Q.max(axis=0) - V, Q


def _backward_induction(mdp: TabularMDP, R: np.ndarray, H: int) -> tuple[np.ndarray, np.ndarray]:
    """Exact finite-horizon values ``(H, S, n)`` and action values ``(H, A, S, n)``."""
    S, A, n = mdp.n_states, mdp.n_actions, R.shape[-1]
    matrix = discounted_backup_matrix(mdp)
    V = np.empty((H, S, n))
    Q = np.empty((H, A, S, n))
    V_next = np.zeros((S, n))
    for t in range(H - 1, -1, -1):
        np.add(backup(matrix, V_next, A), R, out=Q[t])
        V_next = Q[t].max(axis=0)
        V[t] = V_next
    return V, Q

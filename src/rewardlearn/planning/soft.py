"""Soft (maximum-entropy) value iteration and Boltzmann policies.

The soft backup replaces the max of value iteration by a log-sum-exp,
``V(s) = (1 / beta) log sum_a exp(beta Q(s, a))`` with ``Q = R + gamma P V``, and the policy
is ``pi(a | s) = exp(beta (Q(s, a) - V(s)))`` (Ziebart 2010, Eq. 6.5-6.6; Ziebart et al.
2008, Algorithm 1). As ``beta`` grows it tends to value iteration:
``0 <= V_soft - V* <= log(A) / (beta (1 - gamma))``.

Internally everything is computed on the ``beta``-scaled quantities ``beta Q`` and
``beta V``, with every exponent shifted by the current value estimate, which keeps
beta = 1e4 as stable as beta = 1.
"""

from __future__ import annotations

import warnings

import numpy as np

from rewardlearn.envs.mdp import TabularMDP
from rewardlearn.exceptions import ConvergenceWarning
from rewardlearn.planning._arrays import (
    backup,
    column_chunks,
    discounted_backup_matrix,
    iteration_bound,
    resolve_horizon,
    reward_to_internal,
    span_stop,
    to_public,
    values_to_internal,
)
from rewardlearn.planning.value_iteration import PlanningResult, check_tol, value_iteration

__all__ = ["boltzmann_policy", "soft_value_iteration", "softmax_policy"]

# exponential sums outside this range are recomputed with the exact max shift
_SAFE_SUM = (1e-280, 1e280)


def _check_beta(beta) -> float:
    beta = float(beta)
    if not np.isfinite(beta) or beta <= 0:
        raise ValueError(f"beta: expected a positive finite inverse temperature, got {beta}")
    return beta


def softmax_policy(Q, beta: float = 1.0, *, axis: int = -1) -> np.ndarray:
    """Boltzmann policy ``pi(a | s) proportional to exp(beta Q(s, a))``, computed stably.

    Args:
        Q: Action values, e.g. ``(S, A)``, ``(n, S, A)`` or ``(n, H, S, A)``.
        beta: Inverse temperature (rationality).
        axis: The action axis.

    Returns:
        Probabilities of the same shape as ``Q``.
    """
    beta = _check_beta(beta)
    Z = beta * np.asarray(Q, dtype=np.float64)
    Z -= Z.max(axis=axis, keepdims=True)
    with np.errstate(under="ignore"):
        np.exp(Z, out=Z)
    Z /= Z.sum(axis=axis, keepdims=True)
    return Z


def boltzmann_policy(mdp: TabularMDP, reward, *, beta: float, **planner_options) -> np.ndarray:
    """The Boltzmann-rational policy over optimal action values, ``softmax(beta Q*)``.

    This is the expert model of Bayesian IRL (Ramachandran & Amir 2007, Eq. 2): it plans
    with :func:`value_iteration`, then softens the optimal ``Q*``. Contrast
    :func:`soft_value_iteration`, whose values already account for future softness.

    Args:
        mdp: The MDP.
        reward: ``(S,)``, ``(S, A)``, ``(n, S)`` or ``(n, S, A)``.
        beta: Inverse temperature.
        **planner_options: Passed to :func:`value_iteration` (``tol``, ``horizon``, ...).

    Returns:
        Policy ``([n,] [H,] S, A)``.
    """
    result = value_iteration(mdp, reward, **planner_options)
    return softmax_policy(result.Q, beta)


def _soft_step(
    matrix, scaled_reward: np.ndarray, U: np.ndarray, work: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One soft backup on scaled values ``U = beta V`` of shape ``(S, n)``.

    Returns:
        ``shifted = beta Q - U`` ``(A, S, n)``; the change ``L`` with ``U_new = U + L``; and
        the action sums ``total`` such that ``work / total`` is the new policy.
    """
    shifted = backup(matrix, U, work.shape[0])
    shifted += scaled_reward - U
    with np.errstate(over="ignore", under="ignore"):
        np.exp(shifted, out=work)
        total = work.sum(axis=0)
        if np.all((total > _SAFE_SUM[0]) & (total < _SAFE_SUM[1])):
            return shifted, np.log(total), total
        peak = shifted.max(axis=0)
        np.exp(shifted - peak, out=work)
        total = work.sum(axis=0)
        return shifted, peak + np.log(total), total


def soft_value_iteration(
    mdp: TabularMDP,
    reward,
    *,
    beta: float = 1.0,
    horizon: int | None = None,
    tol: float = 1e-8,
    max_iter: int | None = None,
    V0=None,
    extrapolate: bool = True,
) -> PlanningResult:
    """Soft value iteration, batched over rewards.

    The stopping rule is that of :func:`value_iteration`: the returned ``V`` has soft
    Bellman residual below ``tol`` (span-based with extrapolation when there are no
    terminal states, sup-norm otherwise).

    Args:
        mdp: The MDP.
        reward: ``(S,)``, ``(S, A)``, or a batch ``(n, S)`` / ``(n, S, A)``.
        beta: Inverse temperature; large values approach hard value iteration.
        horizon: Finite horizon (time-indexed results with ``V_H = 0``); defaults to
            ``mdp.horizon``. Without one the discounted fixed point is computed.
        tol: Target Bellman residual (infinite horizon).
        max_iter: Iteration cap; by default the number the contraction bound guarantees.
        V0: Warm start ``(S,)`` or ``(n, S)`` (infinite horizon only).
        extrapolate: As for :func:`value_iteration`.

    Returns:
        A :class:`PlanningResult` whose ``policy`` is the soft-optimal (maximum causal
        entropy) policy, ``([n,] [H,] S, A)``.
    """
    beta = _check_beta(beta)
    tol = check_tol(tol)
    R, batched = reward_to_internal(mdp, reward)
    scaled_reward = beta * R
    H = resolve_horizon(mdp, horizon)
    if H is not None:
        U, Z, policy = _soft_backward_induction(mdp, scaled_reward, H)
        return PlanningResult(
            to_public(U / beta, batched), to_public(Z / beta, batched, actions=True),
            to_public(policy, batched, actions=True), H, 0.0, True,
        )  # fmt: skip
    if mdp.gamma >= 1.0:
        raise ValueError("gamma: an infinite-horizon problem needs gamma < 1 (or give a horizon)")
    gamma, S, A, n = mdp.gamma, mdp.n_states, mdp.n_actions, R.shape[-1]
    U = np.zeros((S, n)) if V0 is None else beta * values_to_internal(mdp, V0, n)
    if max_iter is None:
        soft_scale = np.max(np.abs(R)) + np.log(A) / beta
        scale = np.max(np.abs(U), initial=0.0) / beta + soft_scale / (1.0 - gamma)
        max_iter = iteration_bound(gamma, tol, scale)
    matrix = discounted_backup_matrix(mdp)
    stochastic = extrapolate and not mdp.terminal.any()
    Z, policy = np.empty((A, S, n)), np.empty((A, S, n))
    iterations, residual = 0, 0.0
    for cols in column_chunks(n, A * S):  # cache-sized pieces of the batch
        U[:, cols], Z[..., cols], policy[..., cols], chunk_iterations, chunk_residual = (
            _soft_fixed_point(
                matrix, scaled_reward[..., cols], U[:, cols], gamma, tol * beta, max_iter,
                stochastic,
            )
        )  # fmt: skip
        iterations = max(iterations, chunk_iterations)
        residual = max(residual, chunk_residual / beta)
    converged = residual < tol
    if not converged:
        warnings.warn(
            f"soft_value_iteration stopped after {iterations} iterations with residual "
            f"{residual:.3g} > tol {tol:g}",
            ConvergenceWarning,
            stacklevel=2,
        )
    return PlanningResult(
        to_public(U / beta, batched), to_public(Z / beta, batched, actions=True),
        to_public(policy, batched, actions=True), iterations, residual, converged,
    )  # fmt: skip


def _soft_fixed_point(
    matrix,
    scaled_reward: np.ndarray,
    U: np.ndarray,
    gamma: float,
    scaled_tol: float,
    max_iter: int,
    stochastic: bool,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, float]:
    """Discounted soft value iteration for one chunk of the batch, on scaled quantities.

    Returns:
        ``beta V`` (S, k), ``beta Q`` (A, S, k), the policy (A, S, k), the number of
        backups and the residual bound (in scaled units).
    """
    work = np.empty((matrix.shape[0] // U.shape[0], *U.shape))
    residual, iteration = np.inf, 0
    for iteration in range(1, max_iter + 1):
        source = U  # the values this step backs up
        shifted, change, total = _soft_step(matrix, scaled_reward, source, work)
        if stochastic:
            residual, offset = span_stop(change, gamma, scaled_tol)
            if offset is not None:
                source = source + change + offset
                shifted, change, total = _soft_step(matrix, scaled_reward, source, work)
                iteration += 1
                break
        else:
            residual = float(np.max(np.abs(change)))
            if residual < scaled_tol:
                break
        U = source + change
    return source + change, shifted + source, work / total, iteration, residual


def _soft_backward_induction(
    mdp: TabularMDP, scaled_reward: np.ndarray, H: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Finite-horizon soft backup: ``beta V`` (H, S, n), ``beta Q`` and pi (H, A, S, n)."""
    S, A, n = mdp.n_states, mdp.n_actions, scaled_reward.shape[-1]
    matrix = discounted_backup_matrix(mdp)
    U = np.empty((H, S, n))
    Z = np.empty((H, A, S, n))
    policy = np.empty((H, A, S, n))
    U_next = np.zeros((S, n))
    with np.errstate(under="ignore"):
        for t in range(H - 1, -1, -1):
            np.add(backup(matrix, U_next, A), scaled_reward, out=Z[t])
            peak = Z[t].max(axis=0)
            np.subtract(Z[t], peak, out=policy[t])
            np.exp(policy[t], out=policy[t])
            total = policy[t].sum(axis=0)
            policy[t] /= total
            U_next = peak + np.log(total)
            U[t] = U_next
    return U, Z, policy

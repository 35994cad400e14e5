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
from functools import partial

import numpy as np

from rewardlearn._validation import (
    as_float_array,
    check_axis,
    check_bool,
    check_optional_positive_int,
    check_positive,
    check_tol,
)
from rewardlearn.envs.mdp import TabularMDP, check_tabular_mdp
from rewardlearn.exceptions import ConvergenceWarning
from rewardlearn.planning._arrays import (
    VALUE_LIMIT,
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
from rewardlearn.planning.value_iteration import PlanningResult, value_iteration

__all__ = ["boltzmann_policy", "soft_value_iteration", "softmax_policy"]

# exponential sums outside this range are recomputed with the exact max shift
_SAFE_SUM = (1e-280, 1e280)


def _check_beta(beta) -> float:
    return check_positive(beta, "beta", "finite inverse temperature")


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
    Q = as_float_array(Q, "Q")
    if Q.ndim == 0 or Q.size == 0:
        raise ValueError(f"Q: expected action values with an action axis, got shape {Q.shape}")
    axis = check_axis(axis, Q.ndim)
    with np.errstate(over="ignore"):
        Z = beta * Q
    if not np.all(np.isfinite(Z)):
        raise ValueError("beta, Q: beta * Q overflows the floating-point range")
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
    beta = _check_beta(beta)
    result = value_iteration(mdp, reward, **planner_options)
    return softmax_policy(result.Q, beta)


def _soft_step(
    matrix, scaled_reward: np.ndarray, work: np.ndarray, U: np.ndarray
) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """One soft backup on scaled values ``U = beta V`` of shape ``(S, n)``.

    The exponents are shifted by ``U`` itself, a close estimate of the result once the
    iteration is under way, which saves a pass to find the max; if a sum leaves the safe
    range the step is redone with the exact max shift.

    Returns:
        The change ``L`` with ``U_new = U + L``, and ``(shifted, total)`` where
        ``shifted = beta Q - U`` ``(A, S, n)`` and ``work / total`` is the new policy.
    """
    shifted = backup(matrix, U, work.shape[0])
    shifted += scaled_reward - U
    with np.errstate(over="ignore", under="ignore"):
        np.exp(shifted, out=work)
        total = work.sum(axis=0)
        if np.all((total > _SAFE_SUM[0]) & (total < _SAFE_SUM[1])):
            return np.log(total), (shifted, total)
        peak = shifted.max(axis=0)
        np.exp(shifted - peak, out=work)
        total = work.sum(axis=0)
        return peak + np.log(total), (shifted, total)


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
    check_tabular_mdp(mdp)
    beta = _check_beta(beta)
    tol = check_tol(tol)
    max_iter = check_optional_positive_int(max_iter, "max_iter")
    extrapolate = check_bool(extrapolate, "extrapolate")
    R, batched = reward_to_internal(mdp, reward)
    H = resolve_horizon(mdp, horizon)
    check_value_range(mdp, R, H, beta)
    scaled_reward = beta * R
    if H is not None:
        if V0 is not None:
            values_to_internal(mdp, V0, R.shape[-1])  # checked, though a horizon needs no start
        U, Z, policy = _soft_backward_induction(mdp, scaled_reward, H)
        return PlanningResult(
            to_public(U / beta, batched), to_public(Z / beta, batched, actions=True),
            to_public(policy, batched, actions=True), H, 0.0, True,
        )  # fmt: skip
    if mdp.gamma >= 1.0:
        raise ValueError("gamma: an infinite-horizon problem needs gamma < 1 (or give a horizon)")
    gamma, S, A, n = mdp.gamma, mdp.n_states, mdp.n_actions, R.shape[-1]
    U = np.zeros((S, n)) if V0 is None else values_to_internal(mdp, V0, n)
    if V0 is not None and beta * np.max(np.abs(U), initial=0.0) > VALUE_LIMIT:
        raise ValueError("V0, beta: beta * V0 is beyond the planners' floating-point range")
    U *= beta
    if max_iter is None:
        soft_scale = np.max(np.abs(R)) + np.log(A) / beta
        scale = np.max(np.abs(U), initial=0.0) / beta + soft_scale / (1.0 - gamma)
        max_iter = iteration_bound(gamma, tol, scale)
    matrix = discounted_backup_matrix(mdp)
    options = {
        "gamma": gamma, "tol": tol * beta, "max_iter": max_iter,
        "extrapolate": extrapolate and not mdp.terminal.any(),
    }  # fmt: skip
    Z, policy = np.empty((A, S, n)), np.empty((A, S, n))
    iterations, residual = 0, 0.0
    for cols in column_chunks(n, A * S):  # cache-sized pieces of the batch
        work = np.empty((A, S, cols.stop - cols.start))
        step = partial(_soft_step, matrix, scaled_reward[..., cols], work)
        done = iterate(step, U[:, cols], **options)
        shifted, total = done.extras
        U[:, cols] = done.source + done.change
        Z[..., cols] = shifted + done.source
        policy[..., cols] = work / total
        iterations, residual = max(iterations, done.n_iter), max(residual, done.residual / beta)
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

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

import os
import warnings
from concurrent.futures import ThreadPoolExecutor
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
    product_into,
    resolve_horizon,
    reward_to_internal,
    to_public,
    values_to_internal,
)
from rewardlearn.planning._iterate import iterate
from rewardlearn.planning.value_iteration import PlanningResult, value_iteration

__all__ = ["boltzmann_policy", "soft_value_iteration", "softmax_policy"]

THREADS = min(2, os.cpu_count() or 1)
"""Threads over the chunks of a batch in infinite-horizon soft value iteration. The chunks
are independent columns, so the results are those of the serial loop, bit for bit."""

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
        if total.min() > _SAFE_SUM[0] and total.max() < _SAFE_SUM[1]:  # no NaN: finite input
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
        V, Q, policy = _soft_backward_induction(mdp, scaled_reward, H, beta, batched)
        return PlanningResult(V, Q, policy, H, 0.0, True)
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

    def solve(cols: slice) -> tuple[int, float]:
        work = np.empty((A, S, cols.stop - cols.start))
        step = partial(_soft_step, matrix, scaled_reward[..., cols], work)
        done = iterate(step, U[:, cols], **options)
        shifted, total = done.extras
        U[:, cols] = done.source + done.change
        Z[..., cols] = shifted + done.source
        np.divide(work, total, out=policy[..., cols])
        return done.n_iter, done.residual / beta

    chunks = column_chunks(n, A * S)  # cache-sized pieces of the batch, solved independently
    if len(chunks) > 1 and THREADS > 1:  # numpy and scipy release the GIL inside each step
        with ThreadPoolExecutor(min(THREADS, len(chunks))) as pool:
            outcomes = list(pool.map(solve, chunks))
    else:
        outcomes = [solve(cols) for cols in chunks]
    iterations = max(count for count, _ in outcomes)
    residual = max(0.0, *(value for _, value in outcomes))
    converged = residual < tol
    if not converged:
        warnings.warn(
            f"soft_value_iteration stopped after {iterations} iterations with residual "
            f"{residual:.3g} > tol {tol:g}",
            ConvergenceWarning,
            stacklevel=2,
        )
    if beta != 1.0:  # x / 1.0 is x: skip the copy
        U /= beta
        Z /= beta
    V, Q = to_public(U, batched), to_public(Z, batched, actions=True)
    Z = None  # free the internal array before the policy is converted
    policy = to_public(policy, batched, actions=True)
    return PlanningResult(V, Q, policy, iterations, residual, converged)


def _soft_backward_induction(
    mdp: TabularMDP, scaled_reward: np.ndarray, H: int, beta: float, batched: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Finite-horizon soft backup, returned in the public layout: V, Q and pi.

    Each step works on cache-sized ``(A, S, n)`` scratch arrays (one sparse product, then a
    log-sum-exp over the contiguous action blocks with the exact max shift, in place) and
    writes its slice of the results once, already transposed to ``([n,] H, S[, A])``.
    """
    S, A, n = mdp.n_states, mdp.n_actions, scaled_reward.shape[-1]
    matrix = discounted_backup_matrix(mdp)
    V, Q, policy = np.empty((n, H, S)), np.empty((n, H, S, A)), np.empty((n, H, S, A))
    Z, pt = np.empty((A, S, n)), np.empty((A, S, n))
    peak, total, U_next = np.empty((S, n)), np.empty((S, n)), np.zeros((S, n))
    reward = scaled_reward
    if n == 1:  # the same arithmetic on 2-D views, which numpy broadcasts faster
        Z, pt, reward, peak, total, U_next = (
            a[..., 0] for a in (Z, pt, reward, peak, total, U_next)
        )
    flat = Z.reshape(A * S, *Z.shape[2:])
    with np.errstate(under="ignore"):
        for t in range(H - 1, -1, -1):
            product_into(matrix, U_next, flat)
            Z += reward
            np.max(Z, axis=0, out=peak)
            np.subtract(Z, peak, out=pt)
            np.exp(pt, out=pt)
            np.sum(pt, axis=0, out=total)
            np.divide(pt.T, total.T[..., None], out=policy[:, t].reshape(pt.T.shape))
            np.log(total, out=U_next)
            U_next += peak
            if beta == 1.0:  # x / 1.0 is x: a plain copy is faster
                np.copyto(V[:, t].reshape(U_next.T.shape), U_next.T)
                np.copyto(Q[:, t].reshape(Z.T.shape), Z.T)
            else:
                np.divide(U_next.T, beta, out=V[:, t].reshape(U_next.T.shape))
                np.divide(Z.T, beta, out=Q[:, t].reshape(Z.T.shape))
    if batched:
        return V, Q, policy
    return V[0], Q[0], policy[0]

"""Policy evaluation, batched over policies and rewards."""

from __future__ import annotations

import numpy as np

from rewardlearn._validation import check_choice, check_tol
from rewardlearn.envs.mdp import TabularMDP, check_tabular_mdp
from rewardlearn.planning._arrays import (
    backup,
    check_value_range,
    discounted_backup_matrix,
    policy_to_internal,
    resolve_horizon,
    reward_to_internal,
    to_public,
)
from rewardlearn.planning._linear import METHODS, policy_transitions, solve_fixed_point

__all__ = ["policy_evaluation"]


def batch_size(n_policies: int, n_rewards: int) -> int:
    """The common batch size of policies and rewards (either may be 1)."""
    if n_policies != n_rewards and 1 not in (n_policies, n_rewards):
        raise ValueError(
            f"policy, reward: batch sizes {n_policies} and {n_rewards} differ; give equal "
            "batches, or one policy or one reward"
        )
    return max(n_policies, n_rewards)


def policy_evaluation(
    mdp: TabularMDP,
    policy,
    reward,
    *,
    horizon: int | None = None,
    tol: float = 1e-10,
    method: str = "iterative",
) -> np.ndarray:
    """State values ``V^pi`` of policies under rewards.

    Infinite horizon: solves ``V = r_pi + gamma P_pi V`` (Puterman 1994, section 6.1) for all
    policies at once as one block-diagonal system. Finite horizon H: backward recursion
    ``V_t(s) = sum_a pi_t(a|s) [R(s, a) + gamma E V_{t+1}(s')]`` with ``V_H = 0``.

    Args:
        mdp: The MDP.
        policy: ``(S, A)`` or ``(n, S, A)``; for a finite horizon ``(S, A)``, ``(H, S, A)``
            or ``(n, H or 1, S, A)``.
        reward: ``(S,)``, ``(S, A)``, ``(n, S)`` or ``(n, S, A)``. One policy may be
            evaluated under many rewards and many policies under one reward.
        horizon: Finite horizon; defaults to ``mdp.horizon``.
        tol: Target Bellman residual of the iterative solver.
        method: ``"iterative"`` (batched fixed-point iteration, O(nnz) per step) or
            ``"direct"`` (sparse LU, exact to rounding; best for structured MDPs).

    Returns:
        Values ``([n,] S)``, or ``([n,] H, S)`` for a finite horizon.
    """
    check_tabular_mdp(mdp)
    tol = check_tol(tol)
    check_choice(method, "method", METHODS)
    H = resolve_horizon(mdp, horizon)
    pi, policy_batched = policy_to_internal(mdp, policy, H)
    R, reward_batched = reward_to_internal(mdp, reward)
    check_value_range(mdp, R, H)
    n = batch_size(pi.shape[-1], R.shape[-1])
    batched = policy_batched or reward_batched
    if H is not None:
        return to_public(_finite_horizon_values(mdp, pi, R, H, n), batched)
    if mdp.gamma >= 1.0:
        raise ValueError("gamma: an infinite-horizon problem needs gamma < 1 (or give a horizon)")
    S, n_policies = mdp.n_states, pi.shape[-1]
    reward_pi = np.broadcast_to((pi * R).sum(axis=0), (S, n))
    M = policy_transitions(mdp, pi)
    options = {"tol": tol, "method": method, "stochastic": not mdp.terminal.any()}
    if n_policies == 1:
        V = solve_fixed_point(M, np.ascontiguousarray(reward_pi), mdp.gamma, **options)
    else:  # one block per policy: stack the right-hand sides in block order
        stacked = reward_pi.T.ravel()
        V = solve_fixed_point(M, stacked, mdp.gamma, n_blocks=n, **options).reshape(n, S).T
    return to_public(V, batched)


def _finite_horizon_values(
    mdp: TabularMDP, pi: np.ndarray, R: np.ndarray, H: int, n: int
) -> np.ndarray:
    """``(H, S, n)`` values of (possibly time-indexed) policies ``(H or 1, A, S, n_pi)``."""
    S, A = mdp.n_states, mdp.n_actions
    matrix = discounted_backup_matrix(mdp)
    V = np.empty((H, S, n))
    V_next = np.zeros((S, n))
    for t in range(H - 1, -1, -1):
        Q = backup(matrix, V_next, A)
        Q += R
        V_next = np.broadcast_to((pi[min(t, len(pi) - 1)] * Q).sum(axis=0), (S, n))
        V[t] = V_next
    return V

"""Values computed with dense arrays, independently of the planners, to check them."""

import numpy as np


def bellman_residual(mdp, reward, V):
    """||T V - V||_inf computed with dense arrays, independently of the planners."""
    P = mdp.dense_transitions()
    P[mdp.terminal] = 0.0
    R = np.broadcast_to(reward if reward.ndim == 2 else reward[:, None], P.shape[:2])
    Q = R + mdp.gamma * P @ V
    return np.max(np.abs(Q.max(axis=1) - V))


def dense_policy_values(mdp, policy, reward):
    """V^pi by a dense linear solve, independently of the planners."""
    P = mdp.dense_transitions()
    P[mdp.terminal] = 0.0
    R = np.broadcast_to(reward if reward.ndim == 2 else reward[:, None], P.shape[:2])
    P_pi = np.einsum("sa,sap->sp", policy, P)
    r_pi = (policy * R).sum(axis=1)
    return np.linalg.solve(np.eye(mdp.n_states) - mdp.gamma * P_pi, r_pi)

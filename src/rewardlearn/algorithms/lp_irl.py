"""Linear-programming IRL (Ng & Russell 2000).

For a known deterministic expert policy pi, the reward makes pi optimal iff for every state
s and action a != pi(s)

    g_{s,a} R >= 0,   g_{s,a} = (P_pi(s) - P_a(s)) (I - gamma P_pi)^{-1}      (Theorem 3)

and among such rewards the LP picks the one that makes pi's advantage over the next-best
action largest, with an l1 penalty for simplicity (Section 3.2, Eq. 4):

    maximise  sum_s min_{a != pi(s)} p(g_{s,a} R) - lambda |R|_1,   |R_i| <= R_max.

``constraints="hard"`` keeps ``g R >= 0`` as constraints with p(x) = x, as in Section 3;
``"soft"`` drops them and penalises violations with p(x) = min(x, 2x), as in Section 4,
which suits a policy estimated from noisy demonstrations (no reward may make it exactly
optimal). The expert policy is the most frequent demonstrated action in each visited state;
only visited states enter the objective and the constraints, and elsewhere the expert is
taken to act uniformly at random. Solved with scipy's HiGHS.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.optimize
import scipy.sparse as sp

from rewardlearn._validation import check_nonnegative, check_positive
from rewardlearn.algorithms._base import (
    EstimatorMixin,
    check_choice,
    check_tabular_mdp,
    linear_reward,
    reward_features,
)
from rewardlearn.data.trajectory import Trajectory
from rewardlearn.envs.mdp import TabularMDP
from rewardlearn.envs.shapes import batch_of_one
from rewardlearn.feedback.demonstrations import action_counts
from rewardlearn.planning import value_iteration

__all__ = ["LPIRL", "optimality_margins"]

CONSTRAINTS = ("soft", "hard")
MAX_BOUND = 1e10
"""Largest ``R_max``: the LP solver works to an absolute tolerance, so far larger bounds lose
the reward in rounding (the LP is scale-free, so any bound above the scale of interest works)."""


def optimality_margins(mdp: TabularMDP, policy: np.ndarray) -> np.ndarray:
    """``g_{s,a} = (P_pi(s) - P_a(s)) (I - gamma P_pi)^{-1}``, ``(S, A, S)``.

    For a state reward R, ``gamma g_{s,a} . R = Q^pi(s, pi(s)) - Q^pi(s, a)`` in every state
    where pi is deterministic: how much better following pi is than deviating to a once.
    Uses a dense ``(S, S)`` solve, so it suits MDPs of up to a few thousand states.

    Args:
        mdp: The MDP.
        policy: ``(S, A)`` action probabilities (one-hot where the action is known).
    """
    S = mdp.n_states
    dense = mdp.dense_transitions()
    dense[mdp.terminal] = 0.0
    P_pi = np.einsum("sa,sap->sp", policy, dense)
    inverse = np.linalg.inv(np.eye(S) - mdp.gamma * P_pi)
    return np.einsum("sap,pq->saq", P_pi[:, None, :] - dense, inverse)


class LPIRL(EstimatorMixin):
    """Ng & Russell's linear program, on the policy estimated from demonstrations.

    Args:
        l1: Penalty lambda on ``|R|_1`` (on the weights for linear rewards).
        reward: ``"tabular"`` (one reward per state, the original formulation) or
            ``"linear"`` in the MDP's state features.
        bound: ``R_max`` (or the bound on each weight).
        constraints: ``"soft"`` or ``"hard"`` (see the module docstring).

    Attributes:
        weights_: ``(d,)`` the LP solution (``(S,)`` for tabular rewards).
        reward_: ``(S,)`` learned reward.
        policy_: Optimal policy of ``reward_``.
        expert_actions_: ``(S,)`` the estimated expert action (-1 where never visited).
    """

    def __init__(
        self,
        *,
        l1: float = 0.05,
        reward: str = "linear",
        bound: float = 1.0,
        constraints: str = "soft",
    ) -> None:
        self.l1 = l1
        self.reward = reward
        self.bound = bound
        self.constraints = constraints

    def fit(self, mdp: TabularMDP, demonstrations: Sequence[Trajectory]) -> LPIRL:
        """Estimate the expert's policy and solve the LP; returns self."""
        check_choice(self.constraints, "constraints", CONSTRAINTS)
        check_nonnegative(self.l1, "l1", "penalty")
        bound = check_positive(self.bound, "bound", "reward bound")
        if bound > MAX_BOUND:
            raise ValueError(
                f"bound: expected a reward bound of at most {MAX_BOUND:g}, got {bound}"
            )
        check_tabular_mdp(mdp)
        phi = reward_features(mdp, self.reward)
        if phi.ndim != 2:
            raise ValueError("reward: LP IRL needs state features (S, d)")
        if mdp.n_actions < 2:
            raise ValueError("mdp: LP IRL compares actions, so it needs at least two")
        counts = action_counts(mdp, demonstrations)
        seen = counts.sum(axis=1) > 0
        visited = np.flatnonzero(seen)
        actions = counts.argmax(axis=1)
        self.expert_actions_ = np.where(seen, actions, -1)
        # the expert's action where it was seen; unknown states act uniformly at random
        policy = np.where(seen[:, None], np.eye(mdp.n_actions)[actions], 1.0 / mdp.n_actions)

        margins = optimality_margins(mdp, policy) @ phi  # (S, A, d)
        others = np.ones((mdp.n_states, mdp.n_actions), dtype=bool)
        others[np.arange(mdp.n_states), actions] = False
        s_index, a_index = np.nonzero(others[visited])
        rows = margins[visited[s_index], a_index]  # (m, d): one row per (s, a != pi(s))
        self.weights_ = self._solve(rows, s_index, len(visited), phi.shape[1])
        self.reward_ = linear_reward(phi, self.weights_)
        self.policy_ = value_iteration(mdp, batch_of_one(mdp, self.reward_)).policy[0]
        return self

    def _solve(self, rows: np.ndarray, owner: np.ndarray, n_states: int, d: int) -> np.ndarray:
        """Variables ``[w (d), u (d) >= |w|, t (n_states)]``; maximise sum t - l1 sum u."""
        m = len(rows)
        cost = np.concatenate([np.zeros(d), np.full(d, self.l1), -np.ones(n_states)])
        pick_t = sp.csr_array((np.ones(m), (np.arange(m), owner)), shape=(m, n_states))
        zeros = sp.csr_array((m, d))
        blocks = [[sp.csr_array(-rows), zeros, pick_t]]  # t_s <= g w
        bounds_rhs = [np.zeros(m)]
        if self.constraints == "soft":
            blocks.append([sp.csr_array(-2 * rows), zeros, pick_t])  # t_s <= 2 g w
            bounds_rhs.append(np.zeros(m))
        else:
            blocks.append([sp.csr_array(-rows), zeros, sp.csr_array((m, n_states))])  # g w >= 0
            bounds_rhs.append(np.zeros(m))
        identity = sp.eye_array(d)
        no_t = sp.csr_array((d, n_states))
        blocks += [[identity, -identity, no_t], [-identity, -identity, no_t]]  # |w| <= u
        bounds_rhs += [np.zeros(d), np.zeros(d)]
        result = scipy.optimize.linprog(
            cost,
            A_ub=sp.block_array(blocks, format="csr"),
            b_ub=np.concatenate(bounds_rhs),
            bounds=[(-self.bound, self.bound)] * d
            + [(0, self.bound)] * d
            + [(None, None)] * n_states,
            method="highs",
        )
        if result.status != 0:
            raise RuntimeError(f"LP IRL: HiGHS did not solve the program ({result.message})")
        return result.x[:d]

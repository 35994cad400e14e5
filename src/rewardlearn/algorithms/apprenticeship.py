"""Apprenticeship learning by feature matching (Abbeel & Ng 2004).

Both variants alternate between a reward ``w`` and the optimal policy for it, collecting
policies whose feature expectations ``mu_j`` surround the expert's ``mu_E``, until the
margin ``t = max_{|w|_2 <= 1} min_j w . (mu_E - mu_j)`` is at most epsilon:

- ``method="max_margin"`` solves that second-order cone program with cvxpy (Section 3,
  Eq. 10-12);
- ``method="projection"`` replaces it by projecting ``mu_E`` onto the line through the last
  two points (Section 3.1), which needs no solver.

Feature expectations are computed as the demonstrations were collected: discounted, over
the demonstrations' length H, from their empirical start distribution; the policy for each
reward is the (time-indexed) optimal policy over that horizon, so it truly maximises
``w . mu`` and every iteration makes progress. The result is the collected policy whose
feature expectations are closest to the expert's, the mixture of all policies found that
is closest (Section 3, the final quadratic program), and the reward of the best one.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.optimize

from rewardlearn._validation import as_rng, check_positive, check_positive_int
from rewardlearn.algorithms._base import (
    EstimatorMixin,
    check_choice,
    check_tabular_mdp,
    linear_reward,
    optional_import,
)
from rewardlearn.data.trajectory import Trajectory, demonstration_pairs, feature_counts
from rewardlearn.envs.mdp import TabularMDP
from rewardlearn.envs.shapes import batch_of_one
from rewardlearn.planning import feature_expectations, value_iteration

__all__ = ["Apprenticeship", "closest_mixture"]

METHODS = ("projection", "max_margin")


def _cvxpy():
    return optional_import(
        "cvxpy", "Apprenticeship(method='max_margin')", "pip install 'rewardlearn[irl]'"
    )


def closest_mixture(points: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Convex weights ``lambda`` minimising ``|target - lambda @ points|_2`` (a small QP).

    Solved with scipy's SLSQP on the simplex, so the projection method needs no cvxpy.
    """
    n = len(points)

    def objective(lam):
        residual = lam @ points - target
        return residual @ residual, 2 * points @ residual

    simplex = {"type": "eq", "fun": lambda lam: lam.sum() - 1.0, "jac": lambda lam: np.ones(n)}
    result = scipy.optimize.minimize(
        objective, np.full(n, 1.0 / n), jac=True, method="SLSQP", bounds=[(0.0, 1.0)] * n,
        constraints=[simplex], options={"ftol": 1e-14, "maxiter": 500},
    )  # fmt: skip
    lam = np.clip(result.x, 0.0, None)
    return lam / lam.sum()


def _max_margin(target: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, float]:
    """``argmax_{|w|_2 <= 1} min_j w . (target - points_j)`` and the margin."""
    cp = _cvxpy()
    w, t = cp.Variable(len(target)), cp.Variable()
    constraints = [(target - points) @ w >= t, cp.norm(w, 2) <= 1]
    cp.Problem(cp.Maximize(t), constraints).solve()
    return np.asarray(w.value, dtype=np.float64), float(t.value)


class Apprenticeship(EstimatorMixin):
    """Feature-matching apprenticeship learning.

    Args:
        method: ``"projection"`` or ``"max_margin"``.
        epsilon: Stop when the margin ``t`` is at most this.
        max_iter: Most policies to collect.
        random_state: Seed for the first (random) reward.

    Attributes:
        policies_: ``(n, H, S, A)`` the optimal policies collected (time-indexed over the
            demonstrations' horizon H).
        feature_expectations_: ``(n, d)`` their feature expectations.
        expert_feature_expectations_: ``(d,)`` the demonstrations' ``mu_E``.
        margins_: ``(n - 1,)`` the margin ``t`` after each iteration.
        mixture_weights_: ``(n,)`` the convex mixture of policies closest to ``mu_E``.
        weights_: ``(d,)`` the reward weights of the best-matching single policy.
        reward_: ``(S,)`` their reward.
        best_policy_: ``(H, S, A)`` the best-matching single policy.
        policy_: The optimal policy of ``reward_`` in the MDP itself.
    """

    def __init__(
        self,
        *,
        method: str = "projection",
        epsilon: float = 1e-3,
        max_iter: int = 100,
        random_state=None,
    ) -> None:
        self.method = method
        self.epsilon = epsilon
        self.max_iter = max_iter
        self.random_state = random_state

    def fit(self, mdp: TabularMDP, demonstrations: Sequence[Trajectory]) -> Apprenticeship:
        """Collect policies until the expert's feature expectations are matched; returns self."""
        check_choice(self.method, "method", METHODS)
        epsilon = check_positive(self.epsilon, "epsilon", "margin")
        max_iter = check_positive_int(self.max_iter, "max_iter")
        rng = as_rng(self.random_state, "random_state")
        check_tabular_mdp(mdp)
        pairs = demonstration_pairs(mdp, demonstrations)
        horizon, starts = pairs.horizon, pairs.start_distribution(mdp.n_states)
        expert = feature_counts(mdp, demonstrations)

        def solve(w):  # the policy maximising w . mu over the demonstrations' horizon
            reward = batch_of_one(mdp, mdp.reward(w))
            policy = value_iteration(mdp, reward, horizon=horizon).policy[0]
            mu = feature_expectations(mdp, policy, horizon=horizon, initial=starts)
            return policy, mu

        weights = [rng.standard_normal(mdp.n_features)]
        policy, mu = solve(weights[0])
        policies, points, margins = [policy], [mu], []
        projected = mu
        for _ in range(max_iter - 1):
            if self.method == "projection":
                w = expert - projected
                margin = float(np.linalg.norm(w))
            else:
                w, margin = _max_margin(expert, np.array(points))
            margins.append(margin)
            if margin <= epsilon:
                break
            policy, mu = solve(w)
            weights.append(w)
            policies.append(policy)
            points.append(mu)
            if self.method == "projection":
                step = mu - projected
                if step @ step <= 1e-24:  # the new policy adds nothing: the iteration has stalled
                    break
                projected = projected + (step @ (expert - projected)) / (step @ step) * step

        points = np.array(points)
        self.policies_ = np.array(policies)
        self.feature_expectations_ = points
        self.expert_feature_expectations_ = expert
        self.margins_ = np.array(margins)
        self.mixture_weights_ = closest_mixture(points, expert)
        best = int(np.argmin(np.linalg.norm(points - expert, axis=1)))
        self.weights_ = weights[best]
        self.reward_ = linear_reward(mdp.features, self.weights_)
        self.best_policy_ = policies[best]
        self.policy_ = value_iteration(mdp, batch_of_one(mdp, self.reward_)).policy[0]
        return self

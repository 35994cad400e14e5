"""Behavioural cloning on tabular MDPs: action frequencies with additive smoothing.

The policy in state s is ``(N(s, a) + alpha) / (N(s) + A alpha)``, the posterior mean of a
Dirichlet(alpha) prior over the demonstrator's action distribution; states never visited
get the uniform policy.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rewardlearn._validation import check_nonnegative
from rewardlearn.algorithms._base import EstimatorMixin, check_tabular_mdp
from rewardlearn.data.trajectory import Trajectory
from rewardlearn.envs.mdp import TabularMDP
from rewardlearn.feedback.demonstrations import action_counts

__all__ = ["BehavioralCloning", "smoothed_policy"]


def smoothed_policy(counts: np.ndarray, smoothing: float) -> np.ndarray:
    """``(counts + alpha) / row sums`` for ``(S, A)`` counts; uniform where a row is empty."""
    smoothing = check_nonnegative(smoothing, "smoothing")
    smoothed = counts + smoothing
    totals = smoothed.sum(axis=1, keepdims=True)
    uniform = np.full_like(smoothed, 1.0 / counts.shape[1])
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(totals > 0, smoothed / totals, uniform)


class BehavioralCloning(EstimatorMixin):
    """Tabular behavioural cloning.

    Args:
        smoothing: Additive (Laplace) smoothing alpha >= 0.

    Attributes:
        policy_: ``(S, A)`` the cloned policy.
        counts_: ``(S, A)`` demonstrated action counts.
        visited_: ``(S,)`` states seen in the demonstrations.
    """

    def __init__(self, *, smoothing: float = 0.1) -> None:
        self.smoothing = smoothing

    def fit(self, mdp: TabularMDP, demonstrations: Sequence[Trajectory]) -> BehavioralCloning:
        """Count the demonstrated actions; returns self."""
        check_nonnegative(self.smoothing, "smoothing")
        self.counts_ = action_counts(check_tabular_mdp(mdp), demonstrations)
        self.visited_ = self.counts_.sum(axis=1) > 0
        self.policy_ = smoothed_policy(self.counts_, self.smoothing)
        return self

"""Maximum margin planning (Ratliff, Bagnell & Zinkevich 2006).

The reward weights should make the expert's visitation ``mu_E`` beat every other
visitation ``mu`` by a margin that grows with the loss ``l . mu`` of straying from the
expert, softened by slack with weight C (Eq. 2-3):

    c(w) = (1/2) |w|^2 + C [ max_mu (w^T F + l^T) mu - w^T F mu_E ].

The inner max is loss-augmented planning: the optimal policy for the reward ``R_w + l``.
The subgradient ``w + C F (mu* - mu_E)`` is followed with steps ``lr / sqrt(t)`` (Section 4)
and the best iterate is kept. The loss is the visitation (Hamming) loss: visiting (s, a)
costs ``1 - pi_E(a | s)``, with ``pi_E`` the demonstrated action frequencies (1 in states
the expert never visited). Visitation is counted as the demonstrations were: discounted,
over their length, from their empirical start distribution.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rewardlearn._validation import check_nonnegative, check_positive_int
from rewardlearn.algorithms._base import (
    EstimatorMixin,
    check_positive,
    check_tabular_mdp,
    linear_reward,
)
from rewardlearn.algorithms.bc import smoothed_policy
from rewardlearn.algorithms.maxent import _action_features
from rewardlearn.data.trajectory import Trajectory, demonstration_pairs, empirical_occupancy
from rewardlearn.envs.mdp import TabularMDP
from rewardlearn.envs.shapes import VALUE_LIMIT, batch_of_one, effective_steps
from rewardlearn.feedback.demonstrations import action_counts
from rewardlearn.planning import occupancy, value_iteration

__all__ = ["MaxMarginPlanning", "hamming_loss"]


def _diverged(t: int) -> ValueError:
    return ValueError(
        f"C, lr, loss_scale: the subgradient iterates left the floating-point range at step "
        f"{t}; use smaller values"
    )


def hamming_loss(mdp: TabularMDP, demonstrations: Sequence[Trajectory]) -> np.ndarray:
    """``(S, A)`` loss of taking a in s: ``1 - pi_E(a | s)``, and 1 where the expert never went."""
    counts = action_counts(mdp, demonstrations)
    expert = smoothed_policy(counts, 0.0)
    return np.where(counts.sum(axis=1, keepdims=True) > 0, 1.0 - expert, 1.0)


class MaxMarginPlanning(EstimatorMixin):
    """Structured max-margin IRL with loss-augmented planning.

    Args:
        C: Weight of the slack (margin violations) against the regulariser.
        lr: Initial subgradient step; step t is ``lr / sqrt(t)``.
        max_iter: Subgradient steps.
        loss_scale: Multiplier of the Hamming loss.

    Attributes:
        weights_: ``(d,)`` the best weights found.
        reward_: ``(S,)`` their reward.
        policy_: Optimal policy of ``reward_``.
        objective_: ``(max_iter,)`` the objective ``c(w)`` along the way.
    """

    def __init__(
        self, *, C: float = 1.0, lr: float = 0.2, max_iter: int = 200, loss_scale: float = 1.0
    ) -> None:
        self.C = C
        self.lr = lr
        self.max_iter = max_iter
        self.loss_scale = loss_scale

    def fit(self, mdp: TabularMDP, demonstrations: Sequence[Trajectory]) -> MaxMarginPlanning:
        """Minimise the max-margin objective by subgradient descent; returns self."""
        check_tabular_mdp(mdp)
        C, lr = check_positive(self.C, "C"), check_positive(self.lr, "lr")
        max_iter = check_positive_int(self.max_iter, "max_iter")
        loss_scale = check_nonnegative(self.loss_scale, "loss_scale")
        pairs = demonstration_pairs(mdp, demonstrations)
        horizon, starts = pairs.horizon, pairs.start_distribution(mdp.n_states)
        phi = _action_features(mdp, mdp.features)  # (S, A, d)
        expert_features = np.tensordot(
            empirical_occupancy(mdp, demonstrations)[1], phi, axes=([0, 1], [0, 1])
        )
        steps = effective_steps(mdp, horizon)
        if loss_scale * steps > VALUE_LIMIT:
            raise ValueError(
                f"loss_scale: values of the loss-augmented reward could reach "
                f"{loss_scale * steps:.3g}, beyond the floating-point range; use a smaller scale"
            )
        loss = loss_scale * hamming_loss(mdp, demonstrations)

        w = np.zeros(mdp.n_features)
        best_w, best_value = w, np.inf
        history = []
        for t in range(1, max_iter + 1):
            with np.errstate(over="ignore", invalid="ignore"):
                augmented = linear_reward(phi, w) + loss  # (S, A)
            if not np.max(np.abs(augmented)) * steps <= VALUE_LIMIT:
                raise _diverged(t)
            policy = value_iteration(mdp, batch_of_one(mdp, augmented), horizon=horizon).policy[0]
            visits = occupancy(mdp, policy, horizon=horizon, initial=starts).state_action
            features = np.tensordot(visits, phi, axes=([0, 1], [0, 1]))
            with np.errstate(over="ignore", invalid="ignore"):
                slack = w @ features + np.sum(loss * visits) - w @ expert_features
                value = 0.5 * w @ w + C * slack
                step = lr / np.sqrt(t) * (w + C * (features - expert_features))
            if not (np.isfinite(value) and np.all(np.isfinite(step))):
                raise _diverged(t)
            history.append(value)
            if value < best_value:
                best_w, best_value = w, value
            w = w - step

        self.weights_ = best_w
        self.reward_ = linear_reward(mdp.features, best_w)
        self.policy_ = value_iteration(mdp, batch_of_one(mdp, self.reward_)).policy[0]
        self.objective_ = np.array(history)
        return self

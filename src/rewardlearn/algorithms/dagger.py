"""DAgger: dataset aggregation with a queryable expert (Ross, Gordon & Bagnell 2011).

Iteration i rolls out the mixture ``beta_i pi* + (1 - beta_i) pi_i`` with
``beta_i = beta ** i`` (so the first iteration follows the expert), asks the expert which
action it would take in every state visited, adds those labels to the data set, and
retrains a behavioural-cloning policy on all labels so far (Algorithm 3.1).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from rewardlearn._validation import (
    PROBABILITY_ATOL,
    as_float_array,
    as_rng,
    check_nonnegative,
    check_positive_int,
    check_row_distributions,
    check_unit_interval,
)
from rewardlearn.algorithms._base import EstimatorMixin
from rewardlearn.algorithms.bc import smoothed_policy
from rewardlearn.data.rollouts import rollouts
from rewardlearn.data.trajectory import Trajectory
from rewardlearn.envs.mdp import TabularMDP, check_tabular_mdp
from rewardlearn.envs.shapes import resolve_horizon
from rewardlearn.feedback.demonstrations import action_counts

__all__ = ["DAgger"]

Expert = Callable[[np.ndarray], np.ndarray]
"""``expert(states (n,)) -> actions (n,)``: the action the expert would take in each state."""


def _as_expert(expert, mdp: TabularMDP) -> Expert:
    if callable(expert):
        return _checked_labels(expert, mdp.n_actions)
    policy = as_float_array(expert, "expert")
    if policy.shape != (mdp.n_states, mdp.n_actions):
        raise ValueError(
            f"expert: expected a callable or a policy of shape ({mdp.n_states}, "
            f"{mdp.n_actions}), got {policy.shape}"
        )
    check_row_distributions(policy, "expert", atol=10 * PROBABILITY_ATOL)
    return lambda states: policy[states].argmax(axis=1)


def _checked_labels(expert, n_actions: int) -> Expert:
    """``expert`` with its answers checked: one integer action in range per state asked."""

    def label(states: np.ndarray) -> np.ndarray:
        actions = np.asarray(expert(states))
        if actions.shape != states.shape or not np.issubdtype(actions.dtype, np.integer):
            raise ValueError(
                f"expert: expected {len(states)} integer actions for {len(states)} states, got "
                f"dtype {actions.dtype} and shape {actions.shape}"
            )
        if actions.size and (actions.min() < 0 or actions.max() >= n_actions):
            raise ValueError(f"expert: actions must lie in [0, {n_actions})")
        return actions

    return label


class DAgger(EstimatorMixin):
    """Imitation with an expert that labels the learner's own states.

    Args:
        expert: ``expert(states) -> actions``, or an expert policy ``(S, A)`` whose most
            likely action is the label.
        n_iter: Aggregation rounds.
        n_rollouts: Episodes rolled out per round.
        horizon: Steps per episode; defaults to the MDP's horizon.
        beta: Mixing decay; round i follows the expert with probability ``beta ** i``.
        smoothing: Additive smoothing of the behavioural-cloning policy.
        random_state: Seed or ``numpy.random.Generator``.

    Attributes:
        policy_: ``(S, A)`` the final learner policy.
        counts_: ``(S, A)`` aggregated expert labels (plus any initial demonstrations).
        n_queries_: How many states the expert labelled.
    """

    def __init__(
        self,
        expert,
        *,
        n_iter: int = 10,
        n_rollouts: int = 10,
        horizon: int | None = None,
        beta: float = 0.5,
        smoothing: float = 0.1,
        random_state=None,
    ) -> None:
        self.expert = expert
        self.n_iter = n_iter
        self.n_rollouts = n_rollouts
        self.horizon = horizon
        self.beta = beta
        self.smoothing = smoothing
        self.random_state = random_state

    def fit(self, mdp: TabularMDP, demonstrations: Sequence[Trajectory] | None = None) -> DAgger:
        """Run the aggregation rounds, optionally seeded with demonstrations; returns self.

        ``demonstrations`` is None (start from the expert's labels alone) or at least one
        trajectory.
        """
        check_tabular_mdp(mdp)
        label = _as_expert(self.expert, mdp)
        n_iter = check_positive_int(self.n_iter, "n_iter")
        n_rollouts = check_positive_int(self.n_rollouts, "n_rollouts")
        beta = check_unit_interval(self.beta, "beta", "mixing decay")
        smoothing = check_nonnegative(self.smoothing, "smoothing")
        H = resolve_horizon(mdp, self.horizon)
        if H is None:
            raise ValueError("horizon: the MDP has no horizon, so DAgger needs one")
        rng = as_rng(self.random_state, "random_state")
        S, A = mdp.n_states, mdp.n_actions
        # None starts from the expert's labels alone; an empty sequence is refused as elsewhere
        seeded = demonstrations is not None
        counts = action_counts(mdp, demonstrations) if seeded else np.zeros((S, A))
        learner = smoothed_policy(counts, smoothing)
        queries = 0
        for i in range(n_iter):
            expert_policy = np.eye(A)[label(np.arange(S))]
            mixture = beta**i * expert_policy + (1 - beta**i) * learner
            visited = np.concatenate([t.states for t in rollouts(mdp, mixture, n_rollouts, H, rng)])
            np.add.at(counts, (visited, label(visited)), 1.0)
            queries += len(visited)
            learner = smoothed_policy(counts, smoothing)
        self.policy_ = learner
        self.counts_ = counts
        self.n_queries_ = queries
        return self

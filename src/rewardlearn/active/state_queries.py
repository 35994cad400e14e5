"""Asking for a demonstration where the robot is most at risk (ActiveVaR).

Brown, Cui & Niekum (CoRL 2018): for every candidate start state, the loss of acting on the
current best policy under each posterior sample is ``V*_w(s) - V^pi_w(s)``; the state whose
alpha-value-at-risk of that loss is highest is where a demonstration is worth most.
"""

from __future__ import annotations

from numbers import Real
from typing import NamedTuple

import numpy as np

from rewardlearn._validation import as_float_array
from rewardlearn.envs.mdp import TabularMDP
from rewardlearn.envs.shapes import unambiguous_batch
from rewardlearn.feedback.checks import check_mdp, reward_range
from rewardlearn.planning import policy_evaluation, value_iteration

__all__ = ["StateRisk", "active_var"]


class StateRisk(NamedTuple):
    """Per-state value-at-risk of the policy loss and the state to ask about.

    Attributes:
        var: ``(S,)`` the alpha-quantile over posterior samples of ``V*_w(s) - V^pi_w(s)``.
        state: The state with the highest value-at-risk.
    """

    var: np.ndarray
    state: int


def active_var(mdp: TabularMDP, samples, policy, *, alpha: float = 0.95) -> StateRisk:
    """Value-at-risk of the policy loss from every start state, batched over samples.

    Args:
        mdp: A discounted tabular MDP.
        samples: ``(n, d)`` posterior samples of the weights, or a belief (any
            :class:`~rewardlearn.inference.Belief`), whose samples are used.
        policy: ``(S, A)`` the policy the robot would follow (e.g. optimal for the MAP).
        alpha: Quantile level of the loss.
    """
    if check_mdp(mdp).horizon is not None:
        raise ValueError("mdp: active_var uses V* of a discounted (infinite-horizon) MDP")
    if isinstance(alpha, (bool, np.bool_)) or not isinstance(alpha, Real) or not 0 < alpha < 1:
        raise ValueError(f"alpha: expected a quantile level in (0, 1), got {alpha!r}")
    weights = as_float_array(getattr(samples, "samples", samples), "samples", ndim=2)
    if weights.shape[1] != mdp.n_features or len(weights) == 0:
        raise ValueError(
            f"samples: expected at least one sample of {mdp.n_features} weights (the MDP's "
            f"features), got shape {weights.shape}"
        )
    rewards = unambiguous_batch(mdp, mdp.reward(weights))
    with reward_range("samples"):
        optimal = value_iteration(mdp, rewards, tol=1e-10).V
        loss = optimal - policy_evaluation(mdp, policy, rewards)
    var = np.quantile(np.maximum(loss, 0.0), alpha, axis=0)
    return StateRisk(var, int(np.argmax(var)))

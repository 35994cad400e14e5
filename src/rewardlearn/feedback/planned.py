"""Feedback grounded through the planners: the grounding depends on the reward itself.

- :class:`InitialState`: the start state chosen, ``P(s) ∝ exp(beta V*_w(s))``.
- :class:`ProxyReward`: a designer's proxy reward, grounded to its optimal behaviour in the
  training world (Inverse Reward Design, Hadfield-Menell et al. 2017).
- :class:`Critique`: (s, a) pairs marked good or bad (Cui & Niekum 2018).

Each is rebuilt from its record with the MDP it was given in.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.special import log_softmax

from rewardlearn._validation import as_float_array
from rewardlearn.envs.mdp import TabularMDP
from rewardlearn.envs.shapes import unambiguous_batch
from rewardlearn.feedback.base import Feedback, _GroundedChoice
from rewardlearn.feedback.checks import (
    as_flags,
    as_indices,
    check_index,
    check_mdp,
    check_rationality,
    reward_range,
)
from rewardlearn.feedback.choices import Choice
from rewardlearn.feedback.demonstrations import value_weight_limit
from rewardlearn.feedback.records import Field
from rewardlearn.planning import feature_expectations, value_iteration

__all__ = ["Critique", "InitialState", "ProxyReward"]

_BETA = Field("beta", optional=True)


class InitialState(Feedback):
    """The person set the world up in a start state: ``P(s | w) ∝ exp(beta V*_w(s))``.

    Args:
        mdp: The MDP (discounted) whose states are the candidates.
        chosen: ``(m,)`` the start states chosen.
        candidates: States that could have been chosen (default: all).
        beta: Rationality.
    """

    needs_mdp = True
    record_fields = (
        Field("chosen", attribute="chosen_states"), Field("candidates", optional=True), _BETA,
    )  # fmt: skip

    def __init__(self, mdp: TabularMDP, chosen, *, candidates=None, beta: float = 1.0) -> None:
        if check_mdp(mdp).horizon is not None:
            raise ValueError("mdp: InitialState uses V* of a discounted (infinite-horizon) MDP")
        self.mdp = mdp
        S = mdp.n_states
        if candidates is None:
            self.candidates = np.arange(S)
        else:
            self.candidates = np.unique(as_indices(candidates, "candidates", S, what="states"))
            if len(self.candidates) == 0:
                raise ValueError("candidates: expected at least one state")
        picks = as_indices(chosen, "chosen", S, what="states")
        if len(picks) == 0:
            raise ValueError("chosen: expected at least one chosen start state")
        where = np.minimum(np.searchsorted(self.candidates, picks), len(self.candidates) - 1)
        if not np.all(self.candidates[where] == picks):
            raise ValueError("chosen: every chosen state must be one of the candidates")
        self.chosen, self.chosen_states = where, picks
        self.beta = check_rationality(beta)
        self.n_features = mdp.n_features
        self.n_answers = len(picks)
        self._weight_limit = value_weight_limit(mdp, self.beta, 2 * len(picks) + 1, None)

    def choice_log_probabilities(self, W) -> np.ndarray:
        """``(n, m, C)`` softmax of ``beta V*`` over the candidates."""
        weights, _ = self._weights(W)
        if len(weights) == 0:  # an empty batch of weights: nothing to plan
            return np.zeros((0, self.n_answers, len(self.candidates)))
        with reward_range("W"):
            V = value_iteration(self.mdp, unambiguous_batch(self.mdp, self.mdp.reward(weights))).V
        scores = log_softmax(self.beta * V[:, self.candidates], axis=1)
        return np.broadcast_to(
            scores[:, None, :], (len(weights), self.n_answers, len(self.candidates))
        )

    def log_likelihood(self, W):
        """Log-probability of the chosen start states."""
        weights, single = self._weights(W)
        table = self.choice_log_probabilities(weights)
        total = table[:, np.arange(self.n_answers), self.chosen].sum(axis=1)
        return float(total[0]) if single else total

    def answer_indices(self) -> tuple[np.ndarray, np.ndarray]:
        """Each chosen state's place among the candidates, each of weight 1."""
        return self.chosen, np.ones(self.n_answers)


class ProxyReward(_GroundedChoice):
    """A designer's proxy reward, chosen among candidates for the behaviour it produces.

    Inverse Reward Design (Hadfield-Menell et al. 2017, Eq. 3): proxy ``w~`` grounds to the
    optimal behaviour it induces in the training world, with feature expectations
    ``Phi(xi*_{w~})``, and ``P(w~ | w) ∝ exp(beta w . Phi(xi*_{w~}))`` over the candidates.

    Args:
        mdp: The training world the designer had in mind.
        proxies: ``(K, d)`` candidate proxy weights.
        chosen: Index of the proxy the designer wrote down.
        beta: Rationality.
    """

    needs_mdp = True
    record_fields = (Field("proxies", "numbers"), Field("chosen"), _BETA)

    def __init__(self, mdp: TabularMDP, proxies, chosen: int, *, beta: float = 1.0) -> None:
        candidates = as_float_array(proxies, "proxies", ndim=2)
        d = check_mdp(mdp).n_features
        if candidates.shape[1] != d or len(candidates) < 2:
            raise ValueError(
                f"proxies: expected at least two candidate proxies of {d} weights, got shape "
                f"{candidates.shape}"
            )
        chosen = check_index(chosen, "chosen", len(candidates), "a proxy index")
        rewards = unambiguous_batch(mdp, mdp.reward(candidates))
        with reward_range("proxies"):
            policies = value_iteration(mdp, rewards).policy  # (K, [H,] S, A)
        options = feature_expectations(mdp, policies)  # (K, d)
        self.mdp, self.proxies, self.chosen = mdp, candidates, chosen
        self.choice = Choice(options[None], [chosen], beta=beta)


class Critique(Feedback):
    """State-action pairs marked good or bad (Cui & Niekum 2018).

    A good mark says the Boltzmann-rational person would take a in s, a bad mark that they
    would not: ``P(good | s, a) = pi_w(a | s)`` with ``pi_w = softmax(beta Q*_w(s, .))``.

    Args:
        mdp: A discounted tabular MDP.
        states: ``(m,)`` marked states.
        actions: ``(m,)`` marked actions.
        good: ``(m,)`` True for good marks, False for bad ones.
        beta: Rationality.
    """

    needs_mdp = True
    record_fields = (Field("states"), Field("actions"), Field("good"), _BETA)
    pool_fields = ("mdp", "beta")

    def __init__(self, mdp: TabularMDP, states, actions, good, *, beta: float = 1.0) -> None:
        if check_mdp(mdp).horizon is not None:
            raise ValueError("mdp: Critique uses Q* of a discounted (infinite-horizon) MDP")
        self.mdp = mdp
        self.states = as_indices(states, "states", mdp.n_states, what="state indices")
        if len(self.states) == 0:
            raise ValueError("states: expected at least one marked (state, action) pair")
        self.actions = as_indices(actions, "actions", mdp.n_actions, what="action indices")
        self.good = as_flags(good, "good")
        for name, array in (("actions", self.actions), ("good", self.good)):
            if array.shape != self.states.shape:
                raise ValueError(
                    f"{name}: expected {len(self.states)} entries (one per marked state), got "
                    f"{len(array)}"
                )
        self.beta = check_rationality(beta)
        self.n_features = mdp.n_features
        self.n_answers = len(self.states)
        self._weight_limit = value_weight_limit(mdp, self.beta, 2 * len(self.states) + 1, None)

    def choice_log_probabilities(self, W) -> np.ndarray:
        """``(n, m, 2)``: log-probability of a good and of a bad mark for each pair."""
        weights, _ = self._weights(W)
        if len(weights) == 0:  # an empty batch of weights: nothing to plan
            return np.zeros((0, self.n_answers, 2))
        with reward_range("W"):
            Q = value_iteration(self.mdp, unambiguous_batch(self.mdp, self.mdp.reward(weights))).Q
        log_policy = log_softmax(self.beta * Q, axis=2)[:, self.states, self.actions]
        log_bad = np.log1p(-np.minimum(np.exp(log_policy), 1 - 1e-16))
        return np.stack([log_policy, log_bad], axis=-1)

    def log_likelihood(self, W):
        """Log-probability of the marks given."""
        weights, single = self._weights(W)
        table = self.choice_log_probabilities(weights)
        picked = np.where(self.good, table[..., 0], table[..., 1]).sum(axis=1)
        return float(picked[0]) if single else picked

    def answer_indices(self) -> tuple[np.ndarray, np.ndarray]:
        """0 for a good mark, 1 for a bad one, each of weight 1."""
        return np.where(self.good, 0, 1), np.ones(self.n_answers)

    @classmethod
    def pooled(cls, items: Sequence[Critique]) -> Critique:
        """The marks of ``items`` (same MDP and rationality) as one item."""
        marks = (np.concatenate([getattr(item, name) for item in items])
                 for name in ("states", "actions", "good"))  # fmt: skip
        return cls(items[0].mdp, *marks, beta=items[0].beta)

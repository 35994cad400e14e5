"""Implicit feedback grounded to choices among trajectories (Jeon, Milli & Dragan 2020).

After their Table 1, each type below builds the features of the options the person
implicitly chose among, and then is a Boltzmann choice over them (a
:class:`rewardlearn.feedback.Choice`):

- :class:`Improvement`: the improved trajectory over the robot's original.
- :class:`Correction`: the corrected trajectory among the original and other perturbations.
- :class:`EStop`: stopping at time t among all stopping times (and not stopping); stopping
  at t grounds to the prefix up to t followed by staying in the state reached.
- :class:`RewardPunish`: a reward picks the robot's trajectory over a baseline trajectory,
  a punishment the baseline.
- :class:`CreditAssignment`: the segment of length k the person points to, among all
  segments of the robot's trajectory.
- :class:`MetaChoice`: the kind of feedback chosen, among the trajectories each kind
  grounds to.
- :class:`SampledDemonstration`: a demonstration among sampled alternative trajectories.

and, needing the planners because the grounding depends on the reward,

- :class:`InitialState`: the start state chosen, ``P(s) ∝ exp(beta V*_w(s))``.
- :class:`ProxyReward`: a designer's proxy reward, grounded to its optimal behaviour in the
  training world (Inverse Reward Design, Hadfield-Menell et al. 2017).
- :class:`Critique`: (s, a) pairs marked good or bad (Cui & Niekum 2018): good means the
  Boltzmann policy over ``Q*_w`` would take a, bad that it would not.
"""

from __future__ import annotations

from numbers import Integral

import numpy as np
from scipy.special import log_softmax

from rewardlearn._validation import as_float_array
from rewardlearn.envs.mdp import TabularMDP
from rewardlearn.feedback._checks import (
    as_flags,
    as_indices,
    as_step_features,
    check_index,
    check_mdp,
    check_rationality,
    check_rows,
    feature_rows,
    reward_range,
)
from rewardlearn.feedback.base import Feedback
from rewardlearn.feedback.choices import Choice
from rewardlearn.feedback.demonstrations import value_weight_limit
from rewardlearn.planning import feature_expectations, value_iteration
from rewardlearn.planning._arrays import unambiguous_batch

__all__ = [
    "Correction",
    "CreditAssignment",
    "Critique",
    "EStop",
    "Improvement",
    "InitialState",
    "MetaChoice",
    "ProxyReward",
    "RewardPunish",
    "SampledDemonstration",
]


class _GroundedChoice(Feedback):
    """Feedback that is a :class:`Choice` over options built from what the person did."""

    choice: Choice

    @property
    def n_features(self) -> int:
        """Feature dimension d."""
        return self.choice.n_features

    @property
    def n_answers(self) -> int:
        """Number of answers."""
        return self.choice.n_answers

    @property
    def beta(self) -> float:
        """Rationality."""
        return self.choice.beta

    def choice_log_probabilities(self, W) -> np.ndarray:
        """``(n, m, K)`` over the grounded options."""
        return self.choice.choice_log_probabilities(W)

    def log_likelihood(self, W):
        """Log-probability of the options the person's feedback grounds to."""
        return self.choice.log_likelihood(W)


class Improvement(_GroundedChoice):
    """The person improved the robot's trajectory: the improvement beat the original.

    Args:
        improved: ``(m, d)`` feature counts of the improved trajectories (or ``(d,)``).
        original: ``(m, d)`` feature counts of the robot's originals.
        beta: Rationality.
    """

    def __init__(self, improved, original, *, beta: float = 1.0) -> None:
        better = feature_rows(improved, "improved")
        worse = feature_rows(original, "original", better.shape[1])
        check_rows(worse, "original", len(better))
        self.choice = Choice(
            np.stack([better, worse], axis=1), np.zeros(len(better), int), beta=beta
        )


class Correction(_GroundedChoice):
    """A physical correction, chosen among the original trajectory and other perturbations.

    Args:
        corrected: ``(d,)`` feature counts of the corrected trajectory.
        original: ``(d,)`` feature counts of the robot's trajectory.
        alternatives: ``(k, d)`` feature counts of other perturbations the person could have
            made (a sample of the choice set).
        beta: Rationality.
    """

    def __init__(self, corrected, original, alternatives, *, beta: float = 1.0) -> None:
        better = as_float_array(corrected, "corrected", ndim=1)[None]
        d = better.shape[1]
        before = as_float_array(original, "original", ndim=1)
        if before.shape != (d,):
            raise ValueError(f"original: expected shape ({d},) like corrected, got {before.shape}")
        others = feature_rows(alternatives, "alternatives", d)
        options = np.concatenate([better, before[None], others])
        self.choice = Choice(options[None], [0], beta=beta)


class EStop(_GroundedChoice):
    """An emergency stop at step t, chosen among stopping at any step or not at all.

    Stopping after step t < T - 1 grounds to the trajectory's first t + 1 steps followed by
    staying where it was for the remaining steps; not stopping (or stopping at the last
    step, which is the same) grounds to the whole trajectory.

    Args:
        step_features: ``(T, d)`` features of each step of the robot's trajectory.
        stop: The step at which the person stopped it (0 <= stop < T), or None if they let
            it run.
        beta: Rationality.
    """

    def __init__(self, step_features, stop: int | None, *, beta: float = 1.0) -> None:
        phi = as_step_features(step_features, "an E-stop")
        T = len(phi)
        if stop is not None:
            stop = check_index(stop, "stop", T, "a step")
        prefix = np.cumsum(phi, axis=0)  # (T, d): steps 0..t
        remaining = (T - 1 - np.arange(T))[:, None]
        options = prefix + remaining * phi  # stay in the state reached at step t
        self.step_features, self.stop = phi, stop
        # the last option, stopping at T - 1, is the whole trajectory: never stopped
        self.choice = Choice(options[None], [T - 1 if stop is None else stop], beta=beta)


class RewardPunish(_GroundedChoice):
    """Approval or disapproval of a trajectory, against a baseline trajectory.

    Args:
        trajectory: ``(m, d)`` feature counts of the robot's trajectories.
        baseline: ``(m, d)`` (or ``(d,)``) feature counts of the baseline each is judged
            against, e.g. the average trajectory.
        rewarded: ``(m,)`` True for a reward, False for a punishment.
        beta: Rationality.
    """

    def __init__(self, trajectory, baseline, rewarded, *, beta: float = 1.0) -> None:
        judged = feature_rows(trajectory, "trajectory")
        reference = feature_rows(baseline, "baseline", judged.shape[1])
        if len(reference) != 1:
            check_rows(reference, "baseline", len(judged))
        reference = np.broadcast_to(reference, judged.shape)
        verdict = as_flags(rewarded, "rewarded")
        if verdict.shape != (len(judged),):
            raise ValueError(
                f"rewarded: expected {len(judged)} verdicts, got shape {verdict.shape}"
            )
        self.choice = Choice(
            np.stack([judged, reference], axis=1), (~verdict).astype(int), beta=beta
        )


class CreditAssignment(_GroundedChoice):
    """The person points to the best segment of length k of the robot's trajectory.

    Args:
        step_features: ``(T, d)`` features of each step.
        start: First step of the segment chosen.
        length: Segment length k.
        beta: Rationality.
    """

    def __init__(self, step_features, start: int, length: int, *, beta: float = 1.0) -> None:
        phi = as_step_features(step_features, "credit assignment")
        T = len(phi)
        if isinstance(length, (bool, np.bool_)) or not isinstance(length, Integral):
            raise ValueError(f"length: expected a segment length in [1, {T}), got {length!r}")
        if not 1 <= length < T:  # at least two segments to choose among
            raise ValueError(f"length: expected a segment length in [1, {T}), got {length}")
        start = check_index(start, "start", T - length + 1, "a segment start")
        cumulative = np.concatenate([np.zeros((1, phi.shape[1])), np.cumsum(phi, axis=0)])
        windows = cumulative[length:] - cumulative[:-length]  # (T - length + 1, d)
        self.choice = Choice(windows[None], [start], beta=beta)


class MetaChoice(_GroundedChoice):
    """The choice of which kind of feedback to give is itself informative (Jeon et al. §4).

    Each kind the person could have used grounds to the trajectory it would imply (an
    E-stop to the stopped prefix, a demonstration to the demonstrated path, and so on);
    choosing one kind over the others is then a choice among those trajectories.

    Args:
        groundings: ``(K, d)`` feature counts of the trajectory each kind of feedback grounds
            to.
        chosen: Index of the kind the person chose.
        beta: Rationality.
    """

    def __init__(self, groundings, chosen: int, *, beta: float = 1.0) -> None:
        options = as_float_array(groundings, "groundings", ndim=2)
        if len(options) < 2:
            raise ValueError(
                f"groundings: expected at least two kinds of feedback, got shape {options.shape}"
            )
        chosen = check_index(chosen, "chosen", len(options), "a kind index")
        self.choice = Choice(options[None], [chosen], beta=beta)


class SampledDemonstration(_GroundedChoice):
    """A demonstration chosen among a sample of alternative trajectories.

    Where the set of all trajectories cannot be summed over (continuous or large worlds),
    the choice set of :class:`~rewardlearn.feedback.Demonstration` is approximated by the
    demonstration and sampled alternatives.

    Args:
        demonstrated: ``(m, d)`` feature counts of the demonstrations.
        alternatives: ``(m, k, d)`` (or ``(k, d)``, shared) feature counts of alternatives.
        beta: Rationality.
    """

    def __init__(self, demonstrated, alternatives, *, beta: float = 1.0) -> None:
        shown = feature_rows(demonstrated, "demonstrated")
        others = as_float_array(alternatives, "alternatives", ndim=(2, 3))
        if others.shape[-1] != shown.shape[1] or others.shape[-2] == 0:
            raise ValueError(
                f"alternatives: expected k >= 1 alternatives of {shown.shape[1]} features, got "
                f"shape {others.shape}"
            )
        if others.ndim == 3:
            check_rows(others, "alternatives", len(shown))
        others = np.broadcast_to(others, (len(shown), *others.shape[-2:]))
        options = np.concatenate([shown[:, None, :], others], axis=1)
        self.choice = Choice(options, np.zeros(len(shown), int), beta=beta)


class InitialState(Feedback):
    """The person set the world up in a start state: ``P(s | w) ∝ exp(beta V*_w(s))``.

    Args:
        mdp: The MDP (discounted) whose states are the candidates.
        chosen: ``(m,)`` the start states chosen.
        candidates: States that could have been chosen (default: all).
        beta: Rationality.
    """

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
        self.chosen = where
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
        self.proxies = candidates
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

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

import numpy as np
from scipy.special import log_softmax

from rewardlearn._validation import as_float_array, check_positive
from rewardlearn.envs.mdp import TabularMDP
from rewardlearn.feedback.base import Feedback, as_weights
from rewardlearn.feedback.choices import Choice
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


def _features(values, name: str) -> np.ndarray:
    array = as_float_array(values, name, ndim=(1, 2))
    return array[None] if array.ndim == 1 else array


class Improvement(_GroundedChoice):
    """The person improved the robot's trajectory: the improvement beat the original.

    Args:
        improved: ``(m, d)`` feature counts of the improved trajectories (or ``(d,)``).
        original: ``(m, d)`` feature counts of the robot's originals.
        beta: Rationality.
    """

    def __init__(self, improved, original, *, beta: float = 1.0) -> None:
        better, worse = _features(improved, "improved"), _features(original, "original")
        if better.shape != worse.shape:
            raise ValueError(f"improved, original: shapes {better.shape} and {worse.shape} differ")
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
        options = np.concatenate(
            [_features(corrected, "corrected"), _features(original, "original"),
             _features(alternatives, "alternatives")]
        )  # fmt: skip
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
        phi = as_float_array(step_features, "step_features", ndim=2)
        T = len(phi)
        if stop is not None and not 0 <= stop < T:
            raise ValueError(f"stop: expected a step in [0, {T}), got {stop}")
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
        judged = _features(trajectory, "trajectory")
        reference = np.broadcast_to(_features(baseline, "baseline"), judged.shape)
        verdict = np.atleast_1d(np.asarray(rewarded, dtype=bool))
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
        phi = as_float_array(step_features, "step_features", ndim=2)
        T = len(phi)
        if not 1 <= length <= T or not 0 <= start <= T - length:
            raise ValueError(
                f"start, length: a segment must fit in {T} steps, got {start}, {length}"
            )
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
        shown = _features(demonstrated, "demonstrated")
        others = as_float_array(alternatives, "alternatives", ndim=(2, 3))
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
        if mdp.horizon is not None:
            raise ValueError("mdp: InitialState uses V* of a discounted (infinite-horizon) MDP")
        self.mdp = mdp
        self.candidates = (
            np.arange(mdp.n_states) if candidates is None else np.unique(np.asarray(candidates))
        )
        picks = np.atleast_1d(np.asarray(chosen))
        where = np.searchsorted(self.candidates, picks)
        where = np.minimum(where, len(self.candidates) - 1)
        if not np.all(self.candidates[where] == picks):
            raise ValueError("chosen: every chosen state must be one of the candidates")
        self.chosen = where
        self.beta = check_positive(beta, "beta", "rationality")
        self.n_features = mdp.n_features
        self.n_answers = len(picks)

    def choice_log_probabilities(self, W) -> np.ndarray:
        """``(n, m, C)`` softmax of ``beta V*`` over the candidates."""
        weights, _ = as_weights(W, self.n_features)
        V = value_iteration(self.mdp, unambiguous_batch(self.mdp, self.mdp.reward(weights))).V
        scores = log_softmax(self.beta * V[:, self.candidates], axis=1)
        return np.broadcast_to(
            scores[:, None, :], (len(weights), self.n_answers, len(self.candidates))
        )

    def log_likelihood(self, W):
        """Log-probability of the chosen start states."""
        table = self.choice_log_probabilities(np.atleast_2d(W))
        total = table[:, np.arange(self.n_answers), self.chosen].sum(axis=1)
        return float(total[0]) if np.ndim(W) == 1 else total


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
        rewards = unambiguous_batch(mdp, mdp.reward(candidates))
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
        if mdp.horizon is not None:
            raise ValueError("mdp: Critique uses Q* of a discounted (infinite-horizon) MDP")
        self.mdp = mdp
        self.states = np.atleast_1d(np.asarray(states, dtype=np.int64))
        self.actions = np.atleast_1d(np.asarray(actions, dtype=np.int64))
        self.good = np.atleast_1d(np.asarray(good, dtype=bool))
        beta = check_positive(beta, "beta", "rationality")
        if not (self.states.shape == self.actions.shape == self.good.shape):
            raise ValueError("states, actions, good: expected one mark per (state, action) pair")
        if self.states.min() < 0 or self.states.max() >= mdp.n_states:
            raise ValueError(f"states: expected indices in [0, {mdp.n_states})")
        if self.actions.min() < 0 or self.actions.max() >= mdp.n_actions:
            raise ValueError(f"actions: expected indices in [0, {mdp.n_actions})")
        self.beta = beta
        self.n_features = mdp.n_features
        self.n_answers = len(self.states)

    def choice_log_probabilities(self, W) -> np.ndarray:
        """``(n, m, 2)``: log-probability of a good and of a bad mark for each pair."""
        weights, _ = as_weights(W, self.n_features)
        Q = value_iteration(self.mdp, unambiguous_batch(self.mdp, self.mdp.reward(weights))).Q
        log_policy = log_softmax(self.beta * Q, axis=2)[:, self.states, self.actions]
        log_bad = np.log1p(-np.minimum(np.exp(log_policy), 1 - 1e-16))
        return np.stack([log_policy, log_bad], axis=-1)

    def log_likelihood(self, W):
        """Log-probability of the marks given."""
        table = self.choice_log_probabilities(np.atleast_2d(W))
        picked = np.where(self.good, table[..., 0], table[..., 1]).sum(axis=1)
        return float(picked[0]) if np.ndim(W) == 1 else picked

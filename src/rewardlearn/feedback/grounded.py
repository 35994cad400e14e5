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

These three live in :mod:`rewardlearn.feedback.planned` and are importable from here.
"""

from __future__ import annotations

from numbers import Integral

import numpy as np

from rewardlearn._validation import as_float_array
from rewardlearn.feedback.base import _GroundedChoice
from rewardlearn.feedback.checks import (
    as_flags,
    as_step_features,
    check_index,
    check_rows,
    feature_rows,
)
from rewardlearn.feedback.choices import Choice
from rewardlearn.feedback.planned import Critique, InitialState, ProxyReward
from rewardlearn.feedback.records import Field

_BETA = Field("beta", optional=True)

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


class Improvement(_GroundedChoice):
    """The person improved the robot's trajectory: the improvement beat the original.

    Args:
        improved: ``(m, d)`` feature counts of the improved trajectories (or ``(d,)``).
        original: ``(m, d)`` feature counts of the robot's originals.
        beta: Rationality.
    """

    record_fields = (Field("improved", "numbers"), Field("original", "numbers"), _BETA)

    def __init__(self, improved, original, *, beta: float = 1.0) -> None:
        better = feature_rows(improved, "improved")
        worse = feature_rows(original, "original", better.shape[1])
        check_rows(worse, "original", len(better))
        self.improved, self.original = better, worse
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

    record_fields = (
        Field("corrected", "numbers"), Field("original", "numbers"),
        Field("alternatives", "numbers"), _BETA,
    )  # fmt: skip

    def __init__(self, corrected, original, alternatives, *, beta: float = 1.0) -> None:
        better = as_float_array(corrected, "corrected", ndim=1)[None]
        d = better.shape[1]
        before = as_float_array(original, "original", ndim=1)
        if before.shape != (d,):
            raise ValueError(f"original: expected shape ({d},) like corrected, got {before.shape}")
        others = feature_rows(alternatives, "alternatives", d)
        options = np.concatenate([better, before[None], others])
        self.corrected, self.original, self.alternatives = better[0], before, others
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

    record_fields = (Field("step_features", "numbers"), Field("stop"), _BETA)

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

    record_fields = (
        Field("trajectory", "numbers"), Field("baseline", "numbers"), Field("rewarded"), _BETA,
    )  # fmt: skip

    def __init__(self, trajectory, baseline, rewarded, *, beta: float = 1.0) -> None:
        judged = feature_rows(trajectory, "trajectory")
        reference = feature_rows(baseline, "baseline", judged.shape[1])
        if len(reference) != 1:
            check_rows(reference, "baseline", len(judged))
        reference = np.broadcast_to(reference, judged.shape)
        self.trajectory, self.baseline = judged, reference
        verdict = as_flags(rewarded, "rewarded")
        if verdict.shape != (len(judged),):
            raise ValueError(
                f"rewarded: expected {len(judged)} verdicts, got shape {verdict.shape}"
            )
        self.rewarded = verdict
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

    record_fields = (
        Field("step_features", "numbers"), Field("start"), Field("length"), _BETA,
    )  # fmt: skip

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
        self.step_features, self.start, self.length = phi, start, int(length)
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

    record_fields = (Field("groundings", "numbers"), Field("chosen"), _BETA)

    def __init__(self, groundings, chosen: int, *, beta: float = 1.0) -> None:
        options = as_float_array(groundings, "groundings", ndim=2)
        if len(options) < 2:
            raise ValueError(
                f"groundings: expected at least two kinds of feedback, got shape {options.shape}"
            )
        chosen = check_index(chosen, "chosen", len(options), "a kind index")
        self.groundings, self.chosen = options, chosen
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

    record_fields = (
        Field("demonstrated", "numbers"), Field("alternatives", "numbers"), _BETA,
    )  # fmt: skip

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
        self.demonstrated, self.alternatives = shown, others
        others = np.broadcast_to(others, (len(shown), *others.shape[-2:]))
        options = np.concatenate([shown[:, None, :], others], axis=1)
        self.choice = Choice(options, np.zeros(len(shown), int), beta=beta)

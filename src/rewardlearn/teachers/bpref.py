"""The scripted teachers of B-Pref (Lee, Smith, Dragan & Abbeel 2021) for segment comparisons.

One configurable teacher covers the benchmark's variants: ``beta`` (Boltzmann "stochastic";
``inf`` for the perfect oracle), ``myopia`` (steps weighted ``gamma^(T - 1 - t)``, so recent
ones count more), ``skip_below`` (skip a query when neither segment's return reaches the
threshold), ``equal_within`` (answer "about equal" when the returns are that close) and
``mistake`` (flip the answer with this probability).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rewardlearn._validation import (
    as_float_array,
    as_rng,
    check_nonnegative,
    check_number,
    check_positive,
    check_unit_interval,
)
from rewardlearn.feedback.choices import Comparison
from rewardlearn.feedback.weak_comparisons import WeakComparison

__all__ = ["BPrefAnswers", "BPrefTeacher"]


class BPrefAnswers(NamedTuple):
    """What the teacher said.

    Attributes:
        feedback: The answered queries (skipped ones left out): a :class:`Comparison`, or a
            :class:`WeakComparison` when the teacher may say "about equal".
        skipped: ``(m,)`` which queries were skipped.
    """

    feedback: Comparison | WeakComparison | None
    skipped: np.ndarray


class BPrefTeacher:
    """A scripted teacher comparing segments by their (myopic) true returns.

    Args:
        weights: ``(d,)`` true reward weights.
        beta: Rationality; ``np.inf`` always prefers the higher return.
        myopia: Discount gamma <= 1 applied backwards from the segment's end.
        skip_below: Skip queries whose segments both return less than this.
        equal_within: Say "about equal" when the returns differ by less than this.
        mistake: Probability of flipping a strict answer.
        rng: Seed or ``numpy.random.Generator``.
    """

    def __init__(
        self,
        weights,
        *,
        beta: float = np.inf,
        myopia: float = 1.0,
        skip_below: float | None = None,
        equal_within: float | None = None,
        mistake: float = 0.0,
        rng=None,
    ) -> None:
        self.weights = as_float_array(weights, "weights", ndim=1)
        if not (beta == np.inf and not isinstance(beta, bool)):
            beta = check_positive(beta, "beta", "rationality (or numpy.inf)")
        myopia = check_number(myopia, "myopia", "discount in (0, 1]")
        if not 0.0 < myopia <= 1.0:
            raise ValueError(f"myopia: expected a discount in (0, 1], got {myopia}")
        self.beta, self.myopia = float(beta), myopia
        self.mistake = check_unit_interval(mistake, "mistake", "probability")
        self.skip_below = None if skip_below is None else check_number(skip_below, "skip_below")
        self.equal_within = (
            None if equal_within is None else check_nonnegative(equal_within, "equal_within")
        )
        self.rng = as_rng(rng)

    def returns(self, segments: np.ndarray) -> np.ndarray:
        """``(m, 2)`` myopic returns of segment pairs ``(m, 2, T, d)`` of per-step features."""
        T = segments.shape[2]
        discount = self.myopia ** np.arange(T - 1, -1, -1)
        return np.einsum("mktd,d,t->mk", segments, self.weights, discount)

    def compare_segments(self, segments, pairs, *, key=None) -> BPrefAnswers:
        """Answer comparisons of rollout segments by their true rewards (for PreferenceRL).

        Args:
            segments: :class:`rewardlearn.rewards.Segments` with ``true_rewards``; each valid
                step is one feature, the environment's reward, so ``weights`` must be
                ``(1,)`` (``[1.0]``: the true return).
            pairs: ``(m, 2)`` indices into ``segments``.
            key: The batch's name (unused: every answer is drawn afresh).

        Returns:
            What :meth:`compare` returns for the pairs' per-step rewards.
        """
        if len(self.weights) != 1:
            raise ValueError(
                f"weights: segments are compared by their one true reward per step, so "
                f"expected weights of shape (1,), got {self.weights.shape}"
            )
        rewards = getattr(segments, "true_rewards", None)
        if rewards is None:
            raise ValueError("segments: expected Segments with true_rewards")
        pairs = np.asarray(pairs)
        if pairs.ndim != 2 or pairs.shape[1] != 2 or not np.issubdtype(pairs.dtype, np.integer):
            raise ValueError(f"pairs: expected (m, 2) integer indices, got {pairs.shape}")
        if pairs.size and (pairs.min() < 0 or pairs.max() >= len(rewards)):
            raise ValueError(f"pairs: expected indices in [0, {len(rewards)}), got {pairs.max()}")
        steps = (rewards * segments.valid)[pairs][..., None]  # (m, 2, T, 1)
        return self.compare(steps)

    def compare(self, segments) -> BPrefAnswers:
        """Answer comparisons of segment pairs given as per-step features ``(m, 2, T, d)``.

        The returned feedback holds the segments' summed (undiscounted) features, which is
        what a learner that assumes a rational, non-myopic teacher models.
        """
        steps = as_float_array(segments, "segments", ndim=4)
        if steps.shape[1] != 2 or steps.shape[3] != len(self.weights):
            raise ValueError(
                f"segments: expected (m, 2, T, {len(self.weights)}) per-step features, got "
                f"{steps.shape}"
            )
        value = self.returns(steps)
        skipped = (
            np.zeros(len(value), bool)
            if self.skip_below is None
            else value.max(axis=1) < self.skip_below
        )
        if np.isinf(self.beta):
            second_better = value[:, 1] > value[:, 0]
        else:
            margin = np.clip(self.beta * (value[:, 1] - value[:, 0]), -700, 700)
            second_better = self.rng.random(len(value)) < 1.0 / (1.0 + np.exp(-margin))
        flipped = self.rng.random(len(value)) < self.mistake
        chosen = (second_better ^ flipped).astype(np.int64)
        if self.equal_within is not None:
            chosen = np.where(np.abs(value[:, 1] - value[:, 0]) < self.equal_within, 2, chosen)
        keep = ~skipped
        if not keep.any():
            return BPrefAnswers(None, skipped)
        options = steps.sum(axis=2)[keep]
        kind = WeakComparison if self.equal_within is not None else Comparison
        return BPrefAnswers(kind(options, chosen[keep]), skipped)

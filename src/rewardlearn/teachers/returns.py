"""A simulated person who compares segments of rollouts by their true returns.

The B-Pref "oracle" and the synthetic labeller of Christiano et al. (2017) answer a
comparison of two segments by their returns under the true reward. This adapter turns the
segments' true returns into a :class:`~rewardlearn.feedback.Comparison` whose options have
one feature, the return, and lets a :class:`~rewardlearn.teachers.BoltzmannTeacher` of
weight ``[1]`` answer it: ``P(a > b) = sigmoid(beta (R(a) - R(b)))``.
"""

from __future__ import annotations

import numpy as np

from rewardlearn._validation import as_float_array
from rewardlearn.feedback.choices import Comparison
from rewardlearn.teachers.boltzmann import BoltzmannTeacher, PerfectTeacher

__all__ = ["ReturnsTeacher"]


class ReturnsTeacher:
    """Answers comparisons of segments from their true returns, Boltzmann-rationally.

    Args:
        beta: Rationality (None: always prefer the higher return).
        rng: Seed or ``numpy.random.Generator``.
    """

    def __init__(self, beta: float | None = 1.0, *, rng=None) -> None:
        self.beta = beta
        self.teacher = (
            PerfectTeacher([1.0]) if beta is None else BoltzmannTeacher([1.0], beta=beta, rng=rng)
        )

    def compare(self, returns, *, model: str = "bradley_terry", beta: float = 1.0) -> Comparison:
        """The comparisons of ``returns`` ``(m, 2)`` (true returns of each pair) answered.

        Args:
            returns: ``(m, 2)`` true returns of both segments of each pair.
            model: The comparison model the answers are stored with (for the learner).
            beta: The rationality stored with them (the learner's assumption).

        Returns:
            A :class:`Comparison` with options ``returns[..., None]`` and ``chosen`` ``(m,)``.
        """
        returns = as_float_array(returns, "returns", ndim=2)
        if returns.shape[1] != 2:
            raise ValueError(f"returns: expected shape (m, 2), got {returns.shape}")
        answered = self.teacher.answer(Comparison(returns[..., None]))
        return Comparison(returns[..., None], np.asarray(answered.chosen), beta=beta, model=model)

    def answer(self, query: Comparison) -> Comparison:
        """A comparison query over one-feature (return) options, answered."""
        return self.teacher.answer(query)

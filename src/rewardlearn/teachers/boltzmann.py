"""Simulated people who answer queries, for experiments without a person in the loop.

A query is an unanswered feedback item, e.g. ``Comparison(options)``; ``teacher.answer(query)``
returns the same item with the teacher's answers filled in. A real person answers through
the same interface.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from rewardlearn._validation import as_float_array, as_rng, check_positive
from rewardlearn.feedback.choices import Choice, Ranking
from rewardlearn.feedback.ratings import Rating

__all__ = ["BoltzmannTeacher", "PerfectTeacher"]

_CHOICE_QUERIES = (Choice, Rating)
"""Queries answered by drawing from ``choice_log_probabilities``: every answer a choice
among the query's choice set, stored in its ``chosen`` (a rating chooses a level)."""


class BoltzmannTeacher:
    """Answers Boltzmann-rationally with its own true weights and rationality.

    Args:
        weights: ``(d,)`` the teacher's true reward weights.
        beta: The teacher's rationality (the model the learner assumes may differ).
        rng: Seed or ``numpy.random.Generator``.
    """

    def __init__(self, weights, *, beta: float = 1.0, rng=None) -> None:
        self.weights = as_float_array(weights, "weights", ndim=1)
        self.beta = check_positive(beta, "beta", "rationality")
        self.rng = as_rng(rng)

    def _check_query(self, query) -> None:
        if not isinstance(query, _CHOICE_QUERIES):
            raise TypeError(
                f"query: expected a choice-type feedback query, got {type(query).__name__}"
            )
        if query.options.shape[-1] != len(self.weights):
            raise ValueError(
                f"query: its options have {query.options.shape[-1]} features, the teacher's "
                f"weights {len(self.weights)}"
            )

    def _log_probabilities(self, query: Choice) -> np.ndarray:
        self._check_query(query)
        return replace(query, chosen=None, beta=self.beta).choice_log_probabilities(self.weights)[0]

    def _rank(self, query: Ranking, noise: np.ndarray) -> Ranking:
        """Orders by ``beta r_w + noise``; with Gumbel noise this samples Plackett-Luce."""
        self._check_query(query)
        utilities = self.beta * query.options @ self.weights + noise  # (m, K)
        k = query.options.shape[1] if query.chosen is None else query.chosen.shape[1]
        return replace(query, chosen=np.argsort(-utilities, axis=1, kind="stable")[:, :k])

    def answer(self, query: Choice) -> Choice:
        """The query answered: each option drawn with probability ``softmax(beta r_w)``.

        Rankings are drawn from the Plackett-Luce model by ordering Gumbel-perturbed
        utilities (Yellott 1977), which gives the same law as a chain of Luce choices.
        """
        if isinstance(query, Ranking):
            return self._rank(query, self.rng.gumbel(size=query.options.shape[:2]))
        log_probabilities = self._log_probabilities(query)  # (m, C)
        probabilities = np.exp(log_probabilities)
        cumulative = np.cumsum(probabilities, axis=1)
        draws = self.rng.random(len(cumulative))[:, None] * cumulative[:, -1:]
        chosen = np.minimum((cumulative <= draws).sum(axis=1), cumulative.shape[1] - 1)
        return replace(query, chosen=chosen)


class PerfectTeacher(BoltzmannTeacher):
    """Always picks the best option under its weights (the limit beta -> infinity)."""

    def __init__(self, weights) -> None:
        super().__init__(weights, beta=1.0)

    def answer(self, query: Choice) -> Choice:
        """The query answered with the most probable option (the best order for rankings)."""
        if isinstance(query, Ranking):
            return self._rank(query, np.zeros(query.options.shape[:2]))
        return replace(query, chosen=self._log_probabilities(query).argmax(axis=1))

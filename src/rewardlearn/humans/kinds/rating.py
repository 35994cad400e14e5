"""Ratings: one trajectory scored on a scale from 1 (worst) to K (best).

The answer becomes a :class:`~rewardlearn.feedback.Rating`, the ordered logit model of
rating-based reinforcement learning (White et al., AAAI 2024), with the session's beta and
the fixed cut-points :data:`CUTPOINTS`.
"""

from __future__ import annotations

import numpy as np

from rewardlearn.feedback.ratings import Rating, even_cutpoints
from rewardlearn.humans.kinds.base import InvalidAnswerError, is_integer, register
from rewardlearn.humans.kinds.pooled import PoolKind
from rewardlearn.humans.kinds.sketch import numbers

__all__ = ["CUTPOINTS", "LEVELS", "RatingKind"]

LEVELS = 5
"""Levels K of the scale, whatever the ``options`` setting (a rating shows one option)."""

CUTPOINTS = even_cutpoints(LEVELS)
"""``[-1.5, -0.5, 0.5, 1.5]``: evenly spaced around 0, one unit of ``beta * reward`` apart,
so a trajectory of reward 0 is most likely rated 3 and each level asks for about
``1 / beta`` more reward than the one below."""


class RatingKind(PoolKind):
    """``{"rating": k}`` with ``k`` in 1..K, stored as given (K = :data:`LEVELS`).

    The pool is one query per trajectory of the domain, scored by the session's
    acquisition function over the K levels (the mutual information of a rating by default);
    ``regret`` and ``volume_removal_rss17``, which compare a query's options, refuse it and
    so are not offered with ratings.
    """

    name = "rating"
    field = "rating"
    feedback_type = Rating
    question = f"How good is this, from 1 (worst) to {LEVELS} (best)?"
    help = f"a score from 1 (worst) to {LEVELS} (best), or s to skip"

    def pool_members(self, n: int, pool_seed: int, options: int) -> np.ndarray:
        """Every trajectory of the pool, one per query: ``(n, 1)``."""
        return np.arange(n)[:, None]

    def batch(self, features: np.ndarray, chosen, beta: float, tie: float):
        """Ratings of ``(m, 1, d)`` (or ``(m, d)``) features, as level indices 0..K-1."""
        features = np.asarray(features)
        rows = features.reshape(-1, features.shape[-1])
        return Rating(rows, chosen, cutpoints=CUTPOINTS, beta=beta)

    def display(self, domain, record: dict) -> dict:
        """The one trajectory as the domain shows it, its text and the number of levels."""
        return {**super().display(domain, record), "levels": LEVELS}

    def normalise(self, domain, record: dict, answer) -> dict:
        """The score, a whole number from 1 to K."""
        rating = self.answered(answer)
        if not (is_integer(rating) and 1 <= rating <= LEVELS):
            raise InvalidAnswerError(
                f"answer.rating: expected an integer from 1 to {LEVELS}, got {rating!r}"
            )
        return {"rating": int(rating)}

    def feedback(self, settings, domain, record: dict, answer: dict):
        """One rating, of level index ``rating - 1``."""
        features = np.asarray(record["features"])[None]
        return self.batch(features, [answer["rating"] - 1], settings.beta, settings.tie)

    def parse(self, text: str, query: dict, domain) -> dict:
        """One score from 1 to K."""
        typed = numbers(text)
        if len(typed) != 1 or not 1 <= typed[0] <= LEVELS:
            raise self.refuse()
        return {"rating": typed[0]}


register(RatingKind())

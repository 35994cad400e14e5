"""Ratings: a person scores each trajectory on an ordinal scale 1..K.

The ordered logit model of rating-based reinforcement learning (White, Wu, Novoseller,
Lawhern, Waytowich & Cao, "Rating-based reinforcement learning", AAAI 2024): with fixed,
increasing cut-points ``c_1 < ... < c_{K-1}``,

    P(rating <= k | w) = sigmoid(c_k - beta r_w(option)),

so the rating is a choice among the K levels, each picked with probability
``sigmoid(c_k - u) - sigmoid(c_{k-1} - u)`` (``c_0 = -inf``, ``c_K = +inf``): a
reward-rational choice (Jeon, Milli & Dragan 2020) whose choice set is the scale.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import KW_ONLY, dataclass, replace

import numpy as np

from rewardlearn._validation import as_float_array
from rewardlearn.feedback.base import Feedback, largest_row_norm, weight_limit
from rewardlearn.feedback.checks import as_chosen, check_rationality, feature_rows
from rewardlearn.feedback.records import Field

__all__ = ["Rating", "as_cutpoints", "even_cutpoints"]


def as_cutpoints(cutpoints, name: str = "cutpoints") -> np.ndarray:
    """``cutpoints`` as a fresh ``(K - 1,)`` float array: finite, strictly increasing, K >= 2.

    Raises:
        TypeError: If the entries are not real numbers.
        ValueError: If the array is not 1-D, empty, not finite or not strictly increasing.
    """
    array = as_float_array(cutpoints, name, ndim=1).copy()
    if len(array) == 0:
        raise ValueError(f"{name}: expected at least one cut-point (a scale of K >= 2 levels)")
    if np.any(np.diff(array) <= 0):
        raise ValueError(f"{name}: expected strictly increasing cut-points, got {array.tolist()}")
    return array


def even_cutpoints(levels: int, spacing: float = 1.0) -> np.ndarray:
    """``levels - 1`` cut-points ``spacing`` apart and centred on 0 (a scale of ``levels``).

    For 5 levels: ``[-1.5, -0.5, 0.5, 1.5]``, so the middle level is most likely for a
    trajectory of reward 0 and each level up asks for about ``spacing / beta`` more reward.

    Raises:
        ValueError: If ``levels`` is not an int >= 2 or ``spacing`` not positive and finite.
    """
    if isinstance(levels, bool) or not isinstance(levels, (int, np.integer)) or levels < 2:
        raise ValueError(f"levels: expected an integer >= 2, got {levels!r}")
    spacing = check_rationality(spacing, "spacing", "spacing")
    return spacing * (np.arange(levels - 1) - (levels - 2) / 2.0)


def _log_sigmoid(x: np.ndarray) -> np.ndarray:
    """``log sigmoid(x) = -log(1 + exp(-x))``, stable for large ``|x|`` (0 at ``x = inf``)."""
    return -np.logaddexp(0.0, -x)


@dataclass(frozen=True, eq=False)
class Rating(Feedback):
    """Ratings of single trajectories on an ordinal scale, by the ordered logit model.

    A rating k (stored as the index ``k - 1`` in ``0..K-1``) of an option of utility
    ``u = beta w . Phi`` has probability ``sigmoid(c_k - u) - sigmoid(c_{k-1} - u)``
    (White et al., AAAI 2024). Its logarithm is computed as

        log sigmoid(c_k - u) + log sigmoid(u - c_{k-1}) + log(1 - exp(c_{k-1} - c_k)),

    since ``sigmoid(a) - sigmoid(b) = sigmoid(a) sigmoid(-b) (1 - exp(b - a))``: every term
    is finite and accurate however large ``|u|`` is, and the last depends on the cut-points
    only.

    Args:
        options: ``(m, d)`` feature counts of the rated trajectories, one per rating (or
            one ``(d,)`` row).
        chosen: ``(m,)`` level index of each rating in ``[0, K)``; None for a query not
            yet answered.
        cutpoints: ``(K - 1,)`` finite, strictly increasing cut-points (K >= 2 levels).
        beta: Rationality of the person rating.
    """

    options: np.ndarray
    chosen: np.ndarray | None = None
    _: KW_ONLY
    cutpoints: np.ndarray
    beta: float = 1.0

    record_fields = (
        Field("options", "numbers"),
        Field("chosen"),
        Field("cutpoints", "numbers"),
        Field("beta", optional=True),
    )
    pool_fields = ("beta", "cutpoints")

    def __post_init__(self) -> None:
        options = feature_rows(self.options, "options").copy()
        object.__setattr__(self, "options", options)
        cutpoints = as_cutpoints(self.cutpoints)
        object.__setattr__(self, "cutpoints", cutpoints)
        object.__setattr__(self, "chosen", as_chosen(self.chosen, len(options), self.n_levels))
        object.__setattr__(self, "beta", check_rationality(self.beta))
        # each term is at most |c| + |u|, and u at most beta max|w| max ||Phi||_1
        scale = 2.0 * max(self.beta, 1.0) * largest_row_norm(options)
        limit = weight_limit(scale, 2.0 * max(len(options), 1) * self.n_levels)
        object.__setattr__(self, "_weight_limit", limit)

    @property
    def n_features(self) -> int:
        """Feature dimension d."""
        return self.options.shape[1]

    @property
    def n_answers(self) -> int:
        """Number of ratings m."""
        return self.options.shape[0]

    @property
    def n_levels(self) -> int:
        """Levels K of the scale."""
        return len(self.cutpoints) + 1

    def _bounds(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(K,)`` upper and lower cut-point of each level, and the log of its width term."""
        upper = np.append(self.cutpoints, np.inf)
        lower = np.insert(self.cutpoints, 0, -np.inf)
        with np.errstate(over="ignore"):
            width = np.log(-np.expm1(lower - upper))  # 0 at the open ends
        return upper, lower, width

    def _utilities(self, W) -> tuple[np.ndarray, bool]:
        """``(n, m)`` utility ``beta w . Phi`` of each rated option."""
        weights, single = self._weights(W)
        return self.beta * (weights @ self.options.T), single

    def _answered(self) -> np.ndarray:
        if self.chosen is None:
            raise ValueError("chosen: this query has not been answered yet")
        return self.chosen

    @staticmethod
    def _log_level(u, upper, lower, width) -> np.ndarray:
        return _log_sigmoid(upper - u) + _log_sigmoid(u - lower) + width

    def choice_log_probabilities(self, W) -> np.ndarray:
        """``(n, m, K)`` log-probability of each level of the scale for each option."""
        utilities, _ = self._utilities(W)
        upper, lower, width = self._bounds()
        return self._log_level(utilities[..., None], upper, lower, width)

    def log_likelihood(self, W):
        """``sum_ratings log P(level given | w)`` for each row of W, ``(n,)``."""
        chosen = self._answered()
        utilities, single = self._utilities(W)
        upper, lower, width = self._bounds()
        total = self._log_level(utilities, upper[chosen], lower[chosen], width[chosen]).sum(1)
        return float(total[0]) if single else total

    def answer_indices(self) -> tuple[np.ndarray, np.ndarray]:
        """The level of each rating, each of weight 1."""
        chosen = self._answered()
        return chosen, np.ones(len(chosen))

    def pool_key(self):
        """Answered ratings pool with those of equal beta and cut-points (and width d)."""
        key = super().pool_key()
        return None if self.chosen is None else (*key, self.n_features)

    @classmethod
    def pooled(cls, items: Sequence[Rating]) -> Rating:
        """The ratings of ``items`` (of one pool key) as one item."""
        options = np.concatenate([item.options for item in items])
        chosen = np.concatenate([item.chosen for item in items])
        return replace(items[0], options=options, chosen=chosen)

    def answered(self, chosen) -> Rating:
        """The same options with these ratings (level indices)."""
        return replace(self, chosen=chosen)

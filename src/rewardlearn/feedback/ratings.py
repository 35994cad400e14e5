"""Ratings: a person scores each trajectory on an ordinal scale 1..K.

The ordered logit model of rating-based reinforcement learning (White, Wu, Novoseller,
Lawhern, Waytowich & Cao, "Rating-based reinforcement learning", AAAI 2024): with fixed,
increasing cut-points ``c_1 < ... < c_{K-1}``,

    P(rating <= k | w) = sigmoid(c_k - beta r_w(option)),

so the rating is a choice among the K levels, each picked with probability
``sigmoid(c_k - u) - sigmoid(c_{k-1} - u)`` (``c_0 = -inf``, ``c_K = +inf``): a
reward-rational choice (Jeon, Milli & Dragan 2020) whose choice set is the scale.

Cut-points are fixed per item, or learned: :func:`fit_cutpoints` gives the most probable
cut-points of a set of ratings under reward weights or posterior samples, and alternating
it with a posterior over the weights learns both (an EM-like scheme; the ordered-logit
log-likelihood is concave in the cut-points, so each step has one optimum).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import KW_ONLY, dataclass, replace

import numpy as np

from rewardlearn._validation import as_float_array, check_positive
from rewardlearn.feedback.base import Feedback, largest_row_norm, weight_limit
from rewardlearn.feedback.checks import as_chosen, check_rationality, feature_rows
from rewardlearn.feedback.records import Field

__all__ = ["Rating", "as_cutpoints", "even_cutpoints", "fit_cutpoints"]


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

    @property
    def n_choices(self) -> int:
        """Answers each rating query offers: the K levels."""
        return self.n_levels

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


_FIRST_CUT = 1e4
_LOG_GAP = (-10.0, 20.0)


def _level_gradients(u, chosen, cutpoints) -> tuple[float, np.ndarray]:
    """Sum of ``log P(chosen | u)`` over ``(n, m)`` utilities and its gradient in the cuts."""
    upper = np.append(cutpoints, np.inf)[chosen]
    lower = np.insert(cutpoints, 0, -np.inf)[chosen]
    with np.errstate(over="ignore"):
        width = np.log(-np.expm1(lower - upper))
    log_p = Rating._log_level(u, upper, lower, width)  # (n, m)
    with np.errstate(invalid="ignore"):
        # d log p / d upper = sigmoid'(upper - u) / p, d / d lower = -sigmoid'(lower - u) / p
        up = np.exp(_log_sigmoid(upper - u) + _log_sigmoid(u - upper) - log_p)
        down = np.exp(_log_sigmoid(lower - u) + _log_sigmoid(u - lower) - log_p)
    up, down = np.nan_to_num(up), np.nan_to_num(down)  # the open ends have no cut-point
    K = len(cutpoints) + 1
    gradient = np.bincount(chosen, up.sum(axis=0), K)[: K - 1]
    gradient -= np.bincount(chosen, down.sum(axis=0), K)[1:]
    return float(log_p.sum()), gradient


def fit_cutpoints(ratings, W, *, prior_scale: float = 10.0, initial=None) -> np.ndarray:
    """The most probable cut-points of ratings given reward weights or posterior samples.

    Maximises ``mean_w sum_i log P(k_i | beta_i w . Phi_i, c) - |c|^2 / (2 prior_scale^2)``
    over increasing cut-points (parametrised as ``c_1`` and log-gaps; L-BFGS-B with the
    exact gradient, ``|c_1| <= 1e4`` and gaps between 5e-5 and 5e8). Averaging over
    posterior samples makes it the M-step of an EM-like scheme: alternate it with
    :func:`rewardlearn.inference.posterior` on ratings carrying the cut-points found
    (``dataclasses.replace(item, cutpoints=c)``) to learn both. The weak Gaussian prior
    keeps a level nobody used from pushing its cut-point to infinity.

    Args:
        ratings: A :class:`Rating` or a list (or tuple) of them, answered, of one number
            of levels and one feature dimension d.
        W: ``(d,)`` reward weights or ``(n, d)`` posterior samples.
        prior_scale: Standard deviation of the Gaussian prior on each cut-point, in
            [1e-3, 1e6].
        initial: ``(K - 1,)`` starting cut-points; the first item's by default.

    Returns:
        ``(K - 1,)`` strictly increasing cut-points.

    Raises:
        TypeError: If ``ratings`` holds something other than ratings.
        ValueError: If they are unanswered, empty, or disagree on the levels or d, or W
            does not match them.
    """
    import scipy.optimize

    if isinstance(ratings, Rating):
        items = [ratings]
    elif isinstance(ratings, (list, tuple)):
        items = list(ratings)
    else:
        raise TypeError(
            f"ratings: expected a Rating or a list of them, got {type(ratings).__name__}"
        )
    if not items or not all(isinstance(item, Rating) for item in items):
        raise TypeError("ratings: expected a Rating or a non-empty sequence of Rating items")
    K, d = items[0].n_levels, items[0].n_features
    if any(item.n_levels != K or item.n_features != d for item in items):
        raise ValueError("ratings: expected items of one number of levels and one dimension d")
    if any(item.chosen is None for item in items):
        raise ValueError("ratings: expected answered ratings, got a query not yet answered")
    scale = check_positive(prior_scale, "prior_scale")
    if not 1e-3 <= scale <= 1e6:
        raise ValueError(f"prior_scale: expected a value in [1e-3, 1e6], got {scale:g}")
    utilities = np.concatenate([item._utilities(W)[0] for item in items], axis=1)  # (n, m)
    chosen = np.concatenate([item._answered() for item in items])
    start = as_cutpoints(items[0].cutpoints if initial is None else initial, "initial")
    if len(start) != K - 1:
        raise ValueError(f"initial: expected {K - 1} cut-points, got {len(start)}")
    n = len(utilities)

    def cuts(theta):
        return theta[0] + np.concatenate([[0.0], np.cumsum(np.exp(theta[1:]))])

    def negative(theta):
        c = cuts(theta)
        value, by_cut = _level_gradients(utilities, chosen, c)
        value, by_cut = value / n - c @ c / (2 * scale**2), by_cut / n - c / scale**2
        tail = np.cumsum(by_cut[::-1])[::-1]  # d c_j / d theta_k = exp(theta_k) for j >= k
        return -value, -np.concatenate([[tail[0]], np.exp(theta[1:]) * tail[1:]])

    # bounded so that cut-points stay finite and distinct: |c_1| <= 1e4, gaps in [5e-5, 5e8]
    bounds = [(-_FIRST_CUT, _FIRST_CUT)] + [_LOG_GAP] * (K - 2)
    with np.errstate(divide="ignore", over="ignore"):
        theta = np.concatenate([[start[0]], np.log(np.diff(start))])
    theta = np.clip(theta, *np.array(bounds).T)
    best = scipy.optimize.minimize(negative, theta, jac=True, method="L-BFGS-B", bounds=bounds)
    return as_cutpoints(cuts(best.x), "cutpoints")

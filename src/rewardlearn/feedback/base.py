"""The reward-rational choice model every kind of feedback shares (Jeon, Milli & Dragan 2020).

A person offered a choice set C picks c with probability

    P(c | w) = exp(beta r_w(c)) / sum_{c' in C} exp(beta r_w(c')),

where each option is grounded to trajectories and ``r_w(c) = w . Phi(c)`` is linear in its
feature counts. A feedback type is then a choice set and a grounding; this module holds the
base class and the numerically careful pieces they share.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from rewardlearn._validation import as_float_array, check_finite, check_positive_int
from rewardlearn.feedback._checks import as_chosen

__all__ = ["Feedback", "as_weights", "log_softmax_choice"]


WEIGHT_LIMIT = 1e300
"""Largest weight magnitude any feedback accepts."""

_FLOAT_MAX = float(np.finfo(np.float64).max)

_LOG_LIKELIHOOD_LIMIT = 1e300
"""Largest magnitude a log-likelihood's terms may sum to, leaving float64 headroom."""


def weight_limit(scale: float, terms: float, *, power: int = 1) -> float:
    """The largest ``max |w|`` for which a likelihood stays within the floating-point range.

    Args:
        scale: A bound on ``|u| / max |w|`` for every utility (or value) ``u`` the
            likelihood computes, e.g. ``beta`` times the largest L1 norm of a feature row.
        terms: How many terms of size ``|u| ** power`` the log-likelihood adds up (with
            headroom for the log-normaliser).
        power: The power of ``u`` in each term: 1 for a softmax, 2 for a probit tail.

    Returns:
        At most :data:`WEIGHT_LIMIT`; 0 where ``scale`` itself is infinite.
    """
    if not scale > 0:
        return WEIGHT_LIMIT
    if not np.isfinite(scale):
        return 0.0
    budget = (_LOG_LIKELIHOOD_LIMIT / max(float(terms), 1.0)) ** (1.0 / power)
    return min(WEIGHT_LIMIT, budget / scale)


def largest_row_norm(array: np.ndarray) -> float:
    """The largest L1 norm of a row (last axis) of a finite array; inf where it overflows."""
    if array.size == 0:
        return 0.0
    with np.errstate(over="ignore"):
        return float(np.abs(array).sum(axis=-1).max())


def as_weights(W, n_features: int, limit: float | None = None) -> tuple[np.ndarray, bool]:
    """``W`` as a ``(n, d)`` batch, and whether a single ``(d,)`` vector was given.

    Args:
        W: ``(d,)`` weights or a batch ``(n, d)``.
        n_features: The feature dimension d, a positive int.
        limit: The largest magnitude a weight may have (a feedback's bound, beyond which
            its likelihood would overflow); None: any finite weight.

    Raises:
        TypeError: If ``W`` is not an array of real numbers.
        ValueError: If ``n_features`` is not a positive int, or ``W`` has the wrong rank,
            a width other than ``n_features``, an entry that is not finite or one beyond
            ``limit``.
    """
    if type(n_features) is not int or n_features < 1:  # the common case costs one test
        n_features = check_positive_int(n_features, "n_features")
    if isinstance(W, np.ndarray) and W.dtype == np.float64 and W.ndim in (1, 2):
        weights = W  # checked below: one reduction finds NaN, inf and overflow at once
    else:
        weights = as_float_array(W, "W", ndim=(1, 2))
    if weights.shape[-1] != n_features:
        raise ValueError(
            f"W: expected {n_features} weights per row (n_features, the feedback's features), "
            f"got shape {weights.shape}"
        )
    bound = _FLOAT_MAX if limit is None else limit
    if weights.size and not np.abs(weights).max() <= bound:
        check_finite(weights, "W")
        peak = float(np.abs(weights).max())
        raise ValueError(
            f"W: weights as large as {peak:.3g} take the likelihood (given the feedback's beta "
            f"and features) beyond the floating-point range; expected magnitudes up to "
            f"{bound:.3g}"
        )
    return np.atleast_2d(weights), weights.ndim == 1


def log_softmax_choice(utilities, chosen) -> np.ndarray:
    """``log softmax(utilities)[chosen]`` over the last axis: ``(n, m, K), (m,) -> (n, m)``.

    Computed stably (shifted by each row's maximum). For the few options of a query the
    reductions run option by option, which numpy does far faster than reducing a short
    last axis.

    Args:
        utilities: ``(n, m, K)`` finite utilities of the K options of m answers.
        chosen: ``(m,)`` integer index of the option picked in each answer.

    Raises:
        ValueError: If the shapes do not match, an entry is not finite or an index lies
            outside ``[0, K)``.
    """
    array = as_float_array(utilities, "utilities", ndim=3)
    _, m, K = array.shape
    if K == 0:
        raise ValueError(f"utilities: expected at least one option, got shape {array.shape}")
    if chosen is None:
        raise ValueError(f"chosen: expected {m} integer option indices, got None")
    return _log_softmax_choice(array, as_chosen(chosen, m, K))


def _log_softmax_choice(utilities: np.ndarray, chosen: np.ndarray) -> np.ndarray:
    """:func:`log_softmax_choice` without the checks, for likelihoods in inner loops."""
    K = utilities.shape[-1]
    picked = np.take_along_axis(utilities, chosen[None, :, None], axis=-1)[..., 0]
    if K > 16:
        top = utilities.max(axis=-1)
        total = np.exp(utilities - top[..., None]).sum(axis=-1)
        return picked - top - np.log(total)
    top = utilities[..., 0].copy()
    for k in range(1, K):
        np.maximum(top, utilities[..., k], out=top)
    total = np.zeros_like(top)
    for k in range(K):
        total += np.exp(utilities[..., k] - top)
    return picked - top - np.log(total)


class Feedback(ABC):
    """One or more answers of one kind, with a likelihood vectorised over weight samples.

    Subclasses define :meth:`choice_log_probabilities` over their choice set (used to check
    that probabilities sum to one and by simulated teachers to answer) and
    :meth:`log_likelihood`, the log-probability of the answers actually given.
    """

    n_features: int
    beta: float
    _weight_limit = WEIGHT_LIMIT
    """The largest weight magnitude the likelihood takes (see :func:`weight_limit`)."""

    @abstractmethod
    def choice_log_probabilities(self, W) -> np.ndarray:
        """``(n, m, C)`` log-probability of each option in the choice set of each answer."""

    @abstractmethod
    def log_likelihood(self, W) -> np.ndarray:
        """Summed log-probability of the given answers, ``(n,)`` (a float for ``(d,)`` W)."""

    def _weights(self, W) -> tuple[np.ndarray, bool]:
        """:func:`as_weights` with this feedback's features and weight bound."""
        return as_weights(W, self.n_features, self._weight_limit)

    def __len__(self) -> int:
        return int(self.n_answers)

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

from rewardlearn._validation import as_float_array, check_positive_int
from rewardlearn.feedback._checks import as_chosen

__all__ = ["Feedback", "as_weights", "log_softmax_choice"]


def as_weights(W, n_features: int) -> tuple[np.ndarray, bool]:
    """``W`` as a ``(n, d)`` batch, and whether a single ``(d,)`` vector was given.

    Args:
        W: ``(d,)`` weights or a batch ``(n, d)``.
        n_features: The feature dimension d, a positive int.

    Raises:
        TypeError: If ``W`` is not an array of real numbers.
        ValueError: If ``n_features`` is not a positive int, or ``W`` has the wrong rank,
            a width other than ``n_features`` or an entry that is not finite.
    """
    if type(n_features) is not int or n_features < 1:  # the common case costs one test
        n_features = check_positive_int(n_features, "n_features")
    weights = as_float_array(W, "W", ndim=(1, 2))
    if weights.shape[-1] != n_features:
        raise ValueError(
            f"W: expected {n_features} weights per row (n_features, the feedback's features), "
            f"got shape {weights.shape}"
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

    @abstractmethod
    def choice_log_probabilities(self, W) -> np.ndarray:
        """``(n, m, C)`` log-probability of each option in the choice set of each answer."""

    @abstractmethod
    def log_likelihood(self, W) -> np.ndarray:
        """Summed log-probability of the given answers, ``(n,)`` (a float for ``(d,)`` W)."""

    def __len__(self) -> int:
        return int(self.n_answers)

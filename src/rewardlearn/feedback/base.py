"""The reward-rational choice model every kind of feedback shares (Jeon, Milli & Dragan 2020).

A person offered a choice set C picks c with probability

    P(c | w) = exp(beta r_w(c)) / sum_{c' in C} exp(beta r_w(c')),

where each option is grounded to trajectories and ``r_w(c) = w . Phi(c)`` is linear in its
feature counts. A feedback type is then a choice set and a grounding; this module holds the
base class and the numerically careful pieces they share.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import ClassVar

import numpy as np

from rewardlearn._validation import as_float_array, check_finite, check_positive_int
from rewardlearn.feedback.checks import as_chosen
from rewardlearn.feedback.records import Field, from_json, to_json

__all__ = ["Feedback", "Field", "as_weights", "feedback_types", "log_softmax_choice"]

_REGISTRY: dict[str, type] = {}


def feedback_types() -> dict[str, type]:
    """Every registered feedback type by name, as saved in the ``type`` of its records.

    A subclass of :class:`Feedback` registers itself when it is defined, unless its name
    starts with an underscore or it is defined with ``register=False``.
    """
    return dict(_REGISTRY)


def _register(cls: type) -> None:
    name = cls.__name__
    known = _REGISTRY.get(name)
    if known is not None and (known.__module__, known.__qualname__) != (
        cls.__module__,
        cls.__qualname__,
    ):
        raise TypeError(
            f"{name}: a feedback type of this name is already registered, from "
            f"{known.__module__}; records name their type, so names must be unique"
        )
    _REGISTRY[name] = cls


def _key_value(value):
    """A hashable stand-in for a pool-key field: the value, an array's bytes or an identity."""
    if value is None or isinstance(value, (bool, int, float, str, tuple)):
        return value
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return ("array", value.shape, value.dtype.str, value.tobytes())
    return ("object", id(value))  # an MDP, say: items pool only within the same one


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


_CHUNK = 262_144
"""Entries of ``(rows, m)`` margins computed at a time, about 2 MB, to stay in cache."""


def _sum_log_sigmoid(weights: np.ndarray, difference: np.ndarray) -> np.ndarray:
    """``sum_j log sigmoid(w_i . d_j)`` for every row, ``(n, d), (m, d) -> (n,)``.

    Uses ``log sigmoid(x) = min(x, 0) - log1p(exp(-|x|))`` in place, over cache-sized
    blocks of rows; 1,000 weights over 10,000 comparisons take about 50 ms on 2 cores.
    """
    rows = max(1, _CHUNK // max(len(difference), 1))
    total = np.empty(len(weights))
    for start in range(0, len(weights), rows):
        margins = weights[start : start + rows] @ difference.T
        work = np.abs(margins)
        np.negative(work, out=work)
        np.exp(work, out=work)
        np.log1p(work, out=work)
        np.minimum(margins, 0.0, out=margins)
        total[start : start + rows] = margins.sum(axis=1) - work.sum(axis=1)
    return total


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
    that probabilities sum to one and by simulated teachers to answer),
    :meth:`log_likelihood`, the log-probability of the answers actually given, and
    :meth:`answer_indices`, which answers those were.

    Each subclass registers itself by name (see :func:`feedback_types`) and describes

    - its record, ``record_fields``: the :class:`Field` s it is saved as and rebuilt
      from (``needs_mdp``: rebuilt with the MDP it was given in as first argument);
    - its pooling, ``pool_fields``: the attributes two items must agree on to be
      concatenated into one by :meth:`pooled` (None: never pooled).
    """

    n_features: int
    beta: float
    _weight_limit = WEIGHT_LIMIT
    """The largest weight magnitude the likelihood takes (see :func:`weight_limit`)."""

    record_fields: ClassVar[tuple[Field, ...] | None] = None
    """The fields a record of this type holds; None: the type cannot be saved."""
    needs_mdp: ClassVar[bool] = False
    """Whether the type is rebuilt from a record with the MDP as its first argument."""
    pool_fields: ClassVar[tuple[str, ...] | None] = None
    """Attributes two items must agree on to be pooled; None: items are never pooled."""

    def __init_subclass__(cls, register: bool = True, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        if register and not cls.__name__.startswith("_"):
            _register(cls)

    @abstractmethod
    def choice_log_probabilities(self, W) -> np.ndarray:
        """``(n, m, C)`` log-probability of each option in the choice set of each answer."""

    @abstractmethod
    def log_likelihood(self, W) -> np.ndarray:
        """Summed log-probability of the given answers, ``(n,)`` (a float for ``(d,)`` W)."""

    def answer_indices(self) -> tuple[np.ndarray, np.ndarray]:
        """Which answers were given, as indices into :meth:`choice_log_probabilities`.

        Returns:
            ``(m,)`` the option picked in each choice set, and ``(m,)`` the weight of its
            log-probability in :meth:`log_likelihood` (1, or a discount).
        """
        raise NotImplementedError(f"{type(self).__name__} does not define answer_indices")

    def to_record(self) -> dict:
        """The JSON-ready record of this item: its ``type`` and its ``record_fields``.

        Raises:
            TypeError: If the type declares no record fields.
        """
        if self.record_fields is None:
            raise TypeError(f"saving {type(self).__name__} is not supported (no record_fields)")
        record = {"type": type(self).__name__}
        for field in self.record_fields:
            record[field.name] = to_json(getattr(self, field.attribute or field.name))
        return record

    @classmethod
    def from_record(cls, record: dict, mdp=None) -> Feedback:
        """The item a record of :meth:`to_record` describes.

        Args:
            record: The record (its ``type`` is not looked at).
            mdp: The MDP the item was given in, for types with ``needs_mdp``.

        Raises:
            TypeError: If the type declares no record fields.
            ValueError: If a required field is missing, the MDP is needed and not given, or
                a field's value is refused, naming the field.
        """
        if cls.record_fields is None:
            raise TypeError(f"loading {cls.__name__} is not supported (no record_fields)")
        missing = [f.name for f in cls.record_fields if not f.optional and f.name not in record]
        if missing:
            raise ValueError(f"missing field(s) {missing}")
        if cls.needs_mdp and mdp is None:
            raise ValueError(f"a {cls.__name__} record needs the mdp it was given in")
        arguments = {
            field.name: from_json(record[field.name], field.name, field.kind)
            for field in cls.record_fields
            if field.name in record
        }
        return cls(mdp, **arguments) if cls.needs_mdp else cls(**arguments)

    def pool_key(self):
        """What another item must match for the two to be pooled; None: never pooled.

        The type and the value of each of its ``pool_fields`` (an MDP by identity).
        """
        if self.pool_fields is None:
            return None
        return (type(self), *(_key_value(getattr(self, name)) for name in self.pool_fields))

    @classmethod
    def pooled(cls, items: Sequence[Feedback]) -> Feedback:
        """One item whose log-likelihood is the sum of those of ``items``, of equal pool key.

        Raises:
            TypeError: If the type is never pooled.
        """
        raise TypeError(f"{cls.__name__} items are not pooled")

    def _weights(self, W) -> tuple[np.ndarray, bool]:
        """:func:`as_weights` with this feedback's features and weight bound."""
        return as_weights(W, self.n_features, self._weight_limit)

    def __len__(self) -> int:
        return int(self.n_answers)


class _GroundedChoice(Feedback):
    """Feedback that is a :class:`~rewardlearn.feedback.Choice` over options it builds.

    The options are built from what the person did; the record holds what they did.
    """

    choice: Feedback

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

    def answer_indices(self) -> tuple[np.ndarray, np.ndarray]:
        """The grounded option each answer picks, each of weight 1."""
        return self.choice.answer_indices()

"""Argument checks the feedback types share, for new feedback types too.

Each check names the argument it looks at and says what was expected. They run when a
feedback item is built, so that ``log_likelihood`` (called in sampler inner loops) only
has to check the weights it is given.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from numbers import Integral

import numpy as np

from rewardlearn._validation import as_float_array, check_positive
from rewardlearn.envs.mdp import TabularMDP

__all__ = [
    "as_chosen",
    "as_flags",
    "as_indices",
    "as_options",
    "as_orders",
    "as_step_features",
    "check_index",
    "check_mdp",
    "check_rationality",
    "check_returns",
    "check_rows",
    "feature_rows",
    "reward_range",
]


def _type_name(value) -> str:
    return type(value).__name__


def check_mdp(mdp, name: str = "mdp") -> TabularMDP:
    """``mdp`` itself, raising ``TypeError`` unless it is a :class:`TabularMDP`."""
    if not isinstance(mdp, TabularMDP):
        raise TypeError(f"{name}: expected a TabularMDP, got {_type_name(mdp)}")
    return mdp


def check_rationality(value, name: str = "beta", what: str = "rationality") -> float:
    """``value`` as a positive finite float; booleans, strings and arrays are refused."""
    return check_positive(value, name, what)


@contextmanager
def reward_range(name: str) -> Iterator[None]:
    """Raise the planners' complaint about rewards out of range under ``name``.

    The planners name the reward they were given; where that reward was built from an
    argument (weights, say), the argument is what the caller has to change.
    """
    try:
        yield
    except ValueError as error:
        message = str(error)
        if not message.startswith(("reward:", "reward, beta:")):
            raise
        raise ValueError(f"{name}: the rewards it gives are out of range ({message})") from error


def check_index(value, name: str, upper: int, what: str = "an index") -> int:
    """``value`` as an int in ``[0, upper)``; floats, booleans and negatives are refused."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, Integral):
        raise ValueError(f"{name}: expected {what} in [0, {upper}), got {value!r}")
    if not 0 <= value < upper:
        raise ValueError(f"{name}: expected {what} in [0, {upper}), got {value}")
    return int(value)


def as_indices(values, name: str, upper: int, *, what: str = "indices") -> np.ndarray:
    """``values`` as a 1-D int64 array of entries in ``[0, upper)`` (a scalar is one entry).

    Only integer arrays are accepted: floats are not truncated, booleans are not read as
    0 and 1, and negative entries do not count from the end.
    """
    array = np.atleast_1d(_array(values, name, f"integer {what}"))
    if array.size == 0 and array.ndim == 1:
        return np.zeros(0, np.int64)
    if array.dtype.kind not in "iu" or array.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D array of integer {what}, got {_describe(array)}")
    low, high = array.min(), array.max()
    if low < 0 or high >= upper:
        bad = int(np.flatnonzero((array < 0) | (array >= upper))[0])
        raise ValueError(f"{name}: expected {what} in [0, {upper}), got {array[bad]} at {bad}")
    return array.astype(np.int64)


def as_flags(values, name: str) -> np.ndarray:
    """``values`` as a 1-D bool array; only real booleans are accepted (not 0/1 or "no")."""
    array = np.atleast_1d(_array(values, name, "booleans"))
    if array.size == 0 and array.ndim == 1:
        return np.zeros(0, bool)
    if array.dtype != bool or array.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D array of booleans, got {_describe(array)}")
    return array


def _describe(array: np.ndarray) -> str:
    if array.dtype == object or array.dtype.kind in "USV":
        return f"{array.dtype.name} entries with shape {array.shape}"
    return f"{array.dtype.name} array with shape {array.shape}"


def as_options(options, n_options: int | None = None) -> np.ndarray:
    """Options ``(m, K, d)`` (or one answer's ``(K, d)``) as a fresh float array, K >= 2."""
    array = as_float_array(options, "options", ndim=(2, 3)).copy()  # never a view of the caller's
    array = array[None] if array.ndim == 2 else array
    if n_options is not None and array.shape[1] != n_options:
        raise ValueError(
            f"options: expected {n_options} options per answer, got shape {array.shape}"
        )
    if array.shape[1] < 2:
        raise ValueError(f"options: a choice needs at least two options, got shape {array.shape}")
    return array


def as_chosen(chosen, n_answers: int, n_options: int, name: str = "chosen") -> np.ndarray | None:
    """One option index in ``[0, n_options)`` per answer, or None for an unanswered query."""
    if chosen is None:
        return None
    index = np.atleast_1d(_array(chosen, name, "integer option indices"))
    if index.size == 0 and index.ndim == 1 and n_answers == 0:
        return np.zeros(0, np.int64)
    if index.dtype.kind not in "iu" or index.shape != (n_answers,):
        raise ValueError(f"{name}: expected {n_answers} integer option indices, got {index!r}")
    if n_answers and (index.min() < 0 or index.max() >= n_options):
        bad = int(np.flatnonzero((index < 0) | (index >= n_options))[0])
        raise ValueError(
            f"{name}: answer {bad} picks option {index[bad]}, outside [0, {n_options})"
        )
    return index.astype(np.int64)


def as_orders(chosen, n_answers: int, n_options: int) -> np.ndarray:
    """Rankings ``(m, k)`` of option indices, best first, 1 <= k <= K and no repeats."""
    order = _array(chosen, "chosen", "integer orders")
    order = order[None] if order.ndim == 1 else order
    if (
        order.dtype.kind not in "iu"
        or order.ndim != 2
        or order.shape[0] != n_answers
        or not 1 <= order.shape[1] <= n_options
    ):
        raise ValueError(
            f"chosen: expected ({n_answers}, k) integer orders with 1 <= k <= {n_options}, "
            f"got {_describe(order)}"
        )
    if order.size and (order.min() < 0 or order.max() >= n_options):
        raise ValueError(f"chosen: option indices must lie in [0, {n_options})")
    if any(len(set(row)) != len(row) for row in order.tolist()):
        raise ValueError("chosen: a ranking lists each option at most once")
    return order.astype(np.int64)


def _array(values, name: str, expected: str) -> np.ndarray:
    """``np.asarray(values)``, with rows of different lengths reported under ``name``."""
    try:
        return np.asarray(values)
    except (TypeError, ValueError):
        raise ValueError(
            f"{name}: expected an array of {expected}, got rows of different lengths"
        ) from None


def feature_rows(values, name: str, d: int | None = None) -> np.ndarray:
    """Feature counts ``(m, d)`` (one ``(d,)`` row is one answer), of width ``d`` if given."""
    array = as_float_array(values, name, ndim=(1, 2))
    array = array[None] if array.ndim == 1 else array
    if d is not None and array.shape[1] != d:
        raise ValueError(f"{name}: expected {d} features per row, got shape {array.shape}")
    return array


def check_rows(array: np.ndarray, name: str, m: int) -> None:
    """Raise unless ``array`` has ``m`` rows, one per answer."""
    if len(array) != m:
        raise ValueError(f"{name}: expected {m} rows (one per answer), got shape {array.shape}")


def as_step_features(values, what: str) -> np.ndarray:
    """``step_features`` ``(T, d)`` with at least two steps, so that there is a choice."""
    phi = as_float_array(values, "step_features", ndim=2)
    if len(phi) < 2:
        raise ValueError(
            f"step_features: {what} needs a trajectory of at least two steps, got shape {phi.shape}"
        )
    return phi


def check_returns(returns, shape: tuple[int, ...]):
    """``returns`` itself, raising unless it is a torch tensor of the given shape."""
    import torch

    if not torch.is_tensor(returns):
        raise TypeError(f"returns: expected a torch tensor, got {_type_name(returns)}")
    if tuple(returns.shape) != shape:
        raise ValueError(
            f"returns: expected shape {shape} (answers, options), got {tuple(returns.shape)}"
        )
    return returns

"""Argument checks shared across the package.

Every check names the argument it looks at and says what was expected, so that a bad call
fails at the line that made it rather than deep inside a solver.
"""

from __future__ import annotations

from collections.abc import Sequence
from numbers import Real

import numpy as np

PROBABILITY_ATOL = 1e-8
"""Tolerance for a probability vector or transition row to count as summing to 1."""

_REAL_KINDS = "biuf"  # numpy dtype kinds read as real numbers: bool, int, uint, float


def as_float_array(value, name: str, *, ndim: int | Sequence[int] | None = None) -> np.ndarray:
    """Convert ``value`` to a float64 array, rejecting NaN, inf and the wrong rank.

    Only real numbers are accepted: strings (which numpy would parse), complex numbers
    (whose imaginary part would be dropped) and other objects raise ``TypeError``.

    Args:
        value: Anything ``np.asarray`` accepts.
        name: Argument name used in error messages.
        ndim: Allowed number of dimensions (one int or several).

    Returns:
        The array as float64 (a view where no conversion was needed).

    Raises:
        TypeError: If the values are not real numbers.
        ValueError: If the rank is wrong or an entry is NaN or infinite.
    """
    try:
        array = np.asarray(value)
    except (TypeError, ValueError) as error:
        raise TypeError(
            f"{name}: expected an array of numbers, got {type(value).__name__}"
        ) from error
    kind = array.dtype.kind
    if kind == "O" and all(isinstance(item, Real) for item in array.flat):
        kind = "f"
    if kind not in _REAL_KINDS:
        what = "complex numbers" if kind == "c" else _describe(value, array)
        raise TypeError(f"{name}: expected an array of real numbers, got {what}")
    array = array.astype(np.float64, copy=False)
    if ndim is not None:
        allowed = (ndim,) if isinstance(ndim, int) else tuple(ndim)
        if array.ndim not in allowed:
            expected = " or ".join(str(d) for d in allowed)
            raise ValueError(
                f"{name}: expected an array with {expected} dimensions, got shape {array.shape}"
            )
    check_finite(array, name)
    return array


def _describe(value, array: np.ndarray) -> str:
    """A short name for what was passed: its type, and the dtype of what numpy made of it."""
    if array.dtype.kind in "OUS":
        return f"{type(value).__name__} of {'strings' if array.dtype.kind in 'US' else 'objects'}"
    return f"{type(value).__name__} of dtype {array.dtype}"


def check_finite(array: np.ndarray, name: str) -> None:
    """Raise ``ValueError`` naming ``name`` if ``array`` holds NaN or infinite entries."""
    if not np.all(np.isfinite(array)):
        bad = np.argwhere(~np.isfinite(array))[0]
        where = tuple(int(i) for i in bad)
        raise ValueError(f"{name}: entries must be finite, found {array[where]} at index {where}")


def check_distribution(p: np.ndarray, name: str, *, atol: float = PROBABILITY_ATOL) -> None:
    """Check that the 1-D array ``p`` is non-negative and sums to 1 within ``atol``."""
    if np.any(p < 0):
        i = int(np.argmax(p < 0))
        raise ValueError(f"{name}: probabilities must be non-negative, found {p[i]} at index {i}")
    total = float(p.sum())
    if abs(total - 1.0) > atol:
        raise ValueError(f"{name}: probabilities must sum to 1 (tolerance {atol:g}), got {total!r}")


def check_row_distributions(p: np.ndarray, name: str, *, atol: float = PROBABILITY_ATOL) -> None:
    """Check that every row (last axis) of ``p`` is non-negative and sums to 1 within ``atol``."""
    if np.any(p < 0):
        where = tuple(int(i) for i in np.argwhere(p < 0)[0])
        raise ValueError(f"{name}: probabilities must be non-negative, found {p[where]} at {where}")
    totals = p.sum(axis=-1)
    off = np.abs(totals - 1.0) > atol
    if np.any(off):
        where = tuple(int(i) for i in np.argwhere(off)[0])
        raise ValueError(
            f"{name}: each row's probabilities must sum to 1 (tolerance {atol:g}), found "
            f"{float(totals[where])!r} at row {where}"
        )


def as_rng(rng, name: str = "rng") -> np.random.Generator:
    """Turn ``rng`` (None, an int seed, a SeedSequence or a Generator) into a Generator.

    Args:
        rng: The seed or generator.
        name: Argument name used in error messages (``"random_state"`` for estimators).

    Returns:
        A ``numpy.random.Generator`` (``rng`` itself if it is one).

    Raises:
        TypeError: If ``rng`` is of another type (bools, strings and floats included).
        ValueError: If an int seed is negative.
    """
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None or isinstance(rng, np.random.SeedSequence):
        return np.random.default_rng(rng)
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, (bool, np.bool_)):
        if rng < 0:
            raise ValueError(f"{name}: expected a non-negative int seed, got {rng}")
        return np.random.default_rng(rng)
    raise TypeError(
        f"{name}: expected None, an int seed or a numpy.random.Generator, got {type(rng).__name__}"
    )


def _is_int(value) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _is_real(value) -> bool:
    return isinstance(value, (Real, np.floating, np.integer)) and not isinstance(
        value, (bool, np.bool_)
    )


def _as_float(value) -> float:
    """A real number as a float; an integer beyond the float range becomes infinite."""
    try:
        return float(value)
    except OverflowError:
        return np.inf if value > 0 else -np.inf


def check_positive_int(value, name: str) -> int:
    """Return ``value`` as an int, raising if it is not a positive integer (bools are not)."""
    if not _is_int(value) or value < 1:
        raise ValueError(f"{name}: expected a positive integer, got {value!r}")
    return int(value)


def check_nonnegative_int(value, name: str) -> int:
    """Return ``value`` as an int, raising if it is not an integer >= 0 (bools are not)."""
    if not _is_int(value) or value < 0:
        raise ValueError(f"{name}: expected a non-negative integer, got {value!r}")
    return int(value)


MAX_ELEMENTS = 2**30
"""Most entries of one array built from size arguments (8 GiB of float64).

Sizes (numbers of states, samples, steps) whose arrays would pass this are refused by name,
rather than left to fail inside numpy with an overflow or a message naming nothing."""


def check_size(value, name: str, *, per_unit: int = 1, limit: int = MAX_ELEMENTS) -> int:
    """``value`` as a positive int small enough that ``value * per_unit <= limit``.

    Args:
        value: The size argument (a number of states, steps, samples...).
        name: Argument name used in error messages.
        per_unit: Entries each unit of ``value`` adds to the largest array it sizes (the
            product of the other dimensions of that array).
        limit: Most entries allowed, :data:`MAX_ELEMENTS` by default.

    Returns:
        ``value`` as an int.

    Raises:
        ValueError: If ``value`` is not a positive integer or exceeds the bound.
    """
    number = check_positive_int(value, name)
    most = max(limit // max(int(per_unit), 1), 1)
    if number > most:
        raise ValueError(
            f"{name}: expected a positive integer at most {most} (so that arrays stay within "
            f"{limit} entries), got {value!r}"
        )
    return number


def check_optional_size(value, name: str, *, per_unit: int = 1) -> int | None:
    """None, or ``value`` checked by :func:`check_size`."""
    return None if value is None else check_size(value, name, per_unit=per_unit)


def check_optional_positive_int(value, name: str) -> int | None:
    """None, or ``value`` as a positive int."""
    return None if value is None else check_positive_int(value, name)


def check_number(value, name: str, what: str = "number") -> float:
    """``value`` as a finite float; strings, bools and other objects are refused."""
    if not _is_real(value):
        raise ValueError(f"{name}: expected a finite {what}, got {value!r}")
    number = _as_float(value)
    if not np.isfinite(number):
        raise ValueError(f"{name}: expected a finite {what}, got {number}")
    return number


def check_tol(tol, name: str = "tol") -> float:
    """``tol`` as a positive finite float."""
    return check_positive(tol, name, "tolerance")


def check_positive(value, name: str, what: str = "number") -> float:
    """``value`` as a positive finite float, else ``{name}: expected a positive {what}``."""
    if not _is_real(value):
        raise ValueError(f"{name}: expected a positive {what}, got {value!r}")
    number = _as_float(value)
    if not (np.isfinite(number) and number > 0):
        raise ValueError(f"{name}: expected a positive {what}, got {number}")
    return number


def check_nonnegative(value, name: str, what: str = "number") -> float:
    """``value`` as a finite float >= 0, else ``{name}: expected a non-negative {what}``."""
    if not _is_real(value):
        raise ValueError(f"{name}: expected a non-negative {what}, got {value!r}")
    number = _as_float(value)
    if not (np.isfinite(number) and number >= 0):
        raise ValueError(f"{name}: expected a non-negative {what}, got {number}")
    return number


def check_unit_interval(value, name: str, what: str = "value") -> float:
    """``value`` as a float in [0, 1]."""
    if not _is_real(value) or not 0.0 <= float(value) <= 1.0:
        raise ValueError(f"{name}: expected a {what} in [0, 1], got {value!r}")
    return float(value)


def check_bool(value, name: str) -> bool:
    """``value`` as a bool; only ``bool`` and ``numpy.bool_`` count (not ``"false"`` or 0)."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name}: expected True or False, got {type(value).__name__} {value!r}")
    return bool(value)


def check_choice(value, name: str, choices: Sequence[str]) -> str:
    """``value`` if it is one of the strings ``choices``."""
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name}: expected one of {tuple(choices)}, got {value!r}")
    return value


def check_callable(value, name: str):
    """``value`` if it can be called."""
    if not callable(value):
        raise TypeError(f"{name}: expected a callable, got {type(value).__name__}")
    return value


def check_axis(axis, ndim: int, name: str = "axis") -> int:
    """``axis`` as a non-negative axis of an array with ``ndim`` dimensions."""
    if not _is_int(axis) or not -ndim <= axis < ndim:
        raise ValueError(
            f"{name}: expected an integer axis in [-{ndim}, {ndim}) for an array with {ndim} "
            f"dimensions, got {axis!r}"
        )
    return int(axis) % ndim


def check_positive_ints(values, name: str) -> tuple[int, ...]:
    """A sequence of positive ints (hidden layer widths, say) as a tuple."""
    if isinstance(values, np.ndarray) and values.ndim == 1:
        values = values.tolist()
    if isinstance(values, (str, bytes)) or not isinstance(values, Sequence):
        raise TypeError(f"{name}: expected a sequence of positive integers, got {values!r}")
    return tuple(check_positive_int(v, f"{name}[{i}]") for i, v in enumerate(values))

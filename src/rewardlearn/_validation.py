"""Argument checks shared across the package.

Every check names the argument it looks at and says what was expected, so that a bad call
fails at the line that made it rather than deep inside a solver.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

PROBABILITY_ATOL = 1e-8
"""Tolerance for a probability vector or transition row to count as summing to 1."""


def as_float_array(value, name: str, *, ndim: int | Sequence[int] | None = None) -> np.ndarray:
    """Convert ``value`` to a float64 array, rejecting NaN, inf and the wrong rank.

    Args:
        value: Anything ``np.asarray`` accepts.
        name: Argument name used in error messages.
        ndim: Allowed number of dimensions (one int or several).

    Returns:
        The array as float64 (a view where no conversion was needed).

    Raises:
        TypeError: If the values are not numeric.
        ValueError: If the rank is wrong or an entry is NaN or infinite.
    """
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise TypeError(
            f"{name}: expected an array of numbers, got {type(value).__name__}"
        ) from error
    if ndim is not None:
        allowed = (ndim,) if isinstance(ndim, int) else tuple(ndim)
        if array.ndim not in allowed:
            expected = " or ".join(str(d) for d in allowed)
            raise ValueError(
                f"{name}: expected an array with {expected} dimensions, got shape {array.shape}"
            )
    check_finite(array, name)
    return array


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


def as_rng(rng) -> np.random.Generator:
    """Turn ``rng`` (None, an int seed, a SeedSequence or a Generator) into a Generator."""
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None or isinstance(rng, (int, np.integer, np.random.SeedSequence)):
        return np.random.default_rng(rng)
    raise TypeError(
        f"rng: expected None, an int seed or a numpy.random.Generator, got {type(rng).__name__}"
    )


def check_positive_int(value, name: str) -> int:
    """Return ``value`` as an int, raising if it is not a positive integer."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name}: expected a positive integer, got {value!r}")
    return int(value)


def check_tol(tol) -> float:
    """``tol`` as a positive float."""
    tol = float(tol)
    if not tol > 0:
        raise ValueError(f"tol: expected a positive tolerance, got {tol}")
    return tol


def check_positive(value, name: str, what: str = "number") -> float:
    """``value`` as a positive finite float, else ``{name}: expected a positive {what}``."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a positive {what}, got {value!r}") from None
    if not (np.isfinite(number) and number > 0):
        raise ValueError(f"{name}: expected a positive {what}, got {number}")
    return number

"""The loop shared by value iteration and soft value iteration."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from rewardlearn.planning._arrays import span_stop

Step = Callable[[np.ndarray], tuple[np.ndarray, Any]]
"""``step(V) -> (change, extras)`` with ``T V = V + change``; extras are what the operator
computed on the way (action values, say), for the caller to keep from the last step."""


class Iterate(NamedTuple):
    """Where :func:`iterate` stopped.

    Attributes:
        source: ``(S, k)`` values the last step backed up.
        change: ``(S, k)`` their change, so ``source + change`` is the result.
        extras: What the last step returned besides the change.
        n_iter: Backups performed.
        residual: The stopping statistic, a bound on the Bellman residual of the result.
    """

    source: np.ndarray
    change: np.ndarray
    extras: Any
    n_iter: int
    residual: float


def iterate(
    step: Step, V: np.ndarray, *, gamma: float, tol: float, max_iter: int, extrapolate: bool
) -> Iterate:
    """Apply a discounted Bellman-type operator until its residual is below ``tol``.

    With ``extrapolate`` (allowed when ``T(V + c) = T V + gamma c``, i.e. stochastic
    transitions) the loop stops on the span of the change and takes one last step from the
    extrapolated values (see ``span_stop``); otherwise it stops on the sup norm.
    """
    if max_iter < 1:
        raise ValueError(f"max_iter: expected a positive integer, got {max_iter}")
    residual, iteration = np.inf, 0
    for iteration in range(1, max_iter + 1):
        source = V
        change, extras = step(source)
        if extrapolate:
            residual, offset = span_stop(change, gamma, tol)
            if offset is not None:
                source = source + change + offset
                change, extras = step(source)
                return Iterate(source, change, extras, iteration + 1, residual)
        else:
            residual = float(np.max(np.abs(change)))
            if residual < tol:
                break
        V = source + change
    return Iterate(source, change, extras, iteration, residual)

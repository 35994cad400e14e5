"""Maximising a smooth objective given its value and gradient."""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import scipy.optimize

OPTIMISERS = ("lbfgs", "adam")


class Maximum(NamedTuple):
    """Result of :func:`maximise`: the argument, the value there, and the iterations used."""

    x: np.ndarray
    value: float
    n_iter: int
    converged: bool


def maximise(
    value_and_gradient: Callable[[np.ndarray], tuple[float, np.ndarray]],
    x0: np.ndarray,
    *,
    optimiser: str = "lbfgs",
    lr: float = 0.1,
    max_iter: int = 200,
    tol: float = 1e-6,
) -> Maximum:
    """Maximise ``f`` from ``x0``.

    ``lbfgs`` is scipy's L-BFGS-B on ``-f``; ``adam`` is gradient ascent with the Adam step
    (Kingma & Ba 2015, Algorithm 1) and learning rate ``lr``, stopping when the gradient's
    sup norm falls below ``tol``.
    """
    if optimiser == "lbfgs":

        def negative(x):
            value, gradient = value_and_gradient(x)
            return -value, -gradient

        result = scipy.optimize.minimize(
            negative, x0, jac=True, method="L-BFGS-B",
            options={"maxiter": max_iter, "gtol": tol, "ftol": 1e-12},
        )  # fmt: skip
        return Maximum(result.x, -float(result.fun), int(result.nit), bool(result.success))
    if optimiser != "adam":
        raise ValueError(f"optimiser: expected one of {OPTIMISERS}, got {optimiser!r}")
    x = np.array(x0, dtype=np.float64)
    first, second = np.zeros_like(x), np.zeros_like(x)
    beta1, beta2, eps = 0.9, 0.999, 1e-8
    value = -np.inf
    for step in range(1, max_iter + 1):
        value, gradient = value_and_gradient(x)
        if np.max(np.abs(gradient)) < tol:
            return Maximum(x, float(value), step, True)
        first = beta1 * first + (1 - beta1) * gradient
        second = beta2 * second + (1 - beta2) * gradient**2
        x = x + lr * (first / (1 - beta1**step)) / (np.sqrt(second / (1 - beta2**step)) + eps)
    return Maximum(x, float(value), max_iter, False)

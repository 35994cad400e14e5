"""Maximising a smooth objective given its value and gradient."""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import scipy.optimize

from rewardlearn._validation import check_choice, check_positive, check_positive_int, check_tol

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
    check_settings(optimiser, lr, max_iter, tol)
    if optimiser == "lbfgs":

        def negative(x):
            value, gradient = value_and_gradient(x)
            return -value, -gradient

        result = scipy.optimize.minimize(
            negative, x0, jac=True, method="L-BFGS-B",
            options={"maxiter": max_iter, "gtol": tol, "ftol": 1e-12},
        )  # fmt: skip
        return Maximum(result.x, -float(result.fun), int(result.nit), bool(result.success))
    x = np.array(x0, dtype=np.float64)
    adam = AdamAscent(len(x))
    value = -np.inf
    for step in range(1, max_iter + 1):
        value, gradient = value_and_gradient(x)
        if np.max(np.abs(gradient)) < tol:
            return Maximum(x, float(value), step - 1, True)
        x = adam.step(x, gradient, lr)
    return Maximum(x, float(value), max_iter, False)


def check_settings(optimiser, lr, max_iter, tol) -> None:
    """Raise naming the first of the optimiser settings that is malformed."""
    check_choice(optimiser, "optimiser", OPTIMISERS)
    check_positive(lr, "lr", "learning rate")
    check_positive_int(max_iter, "max_iter")
    check_tol(tol)


class AdamAscent:
    """Adam steps uphill on a parameter vector (Kingma & Ba 2015, Algorithm 1)."""

    def __init__(self, size: int, *, beta1: float = 0.9, beta2: float = 0.999) -> None:
        self.beta1, self.beta2 = beta1, beta2
        self.first, self.second, self.t = np.zeros(size), np.zeros(size), 0

    def step(self, x: np.ndarray, gradient: np.ndarray, lr: float) -> np.ndarray:
        """``x`` moved along the bias-corrected, normalised running mean of gradients."""
        self.t += 1
        self.first = self.beta1 * self.first + (1 - self.beta1) * gradient
        self.second = self.beta2 * self.second + (1 - self.beta2) * gradient**2
        first = self.first / (1 - self.beta1**self.t)
        second = self.second / (1 - self.beta2**self.t)
        return x + lr * first / (np.sqrt(second) + 1e-8)

"""The posterior mode by gradient, and the Laplace approximation around it.

Gradients and Hessians of the log posterior come from central differences, evaluated as
one batch of weight vectors, since every feedback likelihood is vectorised over weights.
On the unit sphere the mode is found over ``theta`` with ``w = theta / |theta|``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.optimize

from rewardlearn._validation import as_float_array
from rewardlearn.inference.mh import check_count, check_real
from rewardlearn.inference.target import (
    GaussianPrior,
    SpherePrior,
    feedback_and_prior,
    log_posterior,
)

__all__ = ["Laplace", "Mode", "laplace", "map_estimate", "torch_map"]


class Mode(NamedTuple):
    """The MAP weights, the log posterior there (up to a constant), and convergence."""

    weights: np.ndarray
    log_posterior: float
    converged: bool


class Laplace(NamedTuple):
    """A Gaussian approximation ``N(mean, covariance)`` of the posterior."""

    mean: np.ndarray
    covariance: np.ndarray

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` draws ``(n, d)``."""
        return rng.multivariate_normal(self.mean, self.covariance, size=n)


def _check_step(step) -> float:
    step = check_real(step, "step", "finite-difference step", positive=True)
    if step > 1.0:
        raise ValueError(f"step: expected a finite-difference step of at most 1, got {step}")
    return step


def map_estimate(feedback, prior=None, *, x0=None, step: float = 1e-5) -> Mode:
    """Maximise the log posterior with L-BFGS and batched central-difference gradients.

    Args:
        feedback: Feedback item(s).
        prior: :func:`~rewardlearn.inference.unit_sphere` (default) or
            :func:`~rewardlearn.inference.gaussian`.
        x0: Starting weights (default: the best of a few prior draws).
        step: Finite-difference step.

    Returns:
        A :class:`Mode`.
    """
    items, prior = feedback_and_prior(feedback, prior)
    d = prior.d
    step = _check_step(step)
    value = log_posterior(items, prior)
    on_sphere = isinstance(prior, SpherePrior)

    def to_weights(theta: np.ndarray) -> np.ndarray:
        return theta / np.linalg.norm(theta, axis=-1, keepdims=True) if on_sphere else theta

    if x0 is None:
        starts = prior.sample(np.random.default_rng(0), 64)
        x0 = starts[int(np.argmax(value(starts)))]
    x0 = as_float_array(x0, "x0", ndim=1)
    if x0.shape != (d,) or (on_sphere and not np.any(x0)):
        raise ValueError(f"x0: expected ({d},) starting weights, not all zero, got {x0!r}")
    if on_sphere:
        x0 = x0 / np.abs(x0).max()  # the same direction, with a norm that cannot overflow
    elif np.abs(x0).max() > 1e150:
        raise ValueError("x0: expected starting weights of magnitude at most 1e150")
    offsets = step * np.concatenate([np.eye(d), -np.eye(d)])

    def negative(theta: np.ndarray):
        values = value(to_weights(np.vstack([theta, theta + offsets])))
        gradient = (values[1 : d + 1] - values[d + 1 :]) / (2 * step)
        return -values[0], -gradient

    result = scipy.optimize.minimize(
        negative, x0, jac=True, method="L-BFGS-B",
        options={"gtol": 1e-7, "maxiter": 500},
    )  # fmt: skip
    return Mode(to_weights(result.x), -float(result.fun), bool(result.success))


def laplace(feedback, prior: GaussianPrior, *, step: float = 1e-4) -> Laplace:
    """Gaussian approximation at the mode, with covariance the inverse negative Hessian.

    Needs a Gaussian prior (weights in R^d): on the sphere the posterior is not a density
    over R^d.
    """
    if not isinstance(prior, GaussianPrior):
        raise ValueError("prior: the Laplace approximation needs a Gaussian prior on R^d")
    step = _check_step(step)
    items, prior = feedback_and_prior(feedback, prior)
    mode = map_estimate(items, prior)
    value = log_posterior(items, prior)
    d = len(mode.weights)
    eye = step * np.eye(d)
    # f(x + e_i + e_j), f(x + e_i - e_j), f(x - e_i + e_j), f(x - e_i - e_j) for all i, j
    plus, minus = eye[:, None, :] + eye[None, :, :], eye[:, None, :] - eye[None, :, :]
    corners = np.concatenate([plus, minus, -minus, -plus]).reshape(-1, d) + mode.weights
    f = value(corners).reshape(4, d, d)
    hessian = (f[0] - f[1] - f[2] + f[3]) / (4 * step**2)
    covariance = np.linalg.inv(-0.5 * (hessian + hessian.T))
    return Laplace(mode.weights, covariance)


def torch_map(feedback, model, *, steps: int = 500, lr: float = 0.01, weight_decay: float = 0.0):
    """Fit a torch reward model to choice-type feedback by maximising the same likelihood.

    Args:
        feedback: Choice-type feedback item(s) (:class:`~rewardlearn.feedback.Choice` and
            its kinds), whose options are feature counts.
        model: A ``torch.nn.Module`` mapping option features ``(..., d)`` to ``(..., 1)``
            returns, e.g. a linear layer or an MLP.
        steps: Adam steps.
        lr: Learning rate.
        weight_decay: L2 penalty on the parameters (a Gaussian prior).

    Returns:
        The trained model (trained in place) and the final log-likelihood.
    """
    import torch

    items, _ = feedback_and_prior(feedback, None)
    if not all(hasattr(item, "torch_log_likelihood") for item in items):
        raise TypeError("feedback: torch_map needs choice-type feedback with option features")
    if not isinstance(model, torch.nn.Module) or not list(model.parameters()):
        raise TypeError(f"model: expected a torch.nn.Module with parameters, got {model!r}")
    if check_count(steps, "steps") < 1:
        raise ValueError("steps: expected at least one step")
    lr = check_real(lr, "lr", "learning rate", positive=True)
    weight_decay = check_real(weight_decay, "weight_decay", "L2 penalty")
    if weight_decay < 0:
        raise ValueError(f"weight_decay: expected a non-negative penalty, got {weight_decay}")
    dtype = next(model.parameters()).dtype
    options = [torch.as_tensor(item.options, dtype=dtype) for item in items]
    optimiser = torch.optim.Adam(model.parameters(), lr=lr, weight_decay=weight_decay)

    def log_likelihood():
        pairs = zip(items, options, strict=True)
        return sum(item.torch_log_likelihood(model(x)[..., 0]) for item, x in pairs)

    for _ in range(steps):
        optimiser.zero_grad()
        (-log_likelihood()).backward()
        optimiser.step()
    with torch.no_grad():
        final = float(log_likelihood())
    if not np.isfinite(final):
        raise ValueError(
            f"lr: training diverged (log-likelihood {final}); try a smaller learning rate"
        )
    return model, final

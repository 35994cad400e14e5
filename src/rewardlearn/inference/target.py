"""The target of inference: priors over reward weights, and the log posterior with feedback.

``log_posterior(feedback, prior)`` is ``log prior(w) + sum_f f.log_likelihood(w)``, batched
over weight vectors: every sampler, optimiser and approximation of
:mod:`rewardlearn.inference` works on it. Each feedback likelihood is that of a
reward-rational choice (Jeon, Milli & Dragan 2020).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import NamedTuple

import numpy as np

from rewardlearn._validation import as_rng, check_size
from rewardlearn.feedback.base import Feedback
from rewardlearn.inference import mh

__all__ = ["GaussianPrior", "SpherePrior", "gaussian", "log_posterior", "unit_sphere"]


def _feedback_items(feedback, name: str) -> list[Feedback]:
    """A Feedback or an iterable of them, as a list; anything else is a TypeError."""
    if isinstance(feedback, Feedback):
        return [feedback]
    if isinstance(feedback, (str, bytes, np.ndarray)) or not isinstance(feedback, Iterable):
        raise TypeError(
            f"{name}: expected a Feedback or a sequence of them, got {type(feedback).__name__}"
        )
    items = list(feedback)
    for i, item in enumerate(items):
        if not isinstance(item, Feedback):
            raise TypeError(f"{name}: item {i} is a {type(item).__name__}, not a Feedback")
    return items


MAX_ELEMENTS = 10**8
"""Most numbers a batch of samples may hold (samples x dimensions): 800 MB of float64."""


class _SphereFields(NamedTuple):
    d: int


class SpherePrior(_SphereFields):
    """Uniform prior on the unit sphere in R^d (the scale of a reward is not identifiable).

    Args:
        d: Dimension, a positive integer.
    """

    __slots__ = ()

    def __new__(cls, d: int):
        """Check the dimension."""
        return super().__new__(cls, check_size(d, "d", limit=MAX_ELEMENTS))

    def log_density(self, W: np.ndarray) -> np.ndarray:
        """Constant on the sphere."""
        return np.zeros(len(W))

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` uniform points on the sphere."""
        n = check_size(n, "n", per_unit=self.d, limit=MAX_ELEMENTS)
        points = as_rng(rng).standard_normal((n, self.d))
        return points / np.linalg.norm(points, axis=1, keepdims=True)

    def proposal(self):
        """Gaussian step, then back onto the sphere."""
        return mh.sphere_proposal


class _GaussianFields(NamedTuple):
    d: int
    scale: float = 1.0


class GaussianPrior(_GaussianFields):
    """Isotropic Gaussian prior ``N(0, scale^2 I)`` on R^d.

    Args:
        d: Dimension, a positive integer.
        scale: Standard deviation of each weight, in [1e-100, 1e100] (its square must be a
            float).
    """

    __slots__ = ()

    def __new__(cls, d: int, scale: float = 1.0):
        """Check the dimension and scale."""
        scale = mh.check_real(scale, "scale", "prior scale", positive=True)
        if not 1e-100 <= scale <= 1e100:
            raise ValueError(f"scale: expected a prior scale in [1e-100, 1e100], got {scale}")
        return super().__new__(cls, check_size(d, "d", limit=MAX_ELEMENTS), scale)

    def log_density(self, W: np.ndarray) -> np.ndarray:
        """Up to a constant."""
        return -0.5 * np.sum(W**2, axis=1) / self.scale**2

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` prior draws."""
        n = check_size(n, "n", per_unit=self.d, limit=MAX_ELEMENTS)
        return self.scale * as_rng(rng).standard_normal((n, self.d))

    def proposal(self):
        """Gaussian random walk whose step is measured in units of the prior's scale."""
        scale = self.scale

        def move(rng: np.random.Generator, position: np.ndarray, step_size: np.ndarray):
            return mh.gaussian_proposal(rng, position, scale * step_size)

        return move


def unit_sphere(d: int) -> SpherePrior:
    """The uniform prior on the unit sphere of R^d."""
    return SpherePrior(d)


def gaussian(d: int, scale: float = 1.0) -> GaussianPrior:
    """An isotropic Gaussian prior on R^d (``scale`` positive and finite)."""
    return GaussianPrior(d, scale)


def _check_prior(prior, d: int):
    """The prior to use for ``d``-dimensional feedback (``None`` means the unit sphere)."""
    if prior is None:
        return unit_sphere(d)
    methods = ("log_density", "sample", "proposal")
    if (
        isinstance(prior, type)
        or not all(callable(getattr(prior, name, None)) for name in methods)
        or isinstance(getattr(prior, "d", None), bool)
        or not isinstance(getattr(prior, "d", None), (int, np.integer))
    ):
        raise TypeError(
            "prior: expected unit_sphere(d), gaussian(d) or an object with d, log_density, "
            f"sample and proposal, got {type(prior).__name__}"
        )
    if prior.d != d:
        raise ValueError(f"prior: expected dimension {d} to match the feedback, got {prior.d}")
    return prior


def feedback_and_prior(feedback, prior) -> tuple[list[Feedback], object]:
    """The feedback items, checked to be at least one and of one dimension, and the prior.

    Raises:
        TypeError: If ``feedback`` holds something that is not a Feedback, or ``prior`` is
            not a prior.
        ValueError: If there is no feedback, or the items or the prior disagree on the
            dimension.
    """
    items = _feedback_items(feedback, "feedback")
    if not items:
        raise ValueError("feedback: expected at least one feedback item")
    dimensions = {item.n_features for item in items}
    if len(dimensions) != 1:
        raise ValueError(f"feedback: items disagree on the number of features {sorted(dimensions)}")
    return items, _check_prior(prior, dimensions.pop())


def log_posterior(feedback, prior=None) -> Callable[[np.ndarray], np.ndarray]:
    """The unnormalised log posterior ``log p(w) + sum_f log P(f | w)`` as a batched function.

    Args:
        feedback: A :class:`rewardlearn.feedback.Feedback` or a sequence of them, each
            answered with the rationality it carries.
        prior: :func:`unit_sphere` (the default, for the feedback's dimension),
            :func:`gaussian`, or an object with ``d``, ``log_density``, ``sample`` and
            ``proposal``.

    Returns:
        ``value(W (n, d)) -> (n,)``; wrap it with
        :func:`rewardlearn.inference.driver.stateless` for the samplers of
        :mod:`rewardlearn.inference.mh`.

    Raises:
        TypeError: If ``feedback`` holds something that is not a Feedback, or ``prior`` is
            not a prior.
        ValueError: If there is no feedback, or the dimensions disagree.
    """
    items, prior = feedback_and_prior(feedback, prior)

    def value(W: np.ndarray) -> np.ndarray:
        total = prior.log_density(W)
        for item in items:
            total = total + item.log_likelihood(W)
        return total

    return value

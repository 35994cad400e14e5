"""The belief protocol: what every belief over reward weights offers the rest of the library.

A belief is a distribution over the reward weights ``w`` ``(d,)`` represented by samples. The
active-learning functions (:func:`rewardlearn.active.score`, :func:`~rewardlearn.active.select`,
:func:`~rewardlearn.active.select_batch`, :class:`~rewardlearn.active.ActiveLearner`, ...) use
nothing beyond :class:`Belief`, so any class that meets it can be used there, and
:func:`rewardlearn.testing.check_belief` proves that a class meets it.

The implementations shipped add more:

- :class:`~rewardlearn.inference.SampleBelief` (Metropolis-within-Gibbs chains, from
  :func:`~rewardlearn.inference.posterior`): ``chains`` chain by chain, ``betas`` and
  ``beta_chains`` for inferred rationalities, ``log_density``, ``map()``, ``acceptance_rate``,
  ``diagnostics()`` (R-hat and effective sample size), ``feedback``, ``prior``, ``settings``
  and a ``burn_in`` argument to ``update``.
- :class:`~rewardlearn.inference.ParticleBelief` (resample-move particles, from
  :func:`~rewardlearn.inference.particle_belief`): ``feedback``, ``prior``, ``moves``, an
  adapted ``step_size`` and the last update's ``acceptance_rate``; updates cost one
  likelihood per particle and new item rather than a fresh chain.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["Belief", "belief_samples"]


@runtime_checkable
class Belief(Protocol):
    """A distribution over reward weights, held as samples.

    Attributes:
        samples: ``(n, d)`` finite samples of the weights, n >= 1, equally weighted.
        n_features: The feature dimension d (``samples.shape[1]``).
    """

    @property
    def samples(self) -> np.ndarray:
        """``(n, d)`` samples of the weights."""
        ...

    @property
    def n_features(self) -> int:
        """Feature dimension d."""
        ...

    def mean(self) -> np.ndarray:
        """Posterior mean of the weights ``(d,)``."""
        ...

    def interval(self, level: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
        """Equal-tailed credible interval of each weight, ``(low (d,), high (d,))``.

        Args:
            level: Probability in (0, 1) the interval holds; a lower level gives a narrower
                interval.
        """
        ...

    def update(self, more_feedback, *, rng=None) -> Belief:
        """The belief after more feedback, of the same kind and dimension.

        Args:
            more_feedback: A Feedback or a sequence of them; an empty sequence keeps the
                belief.
            rng: Seed or ``numpy.random.Generator``; the same seed gives the same belief.
        """
        ...


def belief_samples(belief, name: str = "belief") -> np.ndarray:
    """The ``samples`` of anything that has them, refusing objects that have none.

    Only ``samples`` is read, so a belief of any class works (duck typing).

    Args:
        belief: A :class:`Belief` (or anything with a ``samples`` attribute).
        name: The argument's name for errors.

    Raises:
        TypeError: If ``belief`` has no ``samples``.
    """
    samples = getattr(belief, "samples", None)
    if samples is None:
        raise TypeError(
            f"{name}: expected a belief (an object with samples (n, d), mean(), interval() "
            f"and update()), got {type(belief).__name__}"
        )
    return samples

"""Counting the steps of long computations for the progress bars of the commands.

The samplers and IRL fits take no progress callback, so the commands count their steps
here: the sweeps of the posterior's Gibbs sampler, and the likelihood evaluations of
Bayesian IRL (one per step of all chains together).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator

__all__ = ["birl_with_progress", "counting_sweeps", "posterior_steps"]


def posterior_steps(n_samples: int, n_chains: int, burn_in: int, thin: int) -> int:
    """The sampler steps :func:`rewardlearn.inference.posterior` runs for these settings."""
    return burn_in + -(-n_samples // n_chains) * thin


@contextlib.contextmanager
def counting_sweeps(advance: Callable[[], None]) -> Iterator[None]:
    """Call ``advance()`` after every sweep of the posterior sampler while inside."""
    from rewardlearn.inference import mh

    original = mh.RationalityGibbs.sweep

    def sweep(self, rng, iteration=None):
        moved = original(self, rng, iteration)
        advance()
        return moved

    mh.RationalityGibbs.sweep = sweep
    try:
        yield
    finally:
        mh.RationalityGibbs.sweep = original


def birl_with_progress(advance: Callable[[], None], **settings):
    """A :class:`rewardlearn.algorithms.BayesianIRL` that calls ``advance()`` every step.

    Args:
        advance: Called after each evaluation of the log posterior (all chains at once):
            one to start, then one per burn-in or kept step.
        **settings: The estimator's settings.
    """
    from rewardlearn.algorithms import BayesianIRL

    class CountedBayesianIRL(BayesianIRL):
        def _log_density(self, demonstration):
            log_density = super()._log_density(demonstration)

            def counted(W, values):
                result = log_density(W, values)
                advance()
                return result

            return counted

    return CountedBayesianIRL(**settings)


def birl_steps(n_samples: int, n_chains: int, burn_in: int, thin: int) -> int:
    """The log-posterior evaluations of one Bayesian IRL fit (the start and every step)."""
    return 1 + burn_in + -(-n_samples // n_chains) * thin

"""A belief that grows one answer at a time: resample-move sequential Monte Carlo.

Interactive learning updates the belief after every answer while a person waits, so the
update must cost milliseconds, not a fresh MCMC run. A :class:`ParticleBelief` keeps n
equally weighted particles. Each update (Chopin 2002, "resample-move"):

1. weights every particle by the likelihood of the new feedback only;
2. resamples them (systematic resampling, Kitagawa 1996), so the weights are equal again;
3. moves every particle by a few Metropolis-Hastings steps that leave the full posterior
   (prior times all feedback so far) invariant, restoring the diversity resampling lost.

Choice-family feedback of the same kind is pooled into one item before moving, so the cost
of a move grows with the number of answers only through one matrix product. Given the same
generator, an update is deterministic: replaying stored answers rebuilds the same belief.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rewardlearn._validation import as_float_array, as_rng, check_positive_int, check_size
from rewardlearn.feedback.base import Feedback
from rewardlearn.inference import mh
from rewardlearn.inference.belief import (
    MAX_ELEMENTS,
    _check_prior,
    _feedback_items,
    unit_sphere,
)
from rewardlearn.inference.driver import stateless
from rewardlearn.inference.target import log_posterior

__all__ = ["ParticleBelief", "particle_belief", "pool_feedback", "systematic_resample"]


def systematic_resample(rng: np.random.Generator, log_weights: np.ndarray) -> np.ndarray:
    """Indices ``(n,)`` of n particles drawn in proportion to ``exp(log_weights)``.

    One uniform offset and n evenly spaced points through the weights' cumulative sum: the
    lowest-variance of the standard schemes (Kitagawa 1996).

    Raises:
        ValueError: If ``log_weights`` is empty, holds NaN or +inf, or is -inf throughout.
    """
    rng = as_rng(rng)
    log_weights = np.asarray(log_weights)
    if log_weights.dtype.kind not in "iuf" or log_weights.ndim != 1 or len(log_weights) == 0:
        raise ValueError(
            f"log_weights: expected a non-empty 1-D array of numbers, got {log_weights!r}"
        )
    if np.isnan(log_weights).any() or np.isposinf(log_weights).any():
        raise ValueError("log_weights: entries must be finite or -inf (weight 0)")
    if not np.isfinite(log_weights).any():
        raise ValueError("log_weights: every weight is zero")
    weights = np.exp(log_weights - np.max(log_weights))
    cumulative = np.cumsum(weights)
    cumulative /= cumulative[-1]
    n = len(log_weights)
    points = (rng.random() + np.arange(n)) / n
    return np.minimum(np.searchsorted(cumulative, points, side="right"), n - 1)


def _pool_key(item: Feedback):
    return item.pool_key()


def pool_feedback(feedback: Sequence[Feedback]) -> list[Feedback]:
    """The same likelihood with fewer items: answers of one kind become one item.

    Items whose :meth:`~rewardlearn.feedback.Feedback.pool_key` is equal (the same type
    and the same value of each of its ``pool_fields``: answered choices of one number of
    options, rationality and model; critiques and demonstrations in the same MDP, ...)
    are concatenated by their type's ``pooled``; items of no pool key are kept as they
    are. The summed log-likelihood is unchanged.
    """
    feedback = _feedback_items(feedback, "feedback")
    groups: dict = {}
    kept: list[Feedback] = []
    for item in feedback:
        key = _pool_key(item)
        if key is None:
            kept.append(item)
        else:
            groups.setdefault(key, []).append(item)
    for items in groups.values():
        kept.append(items[0] if len(items) == 1 else _concatenated(items))
    return kept


def _concatenated(items: Sequence[Feedback]) -> Feedback:
    return type(items[0]).pooled(items)


@dataclass(frozen=True, eq=False)
class ParticleBelief:
    """Equally weighted particles of the reward weights.

    Attributes:
        samples: ``(n, d)`` the particles.
        feedback: All feedback conditioned on, in the order given.
        prior: The prior (:func:`rewardlearn.inference.unit_sphere` or ``gaussian``).
        moves: Metropolis-Hastings steps per update.
        step_size: Proposal scale of the next update's moves (adapted towards an
            acceptance rate of 0.3 between updates).
        acceptance_rate: Fraction of the last update's moves that were accepted (None
            before the first update, or with no moves).
    """

    samples: np.ndarray
    feedback: tuple
    prior: object
    moves: int = 10
    step_size: float = 0.3
    acceptance_rate: float | None = None

    def __post_init__(self) -> None:
        samples = as_float_array(self.samples, "samples", ndim=2)
        if len(samples) == 0 or samples.shape[1] == 0:
            raise ValueError(f"samples: expected (n >= 1, d >= 1) particles, got {samples.shape}")
        object.__setattr__(self, "samples", samples)
        object.__setattr__(self, "feedback", tuple(_feedback_items(self.feedback, "feedback")))
        object.__setattr__(self, "prior", _check_prior(self.prior, samples.shape[1]))
        object.__setattr__(self, "moves", mh.check_count(self.moves, "moves"))
        step = mh.check_step_size(self.step_size)
        object.__setattr__(self, "step_size", step)

    @property
    def n_features(self) -> int:
        """Feature dimension d."""
        return self.samples.shape[1]

    def mean(self) -> np.ndarray:
        """Posterior mean ``(d,)``."""
        return self.samples.mean(axis=0)

    def interval(self, level: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
        """Equal-tailed credible interval of each weight: ``(low (d,), high (d,))``."""
        level = mh.check_real(level, "level", "probability in (0, 1)")
        if not 0.0 < level < 1.0:
            raise ValueError(f"level: expected a probability in (0, 1), got {level}")
        tail = (1.0 - level) / 2.0
        low, high = np.quantile(self.samples, [tail, 1.0 - tail], axis=0)
        return low, high

    def update(self, more_feedback, *, rng=None) -> ParticleBelief:
        """The belief after more feedback (an item or a sequence of items).

        Args:
            more_feedback: New answered feedback.
            rng: Seed or generator; the same one gives the same belief.
        """
        more = _feedback_items(more_feedback, "more_feedback")
        generator = as_rng(rng)
        if not more:
            return self
        if any(item.n_features != self.n_features for item in more):
            raise ValueError(f"more_feedback: every item must have {self.n_features} features")
        log_weights = np.zeros(len(self.samples))
        for item in more:
            log_weights = log_weights + item.log_likelihood(self.samples)
        if not np.isfinite(log_weights).any():
            raise ValueError("more_feedback: impossible under every particle")
        samples = self.samples[systematic_resample(generator, log_weights)]
        feedback = (*self.feedback, *more)
        log_density = stateless(log_posterior(pool_feedback(feedback), self.prior))
        propose = self.prior.proposal()
        state = mh.init(samples, log_density, step_size=self.step_size)
        accepted = 0.0
        for _ in range(self.moves):
            state, info = mh.step(generator, state, log_density, propose)
            accepted += float(info.accepted.mean())
        rate = accepted / self.moves if self.moves else None
        # one Robbins-Monro-style nudge per update, outside the moves, keeps them reversible
        step = self.step_size * float(np.exp(rate - 0.3)) if self.moves else self.step_size
        return ParticleBelief(
            samples=state.position, feedback=feedback, prior=self.prior, moves=self.moves,
            step_size=float(np.clip(step, 1e-3, 2.0)), acceptance_rate=rate,
        )  # fmt: skip


def particle_belief(
    d: int | None = None,
    *,
    prior=None,
    n_particles: int = 500,
    moves: int = 10,
    step_size: float = 0.3,
    rng=None,
) -> ParticleBelief:
    """The prior as particles, ready for :meth:`ParticleBelief.update`.

    Args:
        d: Feature dimension (for the default prior, uniform on the unit sphere).
        prior: A prior with ``sample``, ``log_density`` and ``proposal`` (overrides d).
        n_particles: Number of particles n.
        moves: Metropolis-Hastings steps per update.
        step_size: Initial proposal scale.
        rng: Seed or generator for the prior draws.
    """
    if prior is None:
        if d is None:
            raise ValueError("d: give the feature dimension or a prior")
        prior = unit_sphere(d)
    else:
        if d is not None:
            check_positive_int(d, "d")
        prior = _check_prior(prior, getattr(prior, "d", None) if d is None else d)
    step_size = mh.check_step_size(step_size)
    moves = mh.check_count(moves, "moves")
    n_particles = check_size(n_particles, "n_particles", per_unit=prior.d, limit=MAX_ELEMENTS)
    samples = prior.sample(as_rng(rng), n_particles)
    return ParticleBelief(samples, (), prior, moves=moves, step_size=step_size)

"""Sample-based beliefs over reward weights, from any mix of feedback.

``posterior(feedback, prior)`` runs batched Metropolis-Hastings chains (see
:mod:`rewardlearn.inference.mh`) on ``log prior(w) + sum_f f.log_likelihood(w)``: on the
unit sphere under a uniform prior, or in R^d under a Gaussian prior. The step size adapts
towards a target acceptance rate during burn-in only. ``belief.update(more)`` continues
the chains from where they stopped, with the new feedback added, so a belief that grows
one answer at a time needs only a short burn-in per answer.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from rewardlearn._validation import as_rng, check_positive_int
from rewardlearn.feedback.base import Feedback
from rewardlearn.inference import mh

__all__ = ["GaussianPrior", "SampleBelief", "SpherePrior", "gaussian", "posterior", "unit_sphere"]


class SpherePrior(NamedTuple):
    """Uniform prior on the unit sphere in R^d (the scale of a reward is not identifiable)."""

    d: int

    def log_density(self, W: np.ndarray) -> np.ndarray:
        """Constant on the sphere."""
        return np.zeros(len(W))

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` uniform points on the sphere."""
        points = rng.standard_normal((n, self.d))
        return points / np.linalg.norm(points, axis=1, keepdims=True)

    def proposal(self):
        """Gaussian step, then back onto the sphere."""
        return mh.sphere_proposal


class GaussianPrior(NamedTuple):
    """Isotropic Gaussian prior ``N(0, scale^2 I)`` on R^d."""

    d: int
    scale: float = 1.0

    def log_density(self, W: np.ndarray) -> np.ndarray:
        """Up to a constant."""
        return -0.5 * np.sum(W**2, axis=1) / self.scale**2

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` prior draws."""
        return self.scale * rng.standard_normal((n, self.d))

    def proposal(self):
        """Gaussian random walk whose step is measured in units of the prior's scale."""
        scale = self.scale

        def move(rng: np.random.Generator, position: np.ndarray, step_size: np.ndarray):
            return mh.gaussian_proposal(rng, position, scale * step_size)

        return move


def unit_sphere(d: int) -> SpherePrior:
    """The uniform prior on the unit sphere of R^d."""
    return SpherePrior(check_positive_int(d, "d"))


def gaussian(d: int, scale: float = 1.0) -> GaussianPrior:
    """An isotropic Gaussian prior on R^d."""
    if not scale > 0:
        raise ValueError(f"scale: expected a positive prior scale, got {scale}")
    return GaussianPrior(check_positive_int(d, "d"), float(scale))


def _log_posterior(feedback: Sequence[Feedback], prior, d: int, log_beta_prior):
    """Log density of positions ``(n, d [+ K])``: weights, then each source's log beta.

    Every likelihood depends on the rationality and the weights only through ``beta w``, so
    a source with inferred rationality ``beta_k`` is scored at ``(beta_k / beta) w``.
    """

    def log_density(Z: np.ndarray, aux):
        W = Z[:, :d]
        total = prior.log_density(W)
        if Z.shape[1] == d:
            for item in feedback:
                total = total + item.log_likelihood(W)
            return total, aux
        mean, scale = log_beta_prior
        for k, item in enumerate(feedback):
            log_beta = Z[:, d + k]
            total = total - 0.5 * ((log_beta - mean) / scale) ** 2
            total = total + item.log_likelihood(W * (np.exp(log_beta) / item.beta)[:, None])
        return total, aux

    return log_density


def _joint_proposal(weights_proposal, d: int):
    """The prior's move for the weights and a Gaussian step for any log-rationalities."""

    def proposal(rng: np.random.Generator, position: np.ndarray, step_size: np.ndarray):
        moved = weights_proposal(rng, position[:, :d], step_size)
        if position.shape[1] == d:
            return moved
        extra = mh.gaussian_proposal(rng, position[:, d:], step_size)
        return np.concatenate([moved, extra], axis=1)

    return proposal


@dataclass(frozen=True, eq=False)
class SampleBelief:
    """Posterior samples of the reward weights, and how they were drawn.

    Attributes:
        samples: ``(n, d)`` samples pooled over chains.
        chains: ``(n_chains, per_chain, d)`` the same, chain by chain.
        betas: ``(n, K)`` samples of each feedback source's rationality when inferred
            (None when the betas are fixed).
        log_density: ``(n_chains, per_chain)`` unnormalised log posterior of each sample.
        acceptance_rate: Fraction of proposals accepted after burn-in.
        feedback: The feedback the belief conditions on.
        prior: The prior.
        settings: Sampler settings, reused by :meth:`update`.
    """

    samples: np.ndarray
    chains: np.ndarray
    betas: np.ndarray | None
    log_density: np.ndarray
    acceptance_rate: float
    feedback: tuple
    prior: object
    settings: dict = field(repr=False)
    _state: mh.MHState = field(repr=False)

    def mean(self) -> np.ndarray:
        """Posterior mean of the weights ``(d,)``."""
        return self.samples.mean(axis=0)

    def map(self) -> np.ndarray:
        """The sample with the highest posterior density ``(d,)``."""
        index = np.unravel_index(np.argmax(self.log_density), self.log_density.shape)
        return self.chains[index]

    def diagnostics(self) -> dict[str, np.ndarray]:
        """Split R-hat and bulk effective sample size of each weight, computed by arviz.

        Returns:
            ``{"rhat": (d,), "ess": (d,)}``; R-hat near 1 (below about 1.01) means the chains
            agree.
        """
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FutureWarning)
            try:
                import arviz
            except ImportError as error:  # pragma: no cover - depends on the environment
                raise ImportError(
                    "diagnostics need arviz: pip install 'rewardlearn[bayes]'"
                ) from error
            dataset = arviz.convert_to_dataset({"w": self.chains})
            return {
                "rhat": np.asarray(arviz.rhat(dataset)["w"].values),
                "ess": np.asarray(arviz.ess(dataset)["w"].values),
            }

    def update(self, more_feedback, *, burn_in: int | None = None, rng=None) -> SampleBelief:
        """The belief after more feedback, continuing each chain from its last position."""
        more = [more_feedback] if isinstance(more_feedback, Feedback) else list(more_feedback)
        if any(item.n_features != self.prior.d for item in more):
            raise ValueError(f"more_feedback: every item must have {self.prior.d} features")
        settings = dict(self.settings)
        settings["burn_in"] = max(settings["burn_in"] // 5, 1) if burn_in is None else burn_in
        start = self._state.position
        if settings["infer_beta"]:  # new sources start at the prior's median rationality
            fresh = np.full((len(start), len(more)), settings["log_beta_prior"][0])
            start = np.concatenate([start, fresh], axis=1)
        return _sample(
            (*self.feedback, *more), self.prior, settings, as_rng(rng),
            start=start, step_size=self._state.step_size,
        )  # fmt: skip


def posterior(
    feedback,
    prior=None,
    *,
    n_samples: int = 2000,
    n_chains: int = 4,
    burn_in: int = 500,
    thin: int = 1,
    step_size: float = 0.3,
    target_acceptance: float = 0.3,
    infer_beta: bool = False,
    log_beta_prior: tuple[float, float] = (0.0, 1.0),
    rng=None,
) -> SampleBelief:
    """Sample the posterior over reward weights given any mix of feedback.

    Args:
        feedback: A :class:`rewardlearn.feedback.Feedback` or a sequence of them.
        prior: :func:`unit_sphere` (the default, for the feedback's dimension) or
            :func:`gaussian`.
        n_samples: Samples kept, pooled over chains.
        n_chains: Chains run together as one batch.
        burn_in: Steps per chain discarded first (the step size adapts during them).
        thin: Keep every ``thin``-th step.
        step_size: Initial proposal scale.
        target_acceptance: Acceptance rate the step size adapts towards.
        infer_beta: Sample each feedback item's rationality too (one source per item),
            instead of taking the ``beta`` it carries as known.
        log_beta_prior: ``(mean, sd)`` of the Gaussian prior on each log-rationality.
        rng: Seed or ``numpy.random.Generator``.

    Returns:
        A :class:`SampleBelief`.
    """
    items = [feedback] if isinstance(feedback, Feedback) else list(feedback)
    if not items:
        raise ValueError("feedback: expected at least one feedback item")
    dimensions = {item.n_features for item in items}
    if len(dimensions) != 1:
        raise ValueError(f"feedback: items disagree on the number of features {sorted(dimensions)}")
    d = dimensions.pop()
    prior = unit_sphere(d) if prior is None else prior
    if prior.d != d:
        raise ValueError(f"prior: expected dimension {d} to match the feedback, got {prior.d}")
    settings = {
        "n_samples": check_positive_int(n_samples, "n_samples"),
        "n_chains": check_positive_int(n_chains, "n_chains"),
        "burn_in": int(burn_in),
        "thin": check_positive_int(thin, "thin"),
        "target_acceptance": float(target_acceptance),
        "infer_beta": bool(infer_beta),
        "log_beta_prior": (float(log_beta_prior[0]), float(log_beta_prior[1])),
    }
    if not settings["log_beta_prior"][1] > 0:
        raise ValueError(f"log_beta_prior: expected a positive sd, got {log_beta_prior[1]}")
    if settings["burn_in"] < 0:
        raise ValueError(f"burn_in: expected a non-negative integer, got {burn_in}")
    generator = as_rng(rng)
    start = prior.sample(generator, settings["n_chains"])
    if infer_beta:
        log_betas = np.full((settings["n_chains"], len(items)), settings["log_beta_prior"][0])
        start = np.concatenate([start, log_betas], axis=1)
    steps = np.full(settings["n_chains"], float(step_size))
    return _sample(tuple(items), prior, settings, generator, start=start, step_size=steps)


def _sample(feedback, prior, settings, rng, *, start, step_size) -> SampleBelief:
    d = prior.d
    log_density = _log_posterior(feedback, prior, d, settings["log_beta_prior"])
    propose = _joint_proposal(prior.proposal(), d)
    state = mh.init(start, log_density)._replace(step_size=np.asarray(step_size, dtype=float))
    for iteration in range(settings["burn_in"]):
        state, info = mh.step(rng, state, log_density, propose)
        state = mh.adapt_step_size(state, info, iteration, target=settings["target_acceptance"])
    n_chains, width = state.position.shape
    per_chain = -(-settings["n_samples"] // n_chains)
    chains = np.empty((n_chains, per_chain, width))
    densities = np.empty((n_chains, per_chain))
    accepted = 0
    for kept in range(per_chain):
        for _ in range(settings["thin"]):
            state, info = mh.step(rng, state, log_density, propose)
            accepted += int(info.accepted.sum())
        chains[:, kept] = state.position
        densities[:, kept] = state.log_density
    pooled = chains.reshape(-1, width)[: settings["n_samples"]]
    return SampleBelief(
        samples=pooled[:, :d],
        chains=chains[..., :d],
        betas=np.exp(pooled[:, d:]) if settings["infer_beta"] else None,
        log_density=densities,
        acceptance_rate=accepted / (per_chain * settings["thin"] * n_chains),
        feedback=tuple(feedback),
        prior=prior,
        settings=settings,
        _state=state,
    )

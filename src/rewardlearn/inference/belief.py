"""Sample-based beliefs over reward weights, from any mix of feedback.

``posterior(feedback, prior)`` runs batched Metropolis-Hastings chains (see
:mod:`rewardlearn.inference.mh`, driven by :func:`rewardlearn.inference.driver.sample`) on
``log prior(w) + sum_f f.log_likelihood(w)`` (:func:`log_posterior`): on the unit sphere
under a uniform prior, or in R^d under a Gaussian prior. The step size adapts towards a
target acceptance rate during burn-in only. ``belief.update(more)`` continues
the chains from where they stopped, with the new feedback added, so a belief that grows
one answer at a time needs only a short burn-in per answer.

With ``infer_beta=True`` each feedback item is a source with its own rationality, moved by
its own adapted step in a Metropolis-within-Gibbs sweep (:class:`mh.RationalityGibbs`).
Every chain starts at its own prior draw, log-rationalities included, so chains that have
not found the same mode disagree, and R-hat (:meth:`SampleBelief.diagnostics`) shows it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rewardlearn._validation import as_rng, check_positive_int, check_size
from rewardlearn.inference import mh
from rewardlearn.inference.driver import Kernel, check_progress, sample
from rewardlearn.inference.target import (  # noqa: F401 - re-exported where they used to live
    MAX_ELEMENTS,
    GaussianPrior,
    SpherePrior,
    _check_prior,
    _feedback_items,
    feedback_and_prior,
    gaussian,
    log_posterior,
    unit_sphere,
)

__all__ = ["GaussianPrior", "SampleBelief", "SpherePrior", "gaussian", "posterior", "unit_sphere"]


def _log_beta_prior(value) -> tuple[float, float]:
    try:
        mean, sd = value
    except (TypeError, ValueError):
        raise ValueError(f"log_beta_prior: expected a pair (mean, sd), got {value!r}") from None
    mean = mh.check_real(mean, "log_beta_prior", "mean")
    if abs(mean) > mh.LOG_BETA_BOUND:
        raise ValueError(f"log_beta_prior: expected a mean within +-{mh.LOG_BETA_BOUND:g}")
    return mean, mh.check_real(sd, "log_beta_prior", "sd", positive=True)


@dataclass(frozen=True, eq=False)
class SampleBelief:
    """Posterior samples of the reward weights, and how they were drawn.

    Attributes:
        samples: ``(n, d)`` samples pooled over chains.
        chains: ``(n_chains, per_chain, d)`` the same, chain by chain.
        betas: ``(n, K)`` samples of each feedback source's rationality when inferred
            (None when the betas are fixed).
        log_density: ``(n_chains, per_chain)`` unnormalised log posterior of each sample.
        acceptance_rate: Fraction of weight proposals accepted after burn-in.
        feedback: The feedback the belief conditions on.
        prior: The prior.
        settings: Sampler settings, reused by :meth:`update`.
        beta_chains: ``(n_chains, per_chain, K)`` the rationalities chain by chain (None
            when fixed).
    """

    samples: np.ndarray
    chains: np.ndarray
    betas: np.ndarray | None
    log_density: np.ndarray
    acceptance_rate: float
    feedback: tuple
    prior: object
    settings: dict = field(repr=False)
    _state: mh.GibbsState = field(repr=False)
    beta_chains: np.ndarray | None = field(default=None, repr=False)

    @property
    def n_features(self) -> int:
        """Feature dimension d."""
        return self.samples.shape[1]

    def mean(self) -> np.ndarray:
        """Posterior mean of the weights ``(d,)``."""
        return self.samples.mean(axis=0)

    def map(self) -> np.ndarray:
        """The sample with the highest posterior density ``(d,)``."""
        index = np.unravel_index(np.argmax(self.log_density), self.log_density.shape)
        return self.chains[index]

    def interval(self, level: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
        """Equal-tailed credible interval of each weight: ``(low (d,), high (d,))``."""
        level = mh.check_real(level, "level", "probability in (0, 1)")
        if not 0.0 < level < 1.0:
            raise ValueError(f"level: expected a probability in (0, 1), got {level}")
        tail = (1.0 - level) / 2.0
        low, high = np.quantile(self.samples, [tail, 1.0 - tail], axis=0)
        return low, high

    def diagnostics(self) -> dict[str, np.ndarray]:
        """Rank-normalised split R-hat and bulk effective sample size, computed by arviz.

        The R-hat is that of Vehtari, Gelman, Simpson, Carpenter & Buerkner (2021).

        Returns:
            ``{"rhat": (d,), "ess": (d,)}`` for the weights, and ``"beta_rhat"`` and
            ``"beta_ess"`` ``(K,)`` for inferred rationalities; R-hat near 1 (below about
            1.01) means the chains agree.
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
            draws = {"w": self.chains}
            if self.beta_chains is not None:
                draws["beta"] = self.beta_chains
            dataset = arviz.convert_to_dataset(draws)
            rhat, ess = arviz.rhat(dataset), arviz.ess(dataset)
        result = {"rhat": np.asarray(rhat["w"].values), "ess": np.asarray(ess["w"].values)}
        if self.beta_chains is not None:
            result["beta_rhat"] = np.asarray(rhat["beta"].values)
            result["beta_ess"] = np.asarray(ess["beta"].values)
        return result

    def update(self, more_feedback, *, burn_in: int | None = None, rng=None) -> SampleBelief:
        """The belief after more feedback, continuing each chain from its last position.

        Args:
            more_feedback: A Feedback or a sequence of them (each a new source when the
                rationalities are inferred; new sources start from prior draws).
            burn_in: Steps discarded first (default: a fifth of the original burn-in, at
                least 1); 0 is allowed.
            rng: Seed or ``numpy.random.Generator``.
        """
        more = _feedback_items(more_feedback, "more_feedback")
        if any(item.n_features != self.prior.d for item in more):
            raise ValueError(f"more_feedback: every item must have {self.prior.d} features")
        settings = dict(self.settings)
        if burn_in is None:
            settings["burn_in"] = max(settings["burn_in"] // 5, 1)
        else:
            settings["burn_in"] = mh.check_count(burn_in, "burn_in")
        generator = as_rng(rng)
        if not more:  # nothing new to condition on: the same posterior
            return self
        chains = self._state
        if settings["infer_beta"] and more:
            n = len(chains.position)
            fresh = _draw_log_betas(generator, settings["log_beta_prior"], n, len(more))
            steps = np.full((n, len(more)), settings["step_size"] * settings["log_beta_prior"][1])
            chains = chains._replace(
                position=np.concatenate([chains.position, fresh], axis=1),
                beta_step=np.concatenate([chains.beta_step, steps], axis=1),
            )
        return _sample((*self.feedback, *more), self.prior, settings, generator, chains)


def _draw_log_betas(rng, log_beta_prior, n: int, k: int) -> np.ndarray:
    mean, sd = log_beta_prior
    draws = mean + sd * rng.standard_normal((n, k))
    return np.clip(draws, -mh.LOG_BETA_BOUND, mh.LOG_BETA_BOUND)


def posterior(
    feedback,
    prior=None,
    *,
    n_samples: int = 2000,
    n_chains: int = 4,
    burn_in: int = 500,
    thin: int = 4,
    step_size: float = 0.3,
    target_acceptance: float = 0.3,
    infer_beta: bool = False,
    log_beta_prior: tuple[float, float] = (0.0, 2.0),
    rng=None,
    progress=None,
) -> SampleBelief:
    """Sample the posterior over reward weights given any mix of feedback.

    Args:
        feedback: A :class:`rewardlearn.feedback.Feedback` or a sequence of them.
        prior: :func:`unit_sphere` (the default, for the feedback's dimension) or
            :func:`gaussian`.
        n_samples: Samples kept, pooled over chains.
        n_chains: Chains run together as one batch.
        burn_in: Steps per chain discarded first (the step sizes adapt during them); 0 is
            allowed.
        thin: Keep every ``thin``-th step. Random-walk draws are correlated: 2,000 kept
            from every step hold an effective sample size of about 250, which leaves R-hat
            some 0.02 above 1 by chance; every 4th brings it under 1.01 (Vehtari et al. 2021).
        step_size: Initial proposal scale (of the log-rationalities too, in units of the
            sd of their prior).
        target_acceptance: Acceptance rate in (0, 1) the step sizes adapt towards.
        infer_beta: Sample each feedback item's rationality too (one source per item: a
            batch such as one ``Comparison`` of many rows has one rationality), instead of
            taking the ``beta`` it carries as known.
        log_beta_prior: ``(mean, sd)`` of the Gaussian prior on each log-rationality. The
            default ``(0, 2)`` puts 95% of the mass on beta in [1/50, 50]: the scale of
            beta is that of the features (``beta w . Phi`` with ``|w| = 1`` on the
            sphere), which differs by orders of magnitude between per-step and
            whole-trajectory features.
        rng: Seed or ``numpy.random.Generator``.
        progress: None, or ``progress(done, total)`` called after every step of the
            chains (``total = burn_in + ceil(n_samples / n_chains) * thin``), for a progress
            bar; it does not change the draws.

    Returns:
        A :class:`SampleBelief`.

    Raises:
        TypeError: If ``feedback`` holds something that is not a Feedback, ``prior`` is
            not a prior, or a number is given as a string or bool.
        ValueError: If a setting is out of range or the dimensions disagree.
    """
    items, prior = feedback_and_prior(feedback, prior)
    check_progress(progress)
    d = prior.d
    if not isinstance(infer_beta, (bool, np.bool_)):
        raise TypeError(f"infer_beta: expected True or False, got {infer_beta!r}")
    settings = {
        "n_samples": check_size(n_samples, "n_samples", per_unit=d, limit=MAX_ELEMENTS),
        "n_chains": check_size(n_chains, "n_chains", per_unit=d, limit=MAX_ELEMENTS),
        "burn_in": mh.check_count(burn_in, "burn_in"),
        "thin": check_positive_int(thin, "thin"),
        "step_size": mh.check_step_size(step_size),
        "target_acceptance": mh.check_target(target_acceptance, "target_acceptance"),
        "infer_beta": bool(infer_beta),
        "log_beta_prior": _log_beta_prior(log_beta_prior),
    }
    generator = as_rng(rng)
    n = settings["n_chains"]
    start = prior.sample(generator, n)
    steps = np.full(n, settings["step_size"])
    chains = mh.GibbsState(start, steps)
    if settings["infer_beta"]:
        log_betas = _draw_log_betas(generator, settings["log_beta_prior"], n, len(items))
        beta_step = settings["step_size"] * settings["log_beta_prior"][1]
        position = np.concatenate([start, log_betas], axis=1)
        chains = mh.GibbsState(position, steps, np.full(log_betas.shape, beta_step),
                               np.full(n, beta_step))  # fmt: skip
    return _sample(tuple(items), prior, settings, generator, chains, progress)


def _gibbs_kernel() -> Kernel:
    """:class:`mh.RationalityGibbs` sweeps as a driver kernel; its state is the sampler."""

    def step(rng, sampler: mh.RationalityGibbs, iteration):
        return sampler, sampler.sweep(rng, iteration)

    return Kernel(step, lambda sampler: (sampler.state().position, sampler.log_density()))


def _sample(feedback, prior, settings, rng, chains: mh.GibbsState, progress=None) -> SampleBelief:
    inferred = settings["infer_beta"]
    sampler = mh.RationalityGibbs(
        feedback, prior, chains, target=settings["target_acceptance"],
        log_beta_prior=settings["log_beta_prior"] if inferred else None,
        ridge=isinstance(prior, GaussianPrior),
    )  # fmt: skip
    n_keep = -(-settings["n_samples"] // len(chains.position))
    run = sample(_gibbs_kernel(), sampler, burn_in=settings["burn_in"], n_keep=n_keep,
                 thin=settings["thin"], rng=rng, progress=progress)  # fmt: skip
    draws, d = run.positions, prior.d
    pooled = draws.reshape(-1, draws.shape[2])[: settings["n_samples"]]
    return SampleBelief(
        samples=pooled[:, :d],
        chains=draws[..., :d],
        betas=np.exp(pooled[:, d:]) if inferred else None,
        log_density=run.log_density,
        acceptance_rate=run.acceptance_rate,
        feedback=tuple(feedback),
        prior=prior,
        settings=settings,
        _state=sampler.state(),
        beta_chains=np.exp(draws[..., d:]) if inferred else None,
    )

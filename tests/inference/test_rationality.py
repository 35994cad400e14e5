"""Inferred rationality: planted betas recovered, chains that mix and R-hat that can tell."""

import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn.feedback import Comparison
from rewardlearn.humans import BoltzmannTeacher
from rewardlearn.inference import gaussian, posterior


def planted(beta, n, d=3, seed=0):
    """Random pairs of standard normal features, one batch answered at rationality beta."""
    rng = np.random.default_rng(seed)
    w = rng.normal(size=d)
    w /= np.linalg.norm(w)
    query = Comparison(rng.normal(size=(n, 2, d)))
    return w, BoltzmannTeacher(w, beta=beta, rng=seed + 1).answer(query)


@pytest.mark.parametrize(("beta", "n"), [(100.0, 10_000), (0.5, 5000)])
def test_planted_rationality_is_found_from_the_default_settings(beta, n):
    # at beta 100 the posterior mode is 4.6 log units above the prior median, and the
    # weights are pinned down to about a thousandth of a radian
    w, answers = planted(beta, n)
    belief = posterior(answers, infer_beta=True, rng=0)
    assert abs(np.log(np.median(belief.betas)) - np.log(beta)) < 0.2
    assert rl.metrics.alignment(belief.mean(), w) > 0.99
    diagnostics = belief.diagnostics()
    assert diagnostics["beta_rhat"].shape == (1,)
    assert np.all(diagnostics["rhat"] < 1.01) and np.all(diagnostics["beta_rhat"] < 1.01)
    assert np.all(diagnostics["ess"] > 400) and np.all(diagnostics["beta_ess"] > 400)
    # every chain got there, not only the pooled samples
    per_chain = np.median(belief.beta_chains[..., 0], axis=1)
    assert np.all(np.abs(np.log(per_chain / beta)) < 0.3)


@pytest.mark.parametrize(("beta", "n"), [(100.0, 3000), (0.5, 2000)])
def test_planted_rationality_is_covered_by_the_extreme_quantiles(beta, n):
    # More thinning than the default: an effective sample size above 1,000, so that the
    # extreme quantiles below are estimated well enough to test coverage.
    w, answers = planted(beta, n, seed=1)
    belief = posterior(answers, infer_beta=True, thin=8, rng=1)
    log_beta = np.log(belief.betas[:, 0])
    low, high = np.quantile(log_beta, [0.0005, 0.9995])
    assert low < np.log(beta) < high
    assert abs(np.median(log_beta) - np.log(beta)) < 0.5
    assert rl.metrics.alignment(belief.mean(), w) > 0.99
    diagnostics = belief.diagnostics()
    assert np.all(diagnostics["rhat"] < 1.01), diagnostics
    assert np.all(diagnostics["beta_rhat"] < 1.01), diagnostics
    assert np.all(diagnostics["ess"] > 1000) and np.all(diagnostics["beta_ess"] > 1000)


def test_chains_start_apart_so_rhat_sees_chains_that_did_not_move():
    _, answers = planted(2.0, 200)
    belief = posterior(answers, infer_beta=True, burn_in=0, step_size=1e-4, n_samples=400,
                       rng=0)  # fmt: skip
    first = np.log(belief.beta_chains[:, 0, 0])
    assert np.ptp(first) > 0.5  # each chain drew its own log beta from the prior
    assert belief.diagnostics()["beta_rhat"][0] > 1.5


def test_joint_posterior_matches_quadrature_on_the_circle():
    # d = 2: weights (cos t, sin t) under the uniform prior, and log beta under N(0, 2^2)
    rng = np.random.default_rng(3)
    answers = BoltzmannTeacher([0.6, 0.8], beta=3.0, rng=4).answer(
        Comparison(rng.normal(size=(25, 2, 2)))
    )
    angles = np.linspace(-np.pi, np.pi, 720, endpoint=False)
    log_betas = np.linspace(-6.0, 6.0, 601)
    t, b = np.meshgrid(angles, log_betas, indexing="ij")
    V = np.exp(b.ravel())[:, None] * np.stack([np.cos(t.ravel()), np.sin(t.ravel())], axis=1)
    log_density = answers.log_likelihood(V).reshape(t.shape) - 0.5 * (b / 2.0) ** 2
    density = np.exp(log_density - log_density.max())
    marginal = density.sum(axis=0)
    cdf = np.cumsum(marginal) / marginal.sum()
    belief = posterior(answers, infer_beta=True, n_samples=16_000, n_chains=8, thin=2, rng=5)
    sampled = np.sort(np.log(belief.betas[:, 0]))
    empirical = np.arange(1, len(sampled) + 1) / len(sampled)
    assert np.max(np.abs(empirical - np.interp(sampled, log_betas, cdf))) < 0.03
    weights = np.stack([np.cos(t), np.sin(t)], axis=-1)
    expected = (density[..., None] * weights).sum(axis=(0, 1)) / density.sum()
    np.testing.assert_allclose(belief.mean(), expected, atol=0.03)


def test_a_gaussian_prior_mixes_along_the_unidentified_scale():
    # only beta * w is identified; the ridge move carries the chains along beta w = const
    w, answers = planted(3.0, 3000, seed=2)
    belief = posterior(answers, gaussian(3), infer_beta=True, rng=2)
    product = belief.samples * belief.betas
    assert np.median(np.linalg.norm(product, axis=1)) == pytest.approx(3.0, rel=0.15)
    assert rl.metrics.alignment(product.mean(axis=0), w) > 0.99
    diagnostics = belief.diagnostics()
    assert np.all(diagnostics["rhat"] < 1.05) and np.all(diagnostics["beta_rhat"] < 1.05)


def test_update_adds_a_source_whose_rationality_is_inferred():
    w, careful = planted(20.0, 2000, seed=4)
    rng = np.random.default_rng(9)
    noisy = BoltzmannTeacher(w, beta=0.5, rng=5).answer(Comparison(rng.normal(size=(3000, 2, 3))))
    belief = posterior(careful, infer_beta=True, rng=0).update(noisy, burn_in=500, rng=1)
    assert belief.betas.shape == (2000, 2)
    medians = np.median(belief.betas, axis=0)
    np.testing.assert_allclose(np.log(medians), np.log([20.0, 0.5]), atol=0.25)
    assert belief.diagnostics()["beta_rhat"].shape == (2,)

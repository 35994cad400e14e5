import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn.feedback import Comparison
from rewardlearn.humans import BoltzmannTeacher
from rewardlearn.inference import gaussian, laplace, map_estimate, posterior, unit_sphere


def answers(seed, n, d):
    rng = np.random.default_rng(seed)
    w = rng.normal(size=d)
    w /= np.linalg.norm(w)
    query = Comparison(rng.normal(size=(n, 2, d)))
    return w, BoltzmannTeacher(w, beta=1.0, rng=seed).answer(query)


def test_map_by_gradient_is_the_posterior_mode():
    _, feedback = answers(0, 40, 2)
    prior = gaussian(2)
    grid = np.linspace(-3, 3, 601)
    X, Y = np.meshgrid(grid, grid, indexing="ij")
    points = np.stack([X.ravel(), Y.ravel()], axis=1)
    density = feedback.log_likelihood(points) + prior.log_density(points)
    mode = map_estimate(feedback, prior)
    assert mode.converged
    np.testing.assert_allclose(mode.weights, points[np.argmax(density)], atol=0.011)
    assert mode.log_posterior >= density.max() - 1e-9


def test_map_on_the_sphere():
    w, feedback = answers(1, 300, 4)
    mode = map_estimate(feedback, unit_sphere(4))
    assert np.linalg.norm(mode.weights) == pytest.approx(1.0)
    assert rl.metrics.alignment(mode.weights, w) > 0.9


def test_laplace_matches_the_sampled_posterior():
    _, feedback = answers(2, 400, 2)
    approximation = laplace(feedback, gaussian(2, 3.0))
    belief = posterior(feedback, gaussian(2, 3.0), n_samples=20000, n_chains=8, rng=0)
    np.testing.assert_allclose(approximation.mean, belief.mean(), atol=0.05)
    np.testing.assert_allclose(
        approximation.covariance, np.cov(belief.samples.T), rtol=0.2, atol=2e-3
    )
    with pytest.raises(ValueError, match="needs a Gaussian prior"):
        laplace(feedback, unit_sphere(2))


def test_the_mode_maximises_the_shared_log_posterior():
    _, feedback = answers(4, 30, 3)
    for prior in (unit_sphere(3), gaussian(3, 0.5)):
        mode = map_estimate([feedback, feedback], prior)
        value = rl.inference.log_posterior([feedback, feedback], prior)
        assert mode.log_posterior == pytest.approx(value(mode.weights[None])[0], rel=1e-12)
        draws = prior.sample(np.random.default_rng(0), 200)
        assert mode.log_posterior >= value(draws).max()
    with pytest.raises(ValueError, match="disagree on the number of features"):
        map_estimate([feedback, answers(0, 5, 2)[1]])

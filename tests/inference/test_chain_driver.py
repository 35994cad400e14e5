import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn.feedback import Comparison
from rewardlearn.humans import BoltzmannTeacher
from rewardlearn.inference import driver, gaussian, log_posterior, mh, run_chains, unit_sphere


def standard_normal(W, aux):
    return -0.5 * np.sum(W**2, axis=1), aux


def test_chains_recover_a_standard_normal():
    start = np.zeros((8, 2))
    chains = run_chains(
        standard_normal, mh.gaussian_proposal, start, burn_in=500, n_keep=3000, thin=2,
        step_size=0.5, target_acceptance=0.4, rng=np.random.default_rng(0),
    )  # fmt: skip
    assert chains.positions.shape == (8, 3000, 2)
    assert chains.log_density.shape == (8, 3000)
    draws = chains.positions.reshape(-1, 2)
    np.testing.assert_allclose(draws.mean(axis=0), 0.0, atol=0.05)
    np.testing.assert_allclose(draws.std(axis=0), 1.0, atol=0.05)
    np.testing.assert_allclose(chains.log_density, -0.5 * np.sum(chains.positions**2, axis=2))
    # the step sizes adapted towards the target, and the acceptance followed
    assert not np.allclose(chains.step_size, 0.5)
    assert 0.3 < chains.acceptance_rate < 0.5


def test_the_loop_is_init_then_steps_with_adaptation_during_burn_in_only():
    rng, start = np.random.default_rng(3), np.random.default_rng(4).normal(size=(3, 2))
    chains = run_chains(standard_normal, mh.gaussian_proposal, start, burn_in=5, n_keep=4,
                        thin=2, step_size=0.3, target_acceptance=0.4, rng=rng)  # fmt: skip
    rng = np.random.default_rng(3)
    state = mh.init(start, standard_normal, step_size=0.3)
    for iteration in range(5):
        state, info = mh.step(rng, state, standard_normal, mh.gaussian_proposal)
        state = mh.adapt_step_size(state, info, iteration, target=0.4)
    accepted, kept = 0, []
    for _ in range(4):
        for _ in range(2):
            state, info = mh.step(rng, state, standard_normal, mh.gaussian_proposal)
            accepted += info.accepted.sum()
        kept.append(state.position)
    np.testing.assert_array_equal(chains.positions, np.stack(kept, axis=1))
    np.testing.assert_array_equal(chains.step_size, state.step_size)
    assert chains.acceptance_rate == accepted / (4 * 2 * 3)


def test_without_a_target_the_step_sizes_stay_fixed():
    chains = run_chains(
        standard_normal, mh.box_coordinate_proposal(), np.zeros((2, 3)), burn_in=20,
        n_keep=5, step_size=0.1, rng=np.random.default_rng(0),
    )  # fmt: skip
    np.testing.assert_array_equal(chains.step_size, 0.1)


def test_auxiliary_data_follows_the_accepted_positions():
    def density(W, aux):
        return -np.sum(W**2, axis=1), W.sum(axis=1)

    chains = run_chains(density, mh.gaussian_proposal, np.ones((4, 2)), burn_in=3, n_keep=6,
                        rng=np.random.default_rng(1))  # fmt: skip
    np.testing.assert_allclose(chains.state.aux, chains.state.position.sum(axis=1))


def test_log_posterior_is_the_prior_plus_every_likelihood():
    rng = np.random.default_rng(0)
    first = rng.normal(size=(20, 3))
    answers = BoltzmannTeacher([0.6, -0.8, 0.0], rng=0).answer(
        Comparison(np.stack([first, first - rng.normal(size=(20, 3))], axis=1))
    )
    W = rng.normal(size=(5, 3))
    prior = gaussian(3, 2.0)
    value = log_posterior([answers, answers], prior)
    expected = prior.log_density(W) + 2 * answers.log_likelihood(W)
    np.testing.assert_allclose(value(W), expected)
    np.testing.assert_allclose(log_posterior(answers)(W), answers.log_likelihood(W))
    wrapped = driver.stateless(value)
    out, aux = wrapped(W, "kept")
    np.testing.assert_allclose(out, expected)
    assert aux == "kept"
    assert rl.inference.log_posterior is log_posterior


def test_bad_input():
    with pytest.raises(ValueError, match="n_keep: expected a positive integer"):
        run_chains(standard_normal, mh.gaussian_proposal, np.zeros((1, 1)), burn_in=0,
                   n_keep=0, rng=np.random.default_rng(0))  # fmt: skip
    with pytest.raises(TypeError, match="burn_in: expected a non-negative integer"):
        run_chains(standard_normal, mh.gaussian_proposal, np.zeros((1, 1)), burn_in=1.5,
                   n_keep=1, rng=np.random.default_rng(0))  # fmt: skip
    with pytest.raises(ValueError, match="target_acceptance: expected an acceptance rate"):
        run_chains(standard_normal, mh.gaussian_proposal, np.zeros((1, 1)), burn_in=1,
                   n_keep=1, target_acceptance=1.0, rng=np.random.default_rng(0))  # fmt: skip
    with pytest.raises(TypeError, match="proposal: expected a callable"):
        driver.mh_kernel(standard_normal, "sphere")
    with pytest.raises(TypeError, match="log_density: expected a callable"):
        driver.stateless(3)
    with pytest.raises(ValueError, match="at least one feedback item"):
        log_posterior([])
    with pytest.raises(ValueError, match="prior: expected dimension 2"):
        log_posterior(Comparison(np.zeros((1, 2, 2))), unit_sphere(3))

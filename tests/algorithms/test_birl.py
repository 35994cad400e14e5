import numpy as np
import pytest
from worlds import expert_world

import rewardlearn as rl
from rewardlearn.algorithms import BayesianIRL
from rewardlearn.feedback import boltzmann_log_likelihood
from rewardlearn.feedback.demonstrations import action_counts


def test_likelihood_is_the_log_probability_of_the_demonstrated_actions():
    mdp, reward, demos = expert_world(0)
    Q = rl.planning.value_iteration(mdp, reward).Q
    policy = rl.planning.softmax_policy(Q, 10.0)
    expected = sum(np.log(policy[d.states, d.actions]).sum() for d in demos)
    value = boltzmann_log_likelihood(Q[None], action_counts(mdp, demos), 10.0)
    assert value[0] == pytest.approx(expected, rel=1e-10)


def test_greedy_policy_of_the_posterior_mean_is_near_optimal():
    scores = []
    for seed in range(5):
        mdp, reward, demos = expert_world(seed)
        birl = BayesianIRL(n_samples=1000, burn_in=300, random_state=seed).fit(mdp, demos)
        scores.append(rl.metrics.nevd(mdp, birl.policy_, reward))
        assert birl.samples_.shape == (1000, 8)
        np.testing.assert_allclose(np.linalg.norm(birl.samples_, axis=1), 1.0)
        assert 0.15 < birl.acceptance_rate_ < 0.7
    assert np.mean(scores) <= 0.05


def test_posterior_mean_aligns_with_the_planted_weights():
    alignments = []
    for seed in range(5):
        mdp, _, demos = expert_world(seed, n_demos=100)
        birl = BayesianIRL(n_samples=1000, burn_in=300, random_state=seed).fit(mdp, demos)
        alignments.append(rl.metrics.alignment(birl.mean_weights_, mdp.true_weights))
        # the MAP sample is the highest-density sample
        assert birl.log_posterior_.max() == pytest.approx(
            boltzmann_log_likelihood(
                rl.planning.value_iteration(mdp, mdp.reward(birl.map_weights_), tol=1e-6).Q[None],
                action_counts(mdp, demos), 10.0,
            )[0], rel=1e-6,
        )  # fmt: skip
    assert np.mean(alignments) >= 0.9


def two_state_problem():
    P = np.zeros((2, 2, 2))
    P[:, 0, :] = np.eye(2)  # stay
    P[:, 1, :] = np.eye(2)[::-1]  # switch
    mdp = rl.envs.TabularMDP(P, np.eye(2), gamma=0.9, initial=0)
    demos = [rl.data.Trajectory([0, 1, 1], [1, 0, 0]), rl.data.Trajectory([1, 1], [0, 1])]
    return mdp, demos


def test_chain_matches_the_posterior_by_quadrature():
    mdp, demos = two_state_problem()
    beta = 1.0
    angles = np.linspace(-np.pi, np.pi, 4001)[:-1]
    W = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    Q = rl.planning.value_iteration(mdp, mdp.reward(W), tol=1e-10).Q
    log_density = boltzmann_log_likelihood(Q, action_counts(mdp, demos), beta)
    density = np.exp(log_density - log_density.max())
    cdf = np.cumsum(density) / density.sum()

    birl = BayesianIRL(
        beta=beta, n_samples=20000, burn_in=1000, thin=2, n_chains=8, random_state=0
    ).fit(mdp, demos)
    sampled = np.sort(np.arctan2(birl.samples_[:, 1], birl.samples_[:, 0]))
    empirical = np.arange(1, len(sampled) + 1) / len(sampled)
    ks = np.max(np.abs(empirical - np.interp(sampled, angles, cdf)))
    assert ks < 0.03
    expected_mean = (density / density.sum()) @ W
    np.testing.assert_allclose(birl.samples_.mean(axis=0), expected_mean, atol=0.03)


def test_log_space_keeps_large_beta_and_many_demonstrations_finite():
    mdp, reward, demos = expert_world(1, n_demos=300)
    birl = BayesianIRL(beta=100.0, n_samples=200, burn_in=100, random_state=0).fit(mdp, demos)
    assert np.all(np.isfinite(birl.log_posterior_))
    assert rl.metrics.nevd(mdp, birl.policy_, reward) < 0.05


def test_policy_walk():
    mdp, reward, demos = expert_world(2)
    birl = BayesianIRL(
        proposal="policy_walk", step_size=0.05, n_samples=1000, burn_in=300, random_state=0
    ).fit(mdp, demos)
    assert np.all(np.abs(birl.samples_) <= 1.0)
    assert rl.metrics.nevd(mdp, birl.policy_, reward) < 0.05


def test_bad_input():
    mdp, _, demos = expert_world(0)
    with pytest.raises(ValueError, match="beta: expected a positive number"):
        BayesianIRL(beta=0).fit(mdp, demos)
    with pytest.raises(ValueError, match="proposal: expected one of"):
        BayesianIRL(proposal="hmc").fit(mdp, demos)
    with pytest.raises(ValueError, match="at least one trajectory"):
        BayesianIRL().fit(mdp, [])
    with pytest.raises(ValueError, match="BayesianIRL works on discounted infinite-horizon"):
        BayesianIRL().fit(mdp.replace(horizon=30), demos)
    with pytest.raises(ValueError, match="action index outside"):
        BayesianIRL().fit(mdp, [rl.data.Trajectory([0], [9])])


def test_as_many_chains_as_states_and_actions():
    # a batch (n, S) with n = S = A must not be read as one state-action reward
    mdp = rl.envs.random_mdp(3, 3, 2, branching=2, rng=0)
    birl = BayesianIRL(n_chains=3, n_samples=30, burn_in=10, random_state=0)
    birl.fit(mdp, [rl.data.Trajectory([0, 1, 2], [0, 1, 2])])
    assert birl.samples_.shape == (30, 2)


def test_samples_the_posterior_of_state_action_demonstrations():
    mdp, _, demos = expert_world(3)
    birl = BayesianIRL(n_samples=40, burn_in=20, random_state=0).fit(mdp, demos)
    assert isinstance(birl.feedback_, rl.feedback.StateActionDemonstration)
    assert birl.feedback_.beta == birl.beta
    # the warm-started chains carry the log posterior that the inference layer builds
    value = rl.inference.log_posterior(birl.feedback_, rl.inference.unit_sphere(8))
    np.testing.assert_allclose(
        birl.log_posterior_.ravel(), value(birl.chains_.reshape(-1, 8)), rtol=1e-4
    )
    tabular = BayesianIRL(reward="tabular", n_samples=8, burn_in=2, random_state=0)
    assert tabular.fit(mdp, demos).feedback_.n_features == mdp.n_states


def test_fit_reports_progress_without_changing_the_draws():
    mdp = rl.envs.feature_gridworld(4, 3, gamma=0.9, rng=0)
    expert = rl.planning.boltzmann_policy(mdp, mdp.reward(mdp.true_weights), beta=10)
    demos = rl.data.rollouts(mdp, expert, 3, 6, rng=1)
    settings = {"n_samples": 20, "n_chains": 2, "burn_in": 4, "thin": 1, "random_state": 0}
    steps = []
    counted = BayesianIRL(**settings).fit(mdp, demos, progress=lambda *s: steps.append(s))
    assert steps == [(i + 1, 14) for i in range(14)]
    plain = BayesianIRL(**settings).fit(mdp, demos)
    np.testing.assert_array_equal(counted.samples_, plain.samples_)
    with pytest.raises(TypeError, match="progress"):
        BayesianIRL(**settings).fit(mdp, demos, progress=3)

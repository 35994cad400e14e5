import numpy as np
import pytest
from scipy.special import logsumexp
from worlds import expert_world

import rewardlearn as rl
from rewardlearn.algorithms import SampleMaxEntIRL
from rewardlearn.algorithms.sample_maxent import _Batch


def test_importance_weights_recover_the_maxent_trajectory_distribution():
    # deterministic dynamics, gamma = 1: p(tau) ∝ rho_0(s_0) exp(R(tau)) is the law of the
    # soft-optimal policy started from rho_0 tilted by the partition function exp(V_0(s_0))
    mdp = rl.envs.feature_gridworld(4, 3, gamma=1.0, horizon=6, rng=0)
    w = 0.8 * mdp.true_weights
    uniform = np.full((16, 5), 0.2)
    samples = rl.data.rollouts(mdp, uniform, 40_000, rng=0)
    batch = _Batch(samples, lambda s, a: mdp.features[s], 1.0)
    log_weights = batch.features @ w - batch.log_probability(np.zeros((1, 16, 5)))[0]
    weights = np.exp(log_weights - logsumexp(log_weights))
    estimate = weights @ batch.features
    soft = rl.planning.soft_value_iteration(mdp, mdp.reward(w))
    tilted = mdp.initial * np.exp(soft.V[0] - soft.V[0].max())
    exact = rl.planning.feature_expectations(mdp, soft.policy, initial=tilted / tilted.sum())
    np.testing.assert_allclose(estimate, exact, atol=0.03 * np.abs(exact).max())


def test_learns_a_near_optimal_reward_from_samples_alone():
    scores = []
    for seed in range(5):
        mdp, reward, demos = expert_world(seed)
        env = rl.envs.TabularEnv(mdp, horizon=30)  # the learner sees only reset and step

        def features(states, actions, mdp=mdp):
            return mdp.features[states]

        learner = SampleMaxEntIRL(features, discount=0.95, n_iter=30, random_state=seed)
        learner.fit(env, demos)
        policy = rl.planning.value_iteration(mdp, mdp.reward(learner.weights_)).policy
        scores.append(rl.metrics.nevd(mdp, policy, reward))
        np.testing.assert_allclose(learner.policy_.sum(axis=1), 1.0)
        states = np.arange(64)
        np.testing.assert_allclose(learner.reward(states, states * 0), mdp.reward(learner.weights_))
    assert np.mean(scores) <= 0.1


def test_bad_input():
    import gymnasium as gym

    mdp = rl.envs.feature_gridworld(3, 2, rng=0)
    demos = [rl.data.Trajectory([0, 1], [3, 3])]
    with pytest.raises(ValueError, match="needs Discrete observation and action spaces"):
        SampleMaxEntIRL(lambda s, a: mdp.features[s]).fit(gym.make("CartPole-v1"), demos)
    env = rl.envs.TabularEnv(mdp, horizon=5)
    with pytest.raises(ValueError, match=r"features: expected an array \(T, d\)"):
        SampleMaxEntIRL(lambda s, a: np.ones(3)).fit(env, demos)
    with pytest.raises(ValueError, match="at least one trajectory"):
        SampleMaxEntIRL(lambda s, a: mdp.features[s]).fit(env, [])


def test_myopic_discount_and_argument_checks():
    mdp = rl.envs.feature_gridworld(3, 3, gamma=0.95, rng=0)
    env = rl.envs.TabularEnv(mdp, horizon=6)
    demos = rl.data.rollouts(mdp, np.full((9, 5), 0.2), 5, 6, rng=1)
    learner = SampleMaxEntIRL(lambda s, a: mdp.features[s], discount=0.0, n_iter=3).fit(env, demos)
    assert np.all(np.isfinite(learner.weights_)) and np.all(np.isfinite(learner.policy_))
    with pytest.raises(ValueError, match=r"discount: expected a value in \[0, 1\]"):
        SampleMaxEntIRL(lambda s, a: mdp.features[s], discount=1.5).fit(env, demos)
    with pytest.raises(ValueError, match="horizon: expected a positive integer"):
        SampleMaxEntIRL(lambda s, a: mdp.features[s], horizon=0).fit(env, demos)

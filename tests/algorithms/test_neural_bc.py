import gymnasium as gym
import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn.algorithms import NeuralBehavioralCloning


def cartpole_expert(observation):
    """A linear controller that balances CartPole for the full 500 steps."""
    x, x_dot, theta, theta_dot = observation
    return int(theta + 0.5 * theta_dot + 0.1 * x + 0.1 * x_dot > 0)


def pendulum_expert(observation):
    _, sin_theta, theta_dot = observation
    return np.clip([-2.0 * sin_theta - 0.5 * theta_dot], -2.0, 2.0)


def test_discrete_actions_on_cartpole():
    env = gym.make("CartPole-v1")
    demos = rl.data.gym_rollouts(env, cartpole_expert, 6, rng=0)
    assert demos[0].states.shape[1] == 4 and demos[0].rewards.sum() == 500
    bc = NeuralBehavioralCloning(random_state=0).fit(env, demos)
    own = rl.data.gym_rollouts(env, bc.act, 8, rng=1)
    visited = np.concatenate([d.states for d in own])
    expert_actions = np.array([cartpole_expert(o) for o in visited])
    assert (bc.predict(visited) == expert_actions).mean() >= 0.95
    assert np.mean([d.rewards.sum() for d in own]) >= 475
    np.testing.assert_allclose(bc.predict_proba(visited[:5]).sum(axis=1), 1.0)
    assert bc.losses_[-1] < bc.losses_[0]


def test_continuous_actions_on_pendulum():
    env = gym.make("Pendulum-v1")
    demos = rl.data.gym_rollouts(env, pendulum_expert, 8, rng=0)
    bc = NeuralBehavioralCloning(epochs=20, random_state=0).fit(env, demos)
    visited = np.concatenate([d.states for d in rl.data.gym_rollouts(env, bc.act, 4, rng=1)])
    predicted = bc.predict(visited)[:, 0]
    target = np.array([pendulum_expert(o)[0] for o in visited])
    assert np.mean((predicted - target) ** 2) < 0.05 * np.var(target)
    with pytest.raises(ValueError, match="predict_proba: the action space is continuous"):
        bc.predict_proba(visited[:2])


def test_bad_input():
    env = gym.make("CartPole-v1")
    with pytest.raises(ValueError, match="at least one trajectory"):
        NeuralBehavioralCloning().fit(env, [])
    bad = [rl.data.Trajectory(np.zeros((3, 4)), np.array([0, 1, 2]))]
    with pytest.raises(ValueError, match=r"discrete actions must lie in \[0, 2\)"):
        NeuralBehavioralCloning().fit(env, bad)

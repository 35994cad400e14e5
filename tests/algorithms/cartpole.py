"""The setting the deep imitation and preference tests share: CartPole-v1, a hand-written
expert and tuned PPO settings (the fixtures are in conftest.py)."""

import numpy as np

import rewardlearn as rl

# PPO settings for CartPole-v1 (those of rl-baselines3-zoo, constant learning rate)
PPO_CARTPOLE = {
    "n_steps": 32,
    "batch_size": 256,
    "gae_lambda": 0.8,
    "gamma": 0.98,
    "n_epochs": 20,
    "ent_coef": 0.0,
    "learning_rate": 1e-3,
}


def cartpole_expert(observation):
    """A linear controller that balances CartPole for the full 500 steps."""
    x, x_dot, theta, theta_dot = observation
    return int(theta + 0.5 * theta_dot + 0.1 * x + 0.1 * x_dot > 0)


def mean_return(env, policy, n=10, rng=1):
    return np.mean([d.rewards.sum() for d in rl.data.gym_rollouts(env, policy, n, rng=rng)])


def sb3_policy(model):
    return lambda observation: int(model.predict(observation, deterministic=True)[0])

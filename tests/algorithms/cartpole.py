"""The setting the deep imitation and preference tests share: CartPole-v1, a hand-written
expert and tuned PPO settings (the fixtures are in conftest.py)."""

import numpy as np

import rewardlearn as rl
from rewardlearn.algorithms import CARTPOLE_PPO

PPO_CARTPOLE = CARTPOLE_PPO  # rl-baselines3-zoo's


def cartpole_expert(observation):
    """A linear controller that balances CartPole for the full 500 steps."""
    x, x_dot, theta, theta_dot = observation
    return int(theta + 0.5 * theta_dot + 0.1 * x + 0.1 * x_dot > 0)


def mean_return(env, policy, n=10, rng=1):
    return np.mean([d.rewards.sum() for d in rl.data.gym_rollouts(env, policy, n, rng=rng)])


def sb3_policy(model):
    return lambda observation: int(model.predict(observation, deterministic=True)[0])

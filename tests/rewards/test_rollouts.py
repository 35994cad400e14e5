"""Segments rolled out in several envs at once are distributed as one env's."""

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import PPO

from rewardlearn.rewards import collect_segments


class LongOrShort(gym.Env):
    """Episodes of 200 steps after an even reset seed and of 5 after an odd one."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
    action_space = gym.spaces.Discrete(2)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.length, self.t = (5 if seed % 2 else 200), 0
        return np.array([self.length / 200], np.float32), {}

    def step(self, action):
        self.t += 1
        observation = np.array([self.length / 200], np.float32)
        return observation, 1.0, self.t == self.length, False, {}


def long_share(segments) -> float:
    return float((segments.obs[:, 0, 0] == 1.0).mean())


def test_several_envs_do_not_favour_the_episodes_that_end_first():
    def mean_long_share(n_envs):
        envs = [LongOrShort() for _ in range(n_envs)]
        return np.mean([long_share(collect_segments(envs, lambda obs: 0, 8, 5, rng=seed))
                        for seed in range(30)])  # fmt: skip

    # a long episode alone gives the 8 segments, so one env's are mostly from long episodes;
    # cut as they end, 8 envs would give only short ones, which end after 5 steps
    one, eight = mean_long_share(1), mean_long_share(8)
    assert one > 0.7 and eight > 0.7
    assert abs(one - eight) < 0.2


def test_one_env_in_a_list_gives_the_segments_of_that_env(cartpole):
    model = PPO("MlpPolicy", cartpole, n_steps=32, batch_size=32, seed=0)
    import torch

    torch.manual_seed(0)
    alone = collect_segments(cartpole, model, 20, 10, rng=4)
    torch.manual_seed(0)
    listed = collect_segments([cartpole], model, 20, 10, rng=4)
    for name in ("obs", "acts", "next_obs", "dones", "valid", "true_rewards"):
        np.testing.assert_array_equal(getattr(alone, name), getattr(listed, name))


def test_several_envs_batch_an_sb3_policy_and_repeat_with_the_seed(cartpole):
    model = PPO("MlpPolicy", cartpole, n_steps=32, batch_size=32, seed=0)
    envs = [gym.make("CartPole-v1") for _ in range(4)]
    first = collect_segments(envs, model, 30, 10, rng=1)
    assert first.obs.shape == (30, 10, 4) and np.isin(first.acts, [0, 1]).all()
    again = collect_segments(envs, lambda obs: int(obs[2] > 0), 30, 10, rng=1)
    twice = collect_segments(envs, lambda obs: int(obs[2] > 0), 30, 10, rng=1)
    np.testing.assert_array_equal(again.obs, twice.obs)


def test_envs_that_are_not_copies_of_one_are_refused(cartpole):
    with pytest.raises(ValueError, match="env: expected envs with the same"):
        collect_segments([cartpole, gym.make("Pendulum-v1")], lambda obs: 0, 3, 5)
    with pytest.raises(TypeError, match="env: expected a gymnasium Env or a non-empty"):
        collect_segments([], lambda obs: 0, 3, 5)
    with pytest.raises(TypeError, match="env: expected a gymnasium Env"):
        collect_segments([cartpole, "CartPole-v1"], lambda obs: 0, 3, 5)


def test_max_episodes_counts_every_env(cartpole):
    envs = [gym.make("CartPole-v1") for _ in range(3)]
    with pytest.raises(ValueError, match="max_episodes: 4 episodes gave"):
        collect_segments(envs, lambda obs: 0, 100, 5, rng=0, max_episodes=4)

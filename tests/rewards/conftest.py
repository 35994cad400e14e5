import gymnasium as gym
import numpy as np
import pytest
import torch


@pytest.fixture(autouse=True)
def one_torch_thread():
    """Small networks run faster on one thread than on two shared cores."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture
def cartpole():
    return gym.make("CartPole-v1")


@pytest.fixture
def box_spaces():
    observation = gym.spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
    action = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
    return observation, action


@pytest.fixture
def point_segments():
    """One-step segments at ``states`` ``(n, d)`` whose true reward is ``states @ weights``."""
    from rewardlearn.rewards import Segments

    def build(states: np.ndarray, weights: np.ndarray) -> Segments:
        n = len(states)
        obs = states[:, None, :].astype(np.float32)
        return Segments(
            obs=obs,
            acts=np.zeros((n, 1), dtype=np.int64),
            next_obs=obs,
            dones=np.zeros((n, 1), bool),
            true_rewards=(states @ weights)[:, None],
        )

    return build

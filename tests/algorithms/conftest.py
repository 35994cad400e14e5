"""Fixtures of the deep imitation tests: one torch thread, and CartPole demonstrations."""

import gymnasium as gym
import pytest
from cartpole import cartpole_expert

import rewardlearn as rl


@pytest.fixture(scope="module")
def one_thread():
    """Small networks on a shared machine run fastest on one thread."""
    torch = pytest.importorskip("torch")
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture(scope="module")
def demos():
    return rl.data.gym_rollouts(gym.make("CartPole-v1"), cartpole_expert, 10, rng=0)

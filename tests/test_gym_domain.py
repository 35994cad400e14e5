import gymnasium as gym
import numpy as np
import pytest

import rewardlearn as rl


def domain(seed=0):
    env = gym.make("MountainCarContinuous-v0")
    return rl.envs.GymQueryDomain(
        env, rl.envs.mountain_car_features, horizon=100, n_segments=5, rng=seed
    )


def test_features_of_held_controls():
    task = domain()
    full_throttle = np.ones((1, 5))
    idle = np.zeros((1, 5))
    pushing, resting = task.features(np.vstack([full_throttle, idle]))
    assert pushing[3] > resting[3]  # effort feature: a^2 is 1 versus 0
    raw = task._raw_features(np.vstack([full_throttle, idle]), seed=0)
    np.testing.assert_allclose(raw[:, 3], [1.0, 0.0])
    np.testing.assert_allclose(
        task.features(np.vstack([full_throttle, idle])), raw / task.normalisers
    )


def test_pools_are_distinct_pairs_and_cached(tmp_path):
    cache = tmp_path / "pool.npz"
    pairs = domain(1).candidate_pairs(12, 30, cache=cache)
    assert pairs.shape == (30, 2, 4) and cache.exists()
    assert np.all(np.abs(pairs[:, 0] - pairs[:, 1]).sum(axis=1) > 0)
    again = domain(1).candidate_pairs(12, 30, cache=cache)  # read back, not simulated
    np.testing.assert_allclose(again, pairs)
    with pytest.raises(ValueError, match="fewer than asked"):
        domain(1).candidate_pairs(20, 5, cache=cache)


def test_needs_continuous_actions():
    with pytest.raises(ValueError, match="continuous"):
        rl.envs.GymQueryDomain(gym.make("CartPole-v1"), lambda o, a: o.mean(0))

import gymnasium
import numpy as np
import pytest

from rewardlearn.envs.driver import DRIVER_FEATURES, driver_features, driver_states
from rewardlearn.envs.driver_env import DRIVER_WEIGHTS, DriverEnv, driver_step_features


def _held(controls):
    """Per-step actions (50, 2) of a Driver control sequence (10,)."""
    return np.repeat(np.asarray(controls).reshape(5, 2), 10, axis=0)


def test_held_controls_reproduce_the_driver_task():
    controls = np.random.default_rng(1).uniform(-1.0, 1.0, size=(8, 10))
    states = driver_states(controls)
    expected = driver_features(states) @ DRIVER_WEIGHTS
    env = gymnasium.make("rewardlearn/Driver-v0")
    for k in range(len(controls)):
        observation, _ = env.reset(seed=k)
        np.testing.assert_allclose(observation[:4], states[k, 0], rtol=1e-6)
        robot, total, features = [env.unwrapped.robot_state], 0.0, np.zeros(4)
        for t, action in enumerate(_held(controls[k])):
            observation, reward, terminated, truncated, info = env.step(action)
            assert reward == pytest.approx(float(DRIVER_WEIGHTS @ info["features"]), abs=1e-14)
            assert not terminated and truncated == (t == 49)
            robot.append(env.unwrapped.robot_state)
            total += reward
            features += info["features"]
        np.testing.assert_allclose(np.array(robot), states[k], rtol=0, atol=1e-12)
        np.testing.assert_allclose(features, driver_features(states[k : k + 1])[0], atol=1e-12)
        assert total == pytest.approx(expected[k], abs=1e-12)


def test_other_weights_pay_their_own_reward():
    weights = np.array([1.0, 0.0, 0.0, -2.0])
    env = DriverEnv(weights=weights)
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.array([0.3, -0.2]))
    assert reward == pytest.approx(weights @ info["features"])
    assert env.feature_names == DRIVER_FEATURES


def test_observations_hold_both_cars_and_stay_in_bounds():
    env = DriverEnv()
    observation, _ = env.reset(seed=0)
    np.testing.assert_allclose(observation, [0, -0.3, np.pi / 2, 0.4, 0.17, 0, np.pi / 2, 0.41],
                               rtol=1e-6)  # fmt: skip
    env.action_space.seed(0)
    for extreme in ([1.0, 1.0], [-1.0, -1.0]):
        env.reset()
        for _ in range(50):
            observation, *_ = env.step(np.array(extreme))
            assert env.observation_space.contains(observation)
    assert observation[5] == pytest.approx(0.1 * 0.41 * 50)  # the other car's progress


def test_rendering_draws_both_cars():
    env = gymnasium.make("rewardlearn/Driver-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (200, 120, 3) and frame.dtype == np.uint8
    colours = {tuple(c) for c in frame.reshape(-1, 3)}
    assert (240, 140, 30) in colours and (40, 90, 220) in colours
    assert DriverEnv().render() is None


def test_step_features_match_the_driver_features():
    states = driver_states(np.zeros(10))
    other = np.stack([np.full(51, 0.17), 0.041 * np.arange(51)], axis=1)
    summed = driver_step_features(states[0, 1:], other[1:]).sum(axis=0)
    np.testing.assert_allclose(summed, driver_features(states)[0], atol=1e-12)


def test_bad_arguments_are_named():
    env = DriverEnv()
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(np.array([1.5, 0.0]))
    with pytest.raises(ValueError, match="action"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="action"):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(TypeError, match="action"):
        env.step("up")
    with pytest.raises(ValueError, match="weights"):
        DriverEnv(weights=np.ones(3))
    with pytest.raises(ValueError, match="render_mode"):
        DriverEnv(render_mode="human")
    with pytest.raises(ValueError, match="width"):
        DriverEnv(width=0)
    with pytest.raises(ValueError, match="other_xy"):
        driver_step_features(np.zeros(4), np.zeros(3))
    with pytest.raises(ValueError, match="robot"):
        driver_step_features(np.zeros(3), np.zeros(2))
    with pytest.raises(TypeError, match="options"):
        env.reset(options=[1])


def test_an_ended_episode_needs_a_reset():
    env = DriverEnv()
    env.reset(seed=0)
    for _ in range(50):
        env.step(np.zeros(2))
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2))
    env.reset()
    assert env.t == 0

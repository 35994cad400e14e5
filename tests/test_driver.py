import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn.envs.driver import driver_normalisers


def test_straight_line_features_by_hand():
    # no steering, acceleration 0.4 keeps the speed at 0.4: straight up the middle lane
    controls = np.tile([0.0, 0.4], 5)
    states = rl.envs.driver_states(controls)[0]
    np.testing.assert_allclose(states[:, 0], 0.0, atol=1e-12)
    np.testing.assert_allclose(states[:, 2], np.pi / 2)
    np.testing.assert_allclose(states[:, 3], 0.4)
    np.testing.assert_allclose(states[:, 1], -0.3 + 0.04 * np.arange(51), atol=1e-12)
    lane, speed, heading = 1.0, (0.4 - 1.0) ** 2, 1.0
    t = np.arange(1, 51)
    dy = (-0.3 + 0.04 * t) - 0.041 * t
    collision = np.mean(np.exp(-(7 * 0.17**2 + 3 * dy**2)))
    expected = np.array([lane, speed, heading, collision]) / driver_normalisers()
    np.testing.assert_allclose(rl.envs.driver_features(states[None])[0], expected, rtol=1e-12)


def test_turning_changes_heading_and_lane():
    left = rl.envs.driver_states(np.tile([1.0, 0.4], 5))[0]
    assert left[-1, 2] > np.pi / 2 and left[-1, 0] < 0  # heading grows: the car drifts left
    features = rl.envs.DriverTask().features(
        np.stack([np.tile([0.0, 0.4], 5), np.tile([1.0, 0.4], 5)])
    )
    assert features[0, 0] > features[1, 0]  # the straight car keeps its lane better


def test_candidate_pairs_are_distinct_and_controls_checked():
    task = rl.envs.DriverTask(rng=0)
    pairs = task.candidate_pairs(40, 780)
    assert pairs.shape == (780, 2, 4)
    assert np.all(np.abs(pairs[:, 0] - pairs[:, 1]).sum(axis=1) > 0)
    assert np.all(pairs.std(axis=0) > 0.5)  # normalised to unit spread
    with pytest.raises(ValueError, match=r"controls: every control must lie in \[-1, 1\]"):
        rl.envs.driver_states(np.full(10, 2.0))
    with pytest.raises(ValueError, match="n_pairs: at most 6 distinct pairs of 4"):
        task.candidate_pairs(4, 7)


def test_frames_show_both_cars():
    from rewardlearn.envs.driver import render_frames

    frames = render_frames(np.tile([0.0, 0.4], 5))
    assert frames.shape == (51, 200, 120, 3) and frames.dtype == np.uint8
    orange = np.all(frames == (240, 140, 30), axis=-1).sum(axis=(1, 2))
    blue = np.all(frames == (40, 90, 220), axis=-1).sum(axis=(1, 2))
    assert np.all(orange > 20)  # the camera follows the robot, so it is always in view
    assert blue[15] > 20  # the other car is beside it early on

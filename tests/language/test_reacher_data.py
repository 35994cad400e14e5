"""Reacher-v5 trajectories for comparative language: varied, seeded, and of the stated shapes."""

import numpy as np
import pytest

from rewardlearn.language import REACHER_LANGUAGE, language_pairs, reacher_trajectories

pytest.importorskip("mujoco")


def test_reacher_trajectories_vary_in_every_feature_and_repeat_with_the_seed():
    steps, features = reacher_trajectories(12, rng=0, steps=10)
    assert steps.shape == (12, 10, 12) and features.shape == (12, REACHER_LANGUAGE.n_features)
    assert np.all(np.isfinite(steps)) and np.all(features.std(axis=0) > 0)
    again, same = reacher_trajectories(12, rng=0, steps=10)
    np.testing.assert_array_equal(again, steps)
    np.testing.assert_array_equal(same, features)
    data = language_pairs(features, REACHER_LANGUAGE, 5, rng=1, split="heldout")
    assert len(data.sentences) == 5 and data.pairs.shape == (5, 2)


@pytest.mark.parametrize("n", [0, -1, 2.0, True])
def test_a_bad_count_is_refused_by_name(n):
    with pytest.raises((TypeError, ValueError), match="n"):
        reacher_trajectories(n)

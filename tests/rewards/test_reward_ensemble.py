import numpy as np
import pytest
import torch

from rewardlearn.rewards import (
    RewardEnsemble,
    RewardNet,
    make_ensemble,
    segment_comparisons,
    train_reward_model,
)
from rewardlearn.teachers import ReturnsTeacher


def test_members_differ_and_the_mean_is_the_reward(cartpole):
    ensemble = make_ensemble(cartpole.observation_space, cartpole.action_space, 4, seed=3)
    obs = np.random.default_rng(0).normal(size=(9, 4))
    acts = np.zeros(9, int)
    members = np.stack([member.predict(obs, acts) for member in ensemble.members])
    assert len(ensemble) == 4 and not np.allclose(members[0], members[1])
    mean, std = ensemble.predict_mean_std(obs, acts)
    np.testing.assert_allclose(mean, members.mean(0), rtol=1e-6)
    np.testing.assert_allclose(std, members.std(0), rtol=1e-6)
    np.testing.assert_allclose(ensemble.predict(obs, acts), mean, rtol=1e-5)
    assert ensemble.member_rewards(torch.as_tensor(obs), torch.as_tensor(acts)).shape == (4, 9)


def test_the_spread_is_higher_away_from_the_training_states(cartpole, point_segments):
    rng = np.random.default_rng(0)
    weights = np.array([1.0, -1.0, 2.0, 0.5])
    states = rng.uniform(-0.1, 0.1, size=(200, 4))
    segments = point_segments(states, weights)
    pairs = rng.integers(200, size=(400, 2))
    teacher = ReturnsTeacher(beta=50.0, rng=1)
    labels = teacher.compare(segments.true_returns()[pairs])
    ensemble = make_ensemble(
        cartpole.observation_space, cartpole.action_space, 5, kind="state", hidden=(32, 32)
    )
    train_reward_model(
        ensemble,
        segments,
        segment_comparisons(pairs, labels.chosen),
        epochs=60,
        batch_size=400,
        lr=3e-3,
        rng=0,
    )
    seen = ensemble.predict_std(states[:, :])
    unseen = ensemble.predict_std(rng.uniform(2.0, 3.0, size=(200, 4)))
    assert np.median(unseen) > 1.5 * np.median(seen)  # 6.4 times here; 2.2 to 6.4 over seeds


def test_ensembles_refuse_bad_members(cartpole, box_spaces):
    with pytest.raises(ValueError, match="members"):
        RewardEnsemble([])
    with pytest.raises(TypeError, match="members: item 1"):
        RewardEnsemble([RewardNet(cartpole.observation_space, cartpole.action_space), "x"])
    with pytest.raises(ValueError, match="members: item 1 is on other spaces"):
        RewardEnsemble(
            [
                RewardNet(cartpole.observation_space, cartpole.action_space),
                RewardNet(*box_spaces),
            ]
        )
    with pytest.raises(ValueError, match="n_members"):
        make_ensemble(cartpole.observation_space, cartpole.action_space, 0)

import numpy as np
import pyarrow.parquet as pq
import pytest
from stable_baselines3 import PPO

from rewardlearn.rewards import (
    SCHEMA_VERSION,
    Segments,
    collect_segments,
    load_segments,
    save_segments,
)


def balance(obs):
    return int(obs[2] + 0.5 * obs[3] > 0)


def test_segments_from_a_callable_have_fixed_length_and_padding(cartpole):
    segments = collect_segments(cartpole, lambda obs: 0, 12, 20, rng=0)  # falls in ~10 steps
    assert len(segments) == 12 and segments.length == 20
    assert segments.obs.shape == (12, 20, 4) and segments.acts.shape == (12, 20)
    assert segments.dones.shape == segments.valid.shape == segments.true_rewards.shape == (12, 20)
    assert (~segments.valid).any(), "episodes shorter than a segment are padded"
    ends = segments.dones & segments.valid
    assert ends.sum(axis=1).max() == 1
    np.testing.assert_array_equal(segments.true_rewards[~segments.valid], 0.0)
    np.testing.assert_array_equal(segments.true_returns(), segments.valid.sum(axis=1))
    np.testing.assert_array_equal(
        segments.obs[:, 1:][segments.valid[:, 1:]], segments.next_obs[:, :-1][segments.valid[:, 1:]]
    )


def test_segments_from_an_sb3_model(cartpole):
    model = PPO("MlpPolicy", cartpole, n_steps=32, batch_size=32, seed=0)
    segments = collect_segments(cartpole, model, 5, 8, rng=1)
    assert segments.obs.shape == (5, 8, 4)
    assert np.isin(segments.acts, [0, 1]).all()


def test_the_same_seed_gives_the_same_segments(cartpole):
    first = collect_segments(cartpole, balance, 6, 30, rng=3)
    second = collect_segments(cartpole, balance, 6, 30, rng=3)
    np.testing.assert_array_equal(first.obs, second.obs)


def test_segments_round_trip_through_parquet(tmp_path, cartpole):
    segments = collect_segments(cartpole, balance, 7, 15, rng=2)
    path = save_segments(segments, tmp_path / "segments.parquet")
    loaded = load_segments(path)
    for name in ("obs", "acts", "next_obs", "dones", "valid", "true_rewards"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(segments, name))
        assert getattr(loaded, name).dtype == getattr(segments, name).dtype
    table = pq.read_table(path)
    assert table.num_rows == 7
    assert (
        f'"schema_version": {SCHEMA_VERSION}'
        in table.schema.metadata[b"rewardlearn.segments"].decode()
    )


def test_box_actions_without_true_rewards_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    segments = Segments(
        rng.normal(size=(3, 4, 2, 2)),
        rng.normal(size=(3, 4, 1)),
        rng.normal(size=(3, 4, 2, 2)),
        np.zeros((3, 4)),
    )
    loaded = load_segments(save_segments(segments, tmp_path / "s.parquet"))
    assert loaded.true_rewards is None
    np.testing.assert_array_equal(loaded.obs, segments.obs)


def test_unequal_lengths_and_shapes_are_refused(tmp_path, cartpole):
    obs = np.zeros((3, 5, 4))
    with pytest.raises(ValueError, match="acts: expected 3 segments of 5 steps"):
        Segments(obs, np.zeros((3, 4)), obs, np.zeros((3, 5)))
    with pytest.raises(ValueError, match="next_obs: expected the shape of obs"):
        Segments(obs, np.zeros((3, 5)), np.zeros((3, 5, 3)), np.zeros((3, 5)))
    with pytest.raises(ValueError, match="true_rewards: expected 3 segments"):
        Segments(obs, np.zeros((3, 5)), obs, np.zeros((3, 5)), np.zeros((2, 5)))
    with pytest.raises(ValueError, match="length"):
        collect_segments(cartpole, balance, 3, 0)
    with pytest.raises(TypeError, match="env"):
        collect_segments("CartPole-v1", balance, 3, 5)
    with pytest.raises(ValueError, match="no true rewards"):
        Segments(obs, np.zeros((3, 5)), obs, np.zeros((3, 5))).true_returns()
    saved = save_segments(Segments(obs, np.zeros((3, 5)), obs, np.zeros((3, 5))), tmp_path / "a.pq")
    pq.write_table(pq.read_table(saved).replace_schema_metadata({}), tmp_path / "b.parquet")
    with pytest.raises(ValueError, match="not a segments file"):
        load_segments(tmp_path / "b.parquet")

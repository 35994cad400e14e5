import json
import os

import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn.data import Trajectory, load_trajectories, rollouts, save_trajectories


def test_trajectory_validation():
    traj = Trajectory([0, 1, 2], [1, 1, 0], rewards=[0.0, 1.0, 0.5])
    assert len(traj) == 3 and traj.rewards.dtype == float
    with pytest.raises(ValueError, match="one action per state"):
        Trajectory([0, 1], [0])
    with pytest.raises(ValueError, match="rewards: expected 2 rewards"):
        Trajectory([0, 1], [0, 0], rewards=[1.0])
    with pytest.raises(ValueError, match="rewards: entries must be finite"):
        Trajectory([0, 1], [0, 0], rewards=[1.0, np.nan])


class TestRollouts:
    def test_deterministic_policy_follows_the_dynamics(self):
        mdp = rl.envs.feature_gridworld(4, 2, rng=0)
        right = np.zeros((16, 5))
        right[:, 3] = 1.0
        for traj in rollouts(mdp, right, 50, 6, rng=1):
            r, c = np.divmod(traj.states, 4)
            assert np.all(r == r[0])
            np.testing.assert_array_equal(c, np.minimum(c[0] + np.arange(6), 3))
            assert not traj.terminated and len(traj) == 6

    def test_transition_frequencies_match_probabilities(self, garnet):
        # one state-action pair, many draws at once
        states = np.full(200_000, 3)
        actions = np.full(200_000, 2)
        draws = rl.data.sample_next_states(garnet, states, actions, np.random.default_rng(0))
        row = garnet.transitions[[3 * 4 + 2]].toarray().ravel()
        frequencies = np.bincount(draws, minlength=30) / len(draws)
        np.testing.assert_allclose(frequencies, row, atol=0.005)
        assert set(np.flatnonzero(frequencies)) <= set(np.flatnonzero(row))

    def test_episodes_stop_after_the_terminal_step(self):
        mdp = rl.envs.lava_world()
        R = mdp.reward(mdp.true_weights)
        policy = rl.planning.value_iteration(mdp, R).policy
        traj = rollouts(mdp, policy, 3, 50, rng=0, reward=R)[0]
        assert traj.terminated and mdp.terminal[traj.states[-1]]
        assert not mdp.terminal[traj.states[:-1]].any()
        np.testing.assert_allclose(traj.rewards, R[traj.states])

    def test_seeded_rollouts_repeat(self, grid):
        policy = np.full((64, 5), 0.2)
        a = rollouts(grid, policy, 5, 10, rng=42)
        b = rollouts(grid, policy, 5, 10, rng=42)
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x.states, y.states)
            np.testing.assert_array_equal(x.actions, y.actions)

    def test_time_indexed_policy_and_horizon_errors(self, garnet):
        soft = rl.planning.soft_value_iteration(garnet, np.zeros(30), horizon=5)
        assert all(len(t) == 5 for t in rollouts(garnet, soft.policy, 4, 5, rng=0))
        with pytest.raises(ValueError, match="horizon: the MDP has no horizon"):
            rollouts(garnet, np.full((30, 4), 0.25), 2)
        with pytest.raises(ValueError, match="n: expected a positive integer"):
            rollouts(garnet, np.full((30, 4), 0.25), 0, 5)


class TestCounts:
    def test_feature_counts_by_hand(self):
        mdp = rl.envs.feature_gridworld(3, 2, gamma=0.5, rng=0)
        traj = Trajectory([0, 4, 8], [3, 3, 4])
        expected = mdp.features[0] + 0.5 * mdp.features[4] + 0.25 * mdp.features[8]
        np.testing.assert_allclose(rl.data.trajectory_features(mdp, [traj])[0], expected)
        other = Trajectory([1], [0])
        np.testing.assert_allclose(
            rl.data.feature_counts(mdp, [traj, other]), (expected + mdp.features[1]) / 2
        )
        undiscounted = rl.data.trajectory_features(mdp, [traj], discount=1.0)[0]
        np.testing.assert_allclose(undiscounted, mdp.features[[0, 4, 8]].sum(axis=0))

    def test_returns_under_many_rewards(self, grid):
        demos = rollouts(grid, np.full((64, 5), 0.2), 6, 8, rng=0)
        W = np.random.default_rng(0).normal(size=(3, 6))
        returns = rl.data.trajectory_returns(grid, demos, grid.reward(W))
        np.testing.assert_allclose(returns, W @ rl.data.trajectory_features(grid, demos).T)
        assert rl.data.trajectory_returns(grid, demos, grid.reward(W[0])).shape == (6,)

    def test_indices_are_checked(self, grid):
        with pytest.raises(ValueError, match=r"trajectories\[0\]: state index outside"):
            rl.data.feature_counts(grid, [Trajectory([64], [0])])
        with pytest.raises(ValueError, match="at least one trajectory"):
            rl.data.feature_counts(grid, [])


class TestFiles:
    def test_round_trip(self, tmp_path, grid):
        demos = rollouts(grid, np.full((64, 5), 0.2), 4, 7, rng=0, reward=np.zeros(64))
        path = tmp_path / "demos.json"
        save_trajectories(path, demos, metadata={"env": "FeatureGrid"})
        loaded = load_trajectories(path, mdp=grid)
        assert len(loaded) == 4
        for a, b in zip(demos, loaded, strict=True):
            np.testing.assert_array_equal(a.states, b.states)
            np.testing.assert_array_equal(a.actions, b.actions)
            np.testing.assert_array_equal(a.rewards, b.rewards)
        assert json.loads(path.read_text())["version"] == rl.data.SCHEMA_VERSION

    @pytest.mark.parametrize(
        ("document", "message"),
        [
            ({"format": "other"}, "not a rewardlearn trajectory file"),
            ({"format": "rewardlearn.trajectories", "version": 99}, "schema version 99"),
            (
                {
                    "format": "rewardlearn.trajectories",
                    "version": 1,
                    "trajectories": [{"states": [0]}],
                },
                r"trajectory 0: missing field\(s\) \['actions'\]",
            ),
            (
                {
                    "format": "rewardlearn.trajectories",
                    "version": 1,
                    "trajectories": [
                        {"states": [0], "actions": [0]},
                        {"states": [0, 1], "actions": [0, 9]},
                    ],
                },
                r"trajectory 1: actions must lie in \[0, 5\)",
            ),
            (
                {
                    "format": "rewardlearn.trajectories",
                    "version": 1,
                    "trajectories": [{"states": [0, 1], "actions": [0]}],
                },
                "trajectory 0: states, actions: expected one action per state",
            ),
        ],
    )
    def test_bad_files_name_the_record(self, tmp_path, grid, document, message):
        path = tmp_path / "bad.json"
        path.write_text(json.dumps(document))
        with pytest.raises(ValueError, match=message):
            load_trajectories(path, mdp=grid)

    def test_not_json(self, tmp_path):
        path = tmp_path / "broken.json"
        path.write_text('{"format": ')
        with pytest.raises(ValueError, match="not valid JSON"):
            load_trajectories(path)

    def test_a_failed_write_leaves_the_old_file(self, tmp_path, monkeypatch):
        path = tmp_path / "demos.json"
        save_trajectories(path, [Trajectory([0], [0])])
        before = path.read_text()

        def crash(*args, **kwargs):
            raise OSError("disk full")

        monkeypatch.setattr(os, "replace", crash)
        with pytest.raises(OSError, match="disk full"):
            save_trajectories(path, [Trajectory([1, 2], [0, 0])])
        assert path.read_text() == before
        assert [p.name for p in tmp_path.iterdir()] == ["demos.json"]  # no temporary left

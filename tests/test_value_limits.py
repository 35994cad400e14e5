"""Sizes, magnitudes and distributions at the edge of what the package accepts."""

from __future__ import annotations

import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn._validation import MAX_ELEMENTS, as_rng, check_size
from rewardlearn.planning.occupancy import signed_occupancy


@pytest.fixture(scope="module")
def small():
    return rl.envs.random_mdp(4, 2, 3, branching=2, gamma=0.9, rng=0)


def test_check_size_bounds_the_product():
    assert check_size(3, "n", per_unit=10) == 3
    assert check_size(MAX_ELEMENTS // 10, "n", per_unit=10) == MAX_ELEMENTS // 10
    with pytest.raises(ValueError, match=r"^n: expected a positive integer at most"):
        check_size(MAX_ELEMENTS // 10 + 1, "n", per_unit=10)
    with pytest.raises(ValueError, match=r"^n: expected a positive integer"):
        check_size(0, "n")


@pytest.mark.parametrize("huge", [2**64, 10**30])
@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda v: rl.envs.random_mdp(v, 2, 3), "n_states"),
        (lambda v: rl.envs.random_mdp(4, v, 3), "n_actions"),
        (lambda v: rl.envs.random_mdp(4, 2, v), "n_features"),
        (lambda v: rl.envs.feature_gridworld(v, 3), "size"),
        (lambda v: rl.envs.feature_gridworld(3, v), "n_features"),
        (lambda v: rl.envs.grid_transitions(2, v), "cols"),
    ],
)
def test_huge_sizes_are_refused_by_name(call, name, huge):
    with pytest.raises(ValueError, match=rf"^{name}: expected a positive integer at most"):
        call(huge)


@pytest.mark.parametrize("huge", [2**64, 10**30])
def test_huge_horizons_are_refused_by_name(small, huge):
    policy = np.full((4, 2), 0.5)
    reward = small.reward(small.true_weights)
    calls = [
        lambda: rl.planning.value_iteration(small, reward, horizon=huge),
        lambda: rl.planning.occupancy(small, policy, horizon=huge),
        lambda: rl.planning.feature_expectations(small, policy, horizon=huge),
        lambda: rl.metrics.evd(small, policy, reward, horizon=huge),
        lambda: rl.data.rollouts(small, policy, 2, huge),
        lambda: small.replace(horizon=huge),
    ]
    for call in calls:
        with pytest.raises(ValueError, match=r"^horizon: expected a positive integer at most"):
            call()


def test_seeds_are_named_as_given():
    with pytest.raises(TypeError, match=r"^random_state:"):
        as_rng("1", "random_state")
    with pytest.raises(TypeError, match=r"^rng:"):
        as_rng(False)


def test_start_measures(small):
    policy = np.full((4, 2), 0.5)
    with pytest.raises(ValueError, match=r"^initial: a start measure must be non-negative"):
        rl.planning.occupancy(small, policy, initial=-small.initial)
    with pytest.raises(ValueError, match=r"^initial: probabilities must sum to 1"):
        rl.planning.feature_expectations(small, policy, initial=np.full(4, 0.5))
    with pytest.raises(ValueError, match=r"^discount: an infinite-horizon occupancy"):
        rl.planning.occupancy(small, policy, discount=1.0)
    negative = signed_occupancy(small, policy, initial=-small.initial).state
    positive = rl.planning.occupancy(small, policy).state
    np.testing.assert_allclose(negative, -positive, atol=1e-12)


def test_norms_near_the_float_limit(small):
    w = np.array([6e299, -8e299, 2e299])
    assert rl.metrics.alignment(w, w) == pytest.approx(1.0)
    assert rl.metrics.alignment(np.stack([w, -w]), w / 1e299) == pytest.approx([1.0, -1.0])
    lava = rl.envs.lava_world(weights=[-1e299, -1e300, 1e300])
    np.testing.assert_allclose(np.linalg.norm(lava.true_weights), 1.0)
    demos = rl.data.rollouts(small, np.full((4, 2), 0.5), 6, 5, rng=1)
    reward = small.reward(small.true_weights)
    r = rl.metrics.return_correlation(small, demos, reward * 1e299, reward)
    assert r == pytest.approx(1.0)
    with pytest.raises(ValueError, match=r"^reference_reward:"):
        rl.metrics.return_correlation(small, demos, reward, np.zeros((2, 4, 3)))


def test_learners_name_the_setting_that_overflows(small):
    demos = rl.data.rollouts(small, np.full((4, 2), 0.5), 4, 5, rng=2)
    with pytest.raises(ValueError, match=r"^loss_scale:"):
        rl.algorithms.MaxMarginPlanning(loss_scale=1e300, max_iter=3).fit(small, demos)
    with pytest.raises(ValueError, match=r"^C, lr, loss_scale:"):
        rl.algorithms.MaxMarginPlanning(C=1e300, max_iter=3).fit(small, demos)
    with pytest.raises(ValueError, match=r"^weights:"):
        rl.algorithms.maxent_log_likelihood(small, demos, np.array([6e299, -8e299, 2e299]))
    with pytest.raises(ValueError, match=r"^expert: each row's probabilities must sum to 1"):
        rl.algorithms.DAgger(np.ones((4, 2)), horizon=5).fit(small.replace(horizon=5))


def test_trajectory_files_hold_numbers_only(tmp_path, small):
    path = tmp_path / "demos.json"
    rl.data.save_trajectories(path, [rl.data.Trajectory(np.array([True, False]), [0, 1])])
    loaded = rl.data.load_trajectories(path, small)
    assert loaded[0].states.tolist() == [1, 0]
    path.write_text(path.read_text().replace("[1, 0]", "[true, 0]"))
    with pytest.raises(ValueError, match=r"states: expected numbers, got JSON true or false"):
        rl.data.load_trajectories(path)

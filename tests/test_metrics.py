import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn import metrics


@pytest.fixture
def setting(grid):
    R = grid.reward(grid.true_weights)
    optimal = rl.planning.value_iteration(grid, R, tol=1e-12)
    uniform = np.full((64, 5), 0.2)
    return grid, R, optimal, uniform


def test_evd_and_nevd_of_reference_policies(setting):
    mdp, R, optimal, uniform = setting
    assert metrics.evd(mdp, optimal.policy, R) == pytest.approx(0.0, abs=1e-8)
    assert metrics.nevd(mdp, optimal.policy, R) == pytest.approx(0.0, abs=1e-8)
    assert metrics.nevd(mdp, uniform, R) == pytest.approx(1.0, abs=1e-9)
    J_star = optimal.V @ mdp.initial
    J_uniform = metrics.expected_return(mdp, uniform, R)
    assert metrics.evd(mdp, uniform, R) == pytest.approx(J_star - J_uniform)


def test_nevd_is_batched_and_orders_policies(setting):
    mdp, R, optimal, uniform = setting
    worst = rl.planning.value_iteration(mdp, -R).policy
    values = metrics.nevd(mdp, np.stack([optimal.policy, uniform, worst]), R)
    assert values.shape == (3,)
    assert (
        values[0] == pytest.approx(0, abs=1e-8) and values[1] == pytest.approx(1) and values[2] > 1
    )


def test_nevd_of_a_constant_reward_is_undefined(grid):
    with pytest.raises(ValueError, match="normalised EVD is undefined"):
        metrics.nevd(grid, np.full((64, 5), 0.2), np.ones(64))


def test_policy_loss_closed_form():
    P = np.zeros((2, 2, 2))
    P[:, 0, :] = np.eye(2)
    P[:, 1, :] = np.eye(2)[::-1]
    mdp = rl.envs.TabularMDP(P, np.eye(2), gamma=0.5, initial=0)
    R = np.array([0.0, 1.0])
    stay = np.array([[1.0, 0.0], [1.0, 0.0]])  # never reaches the rewarding state from 0
    # V* = (1, 2); V_stay = (0, 2)
    assert metrics.policy_loss(mdp, stay, R) == pytest.approx(1.0)
    assert metrics.policy_loss(mdp, stay, R, ord=1) == pytest.approx(1.0)


def test_fraction_wrong_actions(setting):
    mdp, R, optimal, uniform = setting
    assert metrics.fraction_wrong_actions(mdp, optimal.policy, R) == 0.0
    worst = rl.planning.value_iteration(mdp, -R).policy
    mask = metrics.optimal_actions(mdp, R)
    expected = np.where(mask, 0, uniform).sum(axis=1).mean()
    assert metrics.fraction_wrong_actions(mdp, uniform, R) == pytest.approx(expected)
    # the policy that minimises the reward is mostly wrong; restricted to some states
    all_tied = mask.all(axis=1)
    assert metrics.fraction_wrong_actions(mdp, worst, R) > 0.5
    some = np.arange(0, 64, 3)
    expected = np.where(mask, 0, worst)[some].sum(axis=1).mean()
    assert metrics.fraction_wrong_actions(mdp, worst, R, states=some) == pytest.approx(expected)
    # flipping one state's action to a wrong one costs exactly 1 / 64
    one_wrong = optimal.policy.copy()
    state = int(np.flatnonzero(~all_tied)[0])
    wrong_action = int(np.flatnonzero(~mask[state])[0])
    one_wrong[state] = np.eye(5)[wrong_action]
    assert metrics.fraction_wrong_actions(mdp, one_wrong, R) == pytest.approx(1 / 64)


def test_alignment():
    w = np.array([1.0, 0.0, 0.0])
    assert metrics.alignment(w, w) == pytest.approx(1.0)
    np.testing.assert_allclose(
        metrics.alignment([[2.0, 0, 0], [0, 1.0, 0], [-1.0, 0, 0]], w), [1, 0, -1]
    )
    with pytest.raises(ValueError, match="cosine of a zero vector"):
        metrics.alignment(np.zeros(3), w)
    with pytest.raises(ValueError, match="weights: expected 3 entries"):
        metrics.alignment(np.ones(2), w)


def test_return_correlation(grid):
    R = grid.reward(grid.true_weights)
    demos = rl.data.rollouts(grid, np.full((64, 5), 0.2), 30, 10, rng=0)
    assert metrics.return_correlation(grid, demos, 3 * R + 1, R) == pytest.approx(1.0)
    assert metrics.return_correlation(grid, demos, -R, R, method="spearman") == pytest.approx(-1.0)
    batch = metrics.return_correlation(grid, demos, np.stack([R, -R]), R)
    np.testing.assert_allclose(batch, [1.0, -1.0])
    noise = np.random.default_rng(0).normal(size=64)
    assert abs(metrics.return_correlation(grid, demos, noise, R)) < 0.9


def test_finite_horizon_metrics(garnet):
    mdp = garnet.replace(gamma=1.0, horizon=10)
    R = mdp.reward(mdp.true_weights)
    optimal = rl.planning.value_iteration(mdp, R)
    assert metrics.nevd(mdp, optimal.policy, R) == pytest.approx(0.0, abs=1e-10)
    assert metrics.nevd(mdp, np.full((30, 4), 0.25), R) == pytest.approx(1.0)
    assert metrics.fraction_wrong_actions(mdp, optimal.policy, R) == 0.0

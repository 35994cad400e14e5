import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn.algorithms import BayesianIRL
from rewardlearn.teaching import (
    abbeel_ng_bound,
    demonstration_sufficiency,
    syed_schapire_bound,
    value_at_risk,
    var_order_statistic,
)


def test_order_statistic_formula():
    # k = ceil(1000 * 0.95 + 1.6449 * sqrt(1000 * 0.95 * 0.05) - 0.5) = ceil(960.84)
    assert var_order_statistic(1000, 0.95, 0.05) == 961
    assert var_order_statistic(10, 0.99, 0.01) == 10  # clipped to the largest sample
    losses = np.random.default_rng(0).permutation(np.arange(1000) / 1000)
    assert value_at_risk(losses, 0.95, 0.05) == pytest.approx(0.960)
    with pytest.raises(ValueError, match="alpha: expected a probability"):
        var_order_statistic(10, 1.5, 0.05)


def test_sample_complexity_bounds():
    assert abbeel_ng_bound(0.1, 0.05, 0.95, 4) == 1_624_056
    assert syed_schapire_bound(0.1, 0.05, 0.95, 4) == 406_014


def state_action_demos(mdp, policy, n, seed):
    """n single (s, a) demonstrations at random states, as in Trinh, Chen & Brown."""
    rng = np.random.default_rng(seed)
    states = rng.integers(mdp.n_states, size=n)
    actions = policy[states].argmax(axis=1)
    return [rl.data.Trajectory([s], [a]) for s, a in zip(states, actions, strict=True)]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_one_demonstration_is_not_enough_and_twenty_are(seed):
    mdp = rl.envs.feature_gridworld(5, 4, gamma=0.95, rng=seed)
    reward = mdp.reward(mdp.true_weights)
    expert = rl.planning.value_iteration(mdp, reward).policy
    verdicts = []
    for n in (1, 20):
        demos = state_action_demos(mdp, expert, n, seed)
        birl = BayesianIRL(n_samples=500, burn_in=300, random_state=seed).fit(mdp, demos)
        result = demonstration_sufficiency(mdp, birl.samples_, birl.map_weights_)
        assert result.losses.shape == (500,) and result.state_var.shape == (25,)
        assert result.query_state() == int(np.argmax(result.state_var))
        verdicts.append(result.is_sufficient(0.05))
        if result.is_sufficient(0.05):
            # acting on the MAP reward is then truly within 5% of optimal
            map_policy = rl.planning.value_iteration(mdp, mdp.reward(birl.map_weights_)).policy
            assert rl.metrics.nevd(mdp, map_policy, reward) < 0.05
    assert verdicts == [False, True]


def test_finite_horizon_mdps_use_first_step_values():
    mdp = rl.envs.random_mdp(8, 3, 3, gamma=0.9, horizon=6, rng=0)
    samples = np.random.default_rng(0).normal(size=(20, 3))
    result = demonstration_sufficiency(mdp, samples, mdp.true_weights)
    assert result.losses.shape == (20,) and result.state_var.shape == (8,)
    assert np.all(result.losses >= 0)
    with pytest.raises(ValueError, match="at least one sample"):
        var_order_statistic(0, 0.95, 0.05)

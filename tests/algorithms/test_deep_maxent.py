import numpy as np
import pytest
from scipy.stats import spearmanr
from worlds import expert_world

import rewardlearn as rl
from rewardlearn.algorithms import DeepMaxEntIRL
from rewardlearn.algorithms.maxent import _adjoint_start, reward_gradient
from rewardlearn.data.trajectory import demonstration_pairs


@pytest.mark.parametrize("horizon", [None, 30])
def test_reward_table_gradient_matches_finite_differences(horizon):
    mdp, _, demos = expert_world(0)
    mdp = mdp.replace(transitions=rl.envs.grid_transitions(8, 8, slip=0.2))
    pairs = demonstration_pairs(mdp, demos)
    start = _adjoint_start(mdp, pairs, horizon)
    R = np.random.default_rng(0).normal(size=(64, 5))
    _, gradient, _ = reward_gradient(mdp, pairs, R, horizon, start)
    rng = np.random.default_rng(1)
    for s, a in zip(rng.integers(64, size=6), rng.integers(5, size=6), strict=True):
        bump = np.zeros((64, 5))
        bump[s, a] = 1e-6
        up = reward_gradient(mdp, pairs, R + bump, horizon, start)[0]
        down = reward_gradient(mdp, pairs, R - bump, horizon, start)[0]
        assert gradient[s, a] == pytest.approx((up - down) / 2e-6, abs=1e-6)


def test_neural_reward_is_near_optimal(one_thread):
    # 150 steps reach the scores of the default 300 (NEVD at most 0.003 on seeds 0-2)
    scores = []
    for seed in range(3):
        mdp, reward, demos = expert_world(seed)
        deep = DeepMaxEntIRL(max_iter=150, random_state=seed).fit(mdp, demos)
        scores.append(rl.metrics.nevd(mdp, deep.policy_, reward))
        assert deep.log_likelihood_[-1] > deep.log_likelihood_[0]
        assert deep.reward_.shape == (64,)
        # near-optimal policies come easily in these worlds; the reward itself must be found:
        # the untrained network ranks states at -0.29 to 0.79 against the true reward
        assert spearmanr(deep.reward_, reward)[0] >= 0.85
    assert np.mean(scores) <= 0.05


def test_bad_input():
    mdp, _, demos = expert_world(0)
    with pytest.raises(ValueError, match="lr: expected a positive number"):
        DeepMaxEntIRL(lr=0).fit(mdp, demos)
    with pytest.raises(ValueError, match="at least one trajectory"):
        DeepMaxEntIRL().fit(mdp, [])

import numpy as np
import pytest
from worlds import expert_world

import rewardlearn as rl
from rewardlearn.algorithms import MaxMarginPlanning
from rewardlearn.algorithms.mmp import hamming_loss


def test_hamming_loss():
    mdp = rl.envs.feature_gridworld(3, 2, rng=0)
    loss = hamming_loss(mdp, [rl.data.Trajectory([0, 0, 0, 4], [1, 1, 3, 4])])
    np.testing.assert_allclose(loss[0], [1, 1 / 3, 1, 2 / 3, 1])
    np.testing.assert_allclose(loss[4], [1, 1, 1, 1, 0])
    np.testing.assert_allclose(loss[8], 1.0)


def test_learned_reward_is_near_optimal():
    scores = []
    for seed in range(5):
        mdp, reward, demos = expert_world(seed)
        mmp = MaxMarginPlanning().fit(mdp, demos)
        scores.append(rl.metrics.nevd(mdp, mmp.policy_, reward))
        # the subgradient method settles: late iterates are as good as the best
        assert mmp.objective_[-20:].min() <= mmp.objective_.min() + 0.01 * abs(mmp.objective_[0])
        assert mmp.objective_.min() < mmp.objective_[0]
    assert np.mean(scores) <= 0.05


def test_margin_separates_an_optimal_expert():
    mdp = rl.envs.feature_gridworld(5, 4, gamma=0.9, rng=1)
    reward = mdp.reward(mdp.true_weights)
    optimal = rl.planning.value_iteration(mdp, reward, horizon=10).policy
    demos = []
    for start in range(mdp.n_states):
        demos += rl.data.rollouts(mdp.replace(initial=start), optimal, 1, 10, rng=start)
    mmp = MaxMarginPlanning(C=10.0, lr=0.05, max_iter=300).fit(mdp, demos)
    learned = rl.planning.value_iteration(mdp, mmp.reward_, horizon=10)
    # every demonstrated action is optimal for the learned reward
    for demo in demos:
        Q = learned.Q[np.arange(len(demo)), demo.states]
        np.testing.assert_array_less(Q.max(axis=1) - Q[np.arange(len(demo)), demo.actions], 1e-6)


def test_bad_input():
    mdp, _, demos = expert_world(0)
    with pytest.raises(ValueError, match="C: expected a positive number"):
        MaxMarginPlanning(C=0).fit(mdp, demos)

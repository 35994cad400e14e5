import numpy as np
import pytest
from worlds import expert_world

import rewardlearn as rl
from rewardlearn.algorithms import LPIRL
from rewardlearn.algorithms.lp_irl import optimality_margins


def test_margins_certify_the_optimal_policy():
    mdp = rl.envs.feature_gridworld(6, 4, slip=0.2, gamma=0.9, rng=0)
    reward = mdp.reward(mdp.true_weights)
    optimal = rl.planning.value_iteration(mdp, reward, tol=1e-12)
    actions = optimal.policy.argmax(axis=1)
    g = optimality_margins(mdp, np.eye(5)[actions])
    # gamma g_{s,a} . R = Q(s, pi(s)) - Q(s, a) for the optimal policy (Ng & Russell, Thm 3)
    advantage = optimal.Q[np.arange(36), actions][:, None] - optimal.Q
    np.testing.assert_allclose(mdp.gamma * g @ reward, advantage, atol=1e-9)
    assert np.all(g @ reward >= -1e-9)


@pytest.mark.parametrize("reward_kind", ["linear", "tabular"])
def test_recovered_reward_makes_the_expert_policy_optimal(reward_kind):
    mdp = rl.envs.feature_gridworld(6, 4, gamma=0.9, rng=1)
    reward = mdp.reward(mdp.true_weights)
    optimal = rl.planning.value_iteration(mdp, reward).policy
    expert = np.eye(5)[optimal.argmax(axis=1)]
    demos = [rl.data.Trajectory([s], [int(expert[s].argmax())]) for s in range(36)]
    lp = LPIRL(constraints="hard", reward=reward_kind).fit(mdp, demos)
    assert np.abs(lp.reward_).max() > 0  # not the trivial all-zero reward
    learned = rl.planning.value_iteration(mdp, lp.reward_, tol=1e-12)
    best = learned.Q.max(axis=1)
    chosen = learned.Q[np.arange(36), expert.argmax(axis=1)]
    np.testing.assert_array_less(best - chosen, 1e-7)


def test_boltzmann_demonstrations():
    scores = []
    for seed in range(5):
        mdp, reward, demos = expert_world(seed)
        lp = LPIRL().fit(mdp, demos)
        scores.append(rl.metrics.nevd(mdp, lp.policy_, reward))
        assert set(np.unique(lp.expert_actions_)) <= set(range(-1, 5))
    assert np.mean(scores) <= 0.2


def test_bad_input():
    mdp = rl.envs.feature_gridworld(4, 3, rng=0)
    demos = [rl.data.Trajectory([0, 1], [3, 3])]
    with pytest.raises(ValueError, match="constraints: expected one of"):
        LPIRL(constraints="loose").fit(mdp, demos)
    with pytest.raises(ValueError, match="at least one trajectory"):
        LPIRL().fit(mdp, [])


def test_one_action_is_a_clear_error():
    mdp = rl.envs.random_mdp(6, 1, 3, branching=2, rng=0)
    with pytest.raises(ValueError, match="needs at least two"):
        LPIRL().fit(mdp, [rl.data.Trajectory([0, 1], [0, 0])])

import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn.algorithms import BehavioralCloning, DAgger


def world(seed):
    mdp = rl.envs.feature_gridworld(8, 8, gamma=0.95, rng=seed)
    reward = mdp.reward(mdp.true_weights)
    return mdp, reward, rl.planning.boltzmann_policy(mdp, reward, beta=10)


def agrees_with_most_likely(expert, policy, states):
    """Whether the policy's most likely action is one of the expert's most likely ones."""
    chosen = policy[states].argmax(axis=1)
    return expert[states, chosen] >= expert[states].max(axis=1) - 1e-9


def test_smoothed_counts():
    mdp, _, _ = world(0)
    demos = [rl.data.Trajectory([3, 3, 3, 5], [1, 1, 4, 0])]
    bc = BehavioralCloning(smoothing=1.0).fit(mdp, demos)
    np.testing.assert_allclose(bc.policy_[3], np.array([1, 3, 1, 1, 2]) / 8)
    np.testing.assert_allclose(bc.policy_[5], np.array([2, 1, 1, 1, 1]) / 6)
    np.testing.assert_allclose(bc.policy_[0], 0.2)  # never visited: uniform
    assert bc.visited_.sum() == 2
    unsmoothed = BehavioralCloning(smoothing=0.0).fit(mdp, demos)
    np.testing.assert_allclose(unsmoothed.policy_[3], [0, 2 / 3, 0, 0, 1 / 3])
    with pytest.raises(ValueError, match="smoothing: expected a non-negative"):
        BehavioralCloning(smoothing=-1).fit(mdp, demos)


def test_cloning_a_deterministic_expert_is_exact_on_visited_states():
    for seed in range(5):
        mdp, reward, _ = world(seed)
        optimal = rl.planning.value_iteration(mdp, reward).policy
        expert = np.eye(5)[optimal.argmax(axis=1)]
        demos = rl.data.rollouts(mdp, expert, 20, 30, rng=seed)
        bc = BehavioralCloning().fit(mdp, demos)
        assert agrees_with_most_likely(expert, bc.policy_, np.flatnonzero(bc.visited_)).all()


def test_cloned_policy_converges_to_a_stochastic_expert():
    mdp, _, expert = world(1)
    few = BehavioralCloning(smoothing=0.0).fit(mdp, rl.data.rollouts(mdp, expert, 20, 30, rng=2))
    many = BehavioralCloning(smoothing=0.0).fit(mdp, rl.data.rollouts(mdp, expert, 800, 30, rng=3))
    distance = {
        name: 0.5 * np.abs(bc.policy_ - expert).sum(axis=1)
        for name, bc in (("few", few), ("many", many))
    }
    frequent = many.counts_.sum(axis=1) >= 500
    assert frequent.sum() >= 5 and distance["many"][frequent].max() < 0.05
    seen = few.visited_
    assert distance["many"][seen].mean() < distance["few"][seen].mean()


def test_dagger_reaches_the_experts_most_likely_action():
    rates = []
    for seed in range(5):
        mdp, reward, expert = world(seed)
        dagger = DAgger(expert, n_iter=8, n_rollouts=10, horizon=30, random_state=seed).fit(mdp)
        visited = np.flatnonzero(dagger.counts_.sum(axis=1) > 0)
        rates.append(agrees_with_most_likely(expert, dagger.policy_, visited).mean())
        assert dagger.n_queries_ == 8 * 10 * 30
        assert rl.metrics.nevd(mdp, dagger.policy_, reward) < 0.05
    assert min(rates) >= 0.95


def test_dagger_takes_a_labelling_function_and_demonstrations():
    mdp, _, expert = world(2)
    calls = []

    def label(states):
        calls.append(len(states))
        return expert[states].argmax(axis=1)

    demos = rl.data.rollouts(mdp, expert, 5, 30, rng=0)
    dagger = DAgger(label, n_iter=3, n_rollouts=4, horizon=30, random_state=0).fit(mdp, demos)
    assert dagger.counts_.sum() == 5 * 30 + 3 * 4 * 30
    assert sum(c for c in calls if c != mdp.n_states) == 3 * 4 * 30
    with pytest.raises(ValueError, match=r"expert: expected a callable or a policy of shape"):
        DAgger(np.ones((3, 3)), horizon=5).fit(mdp)
    with pytest.raises(ValueError, match="horizon: the MDP has no horizon"):
        DAgger(expert).fit(mdp)

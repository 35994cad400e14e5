import numpy as np
import pytest
from worlds import expert_world

import rewardlearn as rl
from rewardlearn.algorithms import MaxEntIRL, maxent_log_likelihood


def finite_difference(f, w, eps=1e-6):
    return np.array([(f(w + eps * e) - f(w - eps * e)) / (2 * eps) for e in np.eye(len(w))])


@pytest.mark.parametrize(
    ("horizon", "slip", "reward_kind"),
    [(None, 0.0, "state"), (30, 0.0, "state"), (None, 0.3, "state"), (30, 0.3, "state-action")],
)
def test_gradient_matches_finite_differences(horizon, slip, reward_kind):
    mdp, _, demos = expert_world(0, slip=slip)
    if reward_kind == "state-action":
        features = np.random.default_rng(0).normal(size=(mdp.n_states, mdp.n_actions, 3))
        mdp = rl.envs.TabularMDP(mdp.transitions, features, gamma=mdp.gamma, initial=mdp.initial)
    w = np.random.default_rng(1).normal(size=mdp.n_features)
    objective = maxent_log_likelihood(mdp, demos, w, horizon=horizon, l2=0.3)

    def value(x):
        return maxent_log_likelihood(mdp, demos, x, horizon=horizon, l2=0.3).value

    np.testing.assert_allclose(objective.gradient, finite_difference(value, w), atol=1e-6)


def test_log_likelihood_is_the_discounted_log_probability_of_the_actions():
    mdp, _, demos = expert_world(1)
    w = np.random.default_rng(2).normal(size=8)
    soft = rl.planning.soft_value_iteration(mdp, mdp.reward(w), tol=1e-12)
    expected = np.mean(
        [
            np.sum(mdp.gamma ** np.arange(len(d)) * np.log(soft.policy[d.states, d.actions]))
            for d in demos
        ]
    )
    assert maxent_log_likelihood(mdp, demos, w).value == pytest.approx(expected, rel=1e-9)


def test_matches_the_demonstrators_feature_expectations():
    mdp, _, demos = expert_world(2)
    irl = MaxEntIRL(horizon=30, tol=1e-9, max_iter=500).fit(mdp, demos)
    starts = np.bincount([d.states[0] for d in demos], minlength=mdp.n_states) / len(demos)
    model = rl.planning.feature_expectations(
        mdp, rl.planning.occupancy(mdp, irl.soft_policy_, horizon=30, initial=starts)
    )
    np.testing.assert_allclose(model, rl.data.feature_counts(mdp, demos), atol=1e-3)


def test_recovers_a_reward_whose_optimal_policy_is_near_optimal():
    scores = []
    for seed in range(5):
        mdp, reward, demos = expert_world(seed)
        irl = MaxEntIRL().fit(mdp, demos)
        scores.append(rl.metrics.nevd(mdp, irl.policy_, reward))
        assert irl.reward_.shape == (64,) and irl.weights_.shape == (8,)
        np.testing.assert_allclose(irl.soft_policy_.sum(axis=1), 1.0)
    assert np.mean(scores) <= 0.05


def test_tabular_reward_with_a_prior():
    mdp, reward, demos = expert_world(3)
    irl = MaxEntIRL(reward="tabular", l2=0.1).fit(mdp, demos)
    assert irl.weights_.shape == (64,)
    assert rl.metrics.nevd(mdp, irl.policy_, reward) <= 0.2


def test_adam_reaches_the_same_optimum():
    mdp, _, demos = expert_world(4)
    lbfgs = MaxEntIRL(l2=0.1).fit(mdp, demos)
    adam = MaxEntIRL(l2=0.1, optimiser="adam", lr=0.05, max_iter=3000, tol=1e-5).fit(mdp, demos)
    np.testing.assert_allclose(adam.weights_, lbfgs.weights_, atol=1e-3)


def test_bad_input():
    mdp, _, demos = expert_world(0)
    with pytest.raises(ValueError, match="at least one trajectory"):
        MaxEntIRL().fit(mdp, [])
    with pytest.raises(ValueError, match="state index outside"):
        MaxEntIRL().fit(mdp, [rl.data.Trajectory([70], [0])])
    with pytest.raises(ValueError, match="more than the horizon 10"):
        MaxEntIRL(horizon=10).fit(mdp, demos)
    with pytest.raises(ValueError, match="reward: expected one of"):
        MaxEntIRL(reward="neural").fit(mdp, demos)
    with pytest.raises(ValueError, match="optimiser: expected one of"):
        MaxEntIRL(optimiser="sgd").fit(mdp, demos)
    assert "MaxEntIRL(horizon=None" in repr(MaxEntIRL())

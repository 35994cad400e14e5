import numpy as np
import pytest
from worlds import expert_world

import rewardlearn as rl
from rewardlearn.algorithms import Apprenticeship


@pytest.mark.parametrize("method", ["projection", "max_margin"])
def test_best_feature_matching_reward_is_near_optimal(method):
    scores = []
    for seed in range(5):
        mdp, reward, demos = expert_world(seed)
        learner = Apprenticeship(method=method, random_state=seed).fit(mdp, demos)
        scores.append(rl.metrics.nevd(mdp, learner.policy_, reward))
        # the closest mixture is at least as close as the best single policy
        mixture = learner.mixture_weights_ @ learner.feature_expectations_
        gaps = np.linalg.norm(
            learner.feature_expectations_ - learner.expert_feature_expectations_, axis=1
        )
        assert np.linalg.norm(mixture - learner.expert_feature_expectations_) <= gaps.min() + 1e-9
        assert learner.mixture_weights_.sum() == pytest.approx(1.0)
    assert np.mean(scores) <= 0.05


def test_projection_margins_never_grow():
    mdp, _, demos = expert_world(1)
    learner = Apprenticeship(method="projection", max_iter=40, random_state=0).fit(mdp, demos)
    assert np.all(np.diff(learner.margins_) <= 1e-12)


def test_max_margin_matches_an_optimal_expert_exactly():
    mdp = rl.envs.feature_gridworld(5, 4, gamma=0.9, rng=2)
    reward = mdp.reward(mdp.true_weights)
    expert = rl.planning.value_iteration(mdp, reward, horizon=10).policy
    # one demonstration from every start state: mu_E is the expert's exact expectation
    demos = []
    for start in range(mdp.n_states):
        demos += rl.data.rollouts(mdp.replace(initial=start), expert, 1, 10, rng=start)
    learner = Apprenticeship(method="max_margin", epsilon=1e-6, random_state=0).fit(mdp, demos)
    assert learner.margins_[-1] <= 1e-6
    mixture = learner.mixture_weights_ @ learner.feature_expectations_
    np.testing.assert_allclose(mixture, learner.expert_feature_expectations_, atol=1e-3)
    assert rl.metrics.nevd(mdp, learner.policy_, reward) < 0.05


def test_bad_method():
    mdp, _, demos = expert_world(0)
    with pytest.raises(ValueError, match="method: expected one of"):
        Apprenticeship(method="boosting").fit(mdp, demos)


def test_projection_stops_when_it_stalls():
    mdp = rl.envs.random_mdp(6, 1, 3, branching=2, rng=0)  # one action: one policy only
    demos = rl.data.rollouts(mdp, np.ones((6, 1)), 5, 8, rng=0)
    learner = Apprenticeship(max_iter=5).fit(mdp, demos)
    assert len(learner.policies_) < 5 and np.all(np.isfinite(learner.weights_))

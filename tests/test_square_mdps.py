"""MDPs with as many actions as states: a 2-D reward (S, S) reads two ways and is refused.

Everything that plans on a reward it computed itself (estimators, feedback, metrics,
teaching) must never meet that refusal on such an MDP, and must get the same answers as on
a relabelled copy where the reading is unambiguous.
"""

import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn.algorithms import (
    LPIRL,
    Apprenticeship,
    BayesianIRL,
    MaxEntIRL,
    MaxMarginPlanning,
)
from rewardlearn.envs.shapes import batch_of_one, unambiguous_batch
from rewardlearn.feedback import Critique, Demonstration, ProxyReward, StateActionDemonstration
from rewardlearn.testing import check_feedback

S = A = 4


def square_mdp(horizon=None, *, state_action=True):
    """4 states, 4 actions (action a moves to state a with probability 0.8)."""
    rng = np.random.default_rng(0)
    P = np.full((S, A, S), 0.2 / (S - 1))
    P[:, np.arange(A), np.arange(S)] = 0.8
    features = rng.normal(size=(S, A, 3) if state_action else (S, 3))
    return rl.envs.TabularMDP(
        P, features, gamma=0.9 if horizon is None else 1.0,
        initial=np.full(S, 1 / S), horizon=horizon, true_weights=np.array([1.0, -0.5, 0.3]),
    )  # fmt: skip


PLANNERS = {
    "value_iteration": lambda mdp, r: rl.planning.value_iteration(mdp, r).V,
    "soft_value_iteration": lambda mdp, r: rl.planning.soft_value_iteration(mdp, r).V,
    "policy_evaluation": lambda mdp, r: rl.planning.policy_evaluation(
        mdp, np.full((S, A), 1 / A), r
    ),
    "boltzmann_policy": lambda mdp, r: rl.planning.boltzmann_policy(mdp, r, beta=2.0),
    "trajectory_returns": lambda mdp, r: rl.data.trajectory_returns(
        mdp, rl.data.rollouts(mdp, np.full((S, A), 1 / A), 3, 5, rng=0), r
    ),
}


@pytest.mark.parametrize("planner", sorted(PLANNERS))
def test_a_square_reward_is_refused_with_both_spellings(planner):
    mdp = square_mdp()
    with pytest.raises(ValueError, match=r"reward: shape \(4, 4\) is ambiguous.*\(1, S, A\).*"
                       r"\(n, S, 1\)"):  # fmt: skip
        PLANNERS[planner](mdp, np.ones((S, S)))


@pytest.mark.parametrize("planner", sorted(PLANNERS))
def test_the_two_spellings_give_the_two_readings(planner):
    mdp = square_mdp()
    R = np.random.default_rng(1).normal(size=(S, S))
    run = PLANNERS[planner]
    one = run(mdp, R[None])  # one state-action reward, as a batch of one
    batch = run(mdp, R[:, :, None])  # four state rewards
    np.testing.assert_allclose(one[0], run(mdp, np.stack([R, R]))[1])
    for i in range(S):
        np.testing.assert_allclose(batch[i], run(mdp, R[i]))
    assert not np.allclose(one[0], batch[0])


def test_internal_helpers_read_unambiguously():
    mdp = square_mdp()
    R = np.arange(S * A, dtype=float).reshape(S, A)
    assert batch_of_one(mdp, R).shape == (1, S, A)
    assert batch_of_one(mdp, R[:, 0]).shape == (1, S, 1)
    assert unambiguous_batch(mdp, R).shape == (S, S, 1)
    V = rl.planning.value_iteration(mdp, batch_of_one(mdp, R[:, 0])).V[0]
    np.testing.assert_allclose(V, rl.planning.value_iteration(mdp, R[:, 0]).V)


ESTIMATORS = {
    "LPIRL": lambda: LPIRL(),
    "Apprenticeship": lambda: Apprenticeship(max_iter=5, random_state=0),
    "BayesianIRL": lambda: BayesianIRL(n_samples=30, burn_in=5, random_state=0),
    "MaxEntIRL": lambda: MaxEntIRL(max_iter=10),
    "MaxMarginPlanning": lambda: MaxMarginPlanning(max_iter=5),
}
INFINITE_HORIZON_ONLY = ("LPIRL", "BayesianIRL")


@pytest.mark.parametrize(
    ("name", "horizon"),
    [
        (name, horizon)
        for name in ESTIMATORS
        for horizon in (None, 5)
        if horizon is None or name not in INFINITE_HORIZON_ONLY
    ],
)
def test_estimators_fit_square_mdps(name, horizon):
    make = ESTIMATORS[name]
    mdp = square_mdp(horizon, state_action=make().__class__ is not LPIRL)
    one = batch_of_one(mdp, mdp.reward(mdp.true_weights))
    expert = rl.planning.boltzmann_policy(mdp, one, beta=5.0, horizon=horizon)[0]
    demos = rl.data.rollouts(mdp, expert, 6, horizon or 6, rng=0)
    learner = make().fit(mdp, demos)
    assert learner.reward_.shape == ((S, A) if mdp.features.ndim == 3 else (S,))
    policy = learner.policy_
    assert policy.shape[-2:] == (S, A)
    np.testing.assert_allclose(policy.sum(axis=-1), 1.0)


def test_feedback_on_square_mdps_passes_check_feedback():
    mdp = square_mdp()
    one = batch_of_one(mdp, mdp.reward(mdp.true_weights))
    expert = rl.planning.boltzmann_policy(mdp, one, beta=5.0)[0]
    demos = rl.data.rollouts(mdp, expert, 3, 5, rng=0)
    items = [
        Demonstration(mdp, demos),
        StateActionDemonstration(mdp, demos, beta=2.0),
        ProxyReward(mdp, np.eye(3), 0),
        Critique(mdp, [0, 1, 2], [3, 2, 1], [True, False, True]),
    ]
    for seed, item in enumerate(items):
        check_feedback(item, rng=seed)


def test_metrics_and_teaching_on_square_mdps():
    mdp = square_mdp()
    one = batch_of_one(mdp, mdp.reward(mdp.true_weights))
    demos = rl.data.rollouts(mdp, np.full((S, A), 1 / A), 4, 5, rng=0)
    correlation = rl.metrics.return_correlation(mdp, demos, one, one)
    np.testing.assert_allclose(correlation, [1.0])
    samples = np.random.default_rng(0).normal(size=(20, 3))
    result = rl.teaching.demonstration_sufficiency(mdp, samples, mdp.true_weights)
    assert np.all(np.isfinite(result.losses)) and np.all(result.losses >= -1e-9)

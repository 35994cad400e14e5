import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rewardlearn as rl
from rewardlearn.algorithms import maxent_log_likelihood
from rewardlearn.feedback import (
    Choice,
    Comparison,
    Correction,
    CreditAssignment,
    Critique,
    Demonstration,
    EStop,
    Improvement,
    InitialState,
    MetaChoice,
    ProxyReward,
    Ranking,
    RewardPunish,
    SampledDemonstration,
    StateActionDemonstration,
    WeakComparison,
)


def small_world():
    mdp = rl.envs.feature_gridworld(3, 3, gamma=0.9, slip=0.1, rng=0)
    demos = rl.data.rollouts(mdp, np.full((9, 5), 0.2), 3, 5, rng=0)
    return mdp, demos


def make(kind, rng, m, K, d):
    options = rng.normal(size=(m, K, d))
    beta = float(rng.uniform(0.2, 5.0))
    if kind == "choice":
        return Choice(options, rng.integers(K, size=m), beta=beta)
    if kind in ("bradley_terry", "thurstone"):
        return Comparison(options[:, :2], rng.integers(2, size=m), beta=beta, model=kind)
    if kind == "weak":
        return WeakComparison(options[:, :2], rng.integers(3, size=m), beta=beta, tie=0.5)
    if kind == "ranking":
        k = int(rng.integers(1, K + 1))
        return Ranking(options, np.array([rng.permutation(K)[:k] for _ in range(m)]), beta=beta)
    if kind == "improvement":
        return Improvement(options[:, 0], options[:, 1], beta=beta)
    if kind == "correction":
        return Correction(options[0, 0], options[0, 1], rng.normal(size=(3, d)), beta=beta)
    if kind == "estop":
        return EStop(rng.normal(size=(K + 2, d)), int(rng.integers(K + 2)), beta=beta)
    if kind == "reward_punish":
        return RewardPunish(options[:, 0], options[0, 1], rng.random(m) < 0.5, beta=beta)
    if kind == "credit":
        return CreditAssignment(rng.normal(size=(K + 3, d)), 1, 3, beta=beta)
    if kind == "meta":
        return MetaChoice(options[0], int(rng.integers(K)), beta=beta)
    if kind == "sampled_demonstration":
        return SampledDemonstration(options[:, 0], rng.normal(size=(4, d)), beta=beta)
    mdp, demos = small_world()
    if kind == "demonstration":
        return Demonstration(mdp, demos, beta=beta)
    if kind == "state_action":
        return StateActionDemonstration(mdp, demos, beta=beta)
    if kind == "initial_state":
        return InitialState(mdp, rng.integers(9, size=m), beta=beta)
    if kind == "proxy":
        return ProxyReward(mdp, rng.normal(size=(K, d)), int(rng.integers(K)), beta=beta)
    states, actions = rng.integers(9, size=m), rng.integers(5, size=m)
    return Critique(mdp, states, actions, rng.random(m) < 0.5, beta=beta)


KINDS = [
    "choice", "bradley_terry", "thurstone", "weak", "ranking", "demonstration", "state_action",
    "improvement", "correction", "estop", "reward_punish", "credit", "initial_state", "proxy",
    "critique", "meta", "sampled_demonstration",
]  # fmt: skip


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(KINDS), st.integers(0, 10_000), st.integers(1, 4), st.integers(2, 4))
def test_probabilities_over_the_choice_set_sum_to_one(kind, seed, m, K):
    rng = np.random.default_rng(seed)
    feedback = make(kind, rng, m, K, 3)
    W = rng.normal(size=(5, feedback.n_features)) * 2
    probabilities = np.exp(feedback.choice_log_probabilities(W))
    np.testing.assert_allclose(probabilities.sum(axis=-1), 1.0, atol=1e-9)
    assert feedback.log_likelihood(W).shape == (5,)
    assert np.all(feedback.log_likelihood(W) <= 1e-12)
    assert isinstance(feedback.log_likelihood(W[0]), float)


@pytest.mark.parametrize("kind", ["choice", "bradley_terry", "thurstone", "weak"])
def test_likelihood_is_the_probability_of_the_chosen_options(kind):
    rng = np.random.default_rng(0)
    feedback = make(kind, rng, 6, 3, 4)
    W = rng.normal(size=(7, 4))
    table = feedback.choice_log_probabilities(W)
    expected = np.take_along_axis(table, feedback.chosen[None, :, None], axis=2)[..., 0].sum(axis=1)
    np.testing.assert_allclose(feedback.log_likelihood(W), expected)


def test_ranking_is_a_chain_of_luce_choices():
    rng = np.random.default_rng(1)
    options = rng.normal(size=(4, 3))  # a, b, c, d
    W = rng.normal(size=(5, 3))
    ranking = Ranking(options, [2, 0, 3, 1], beta=1.5)
    first = Choice(options, 2, beta=1.5)
    second = Choice(options[[0, 1, 3]], 0, beta=1.5)
    third = Choice(options[[1, 3]], 1, beta=1.5)
    np.testing.assert_allclose(
        ranking.log_likelihood(W),
        first.log_likelihood(W) + second.log_likelihood(W) + third.log_likelihood(W),
    )
    # a top-2 ranking stops after two choices
    top_two = Ranking(options, [2, 0], beta=1.5)
    np.testing.assert_allclose(
        top_two.log_likelihood(W), first.log_likelihood(W) + second.log_likelihood(W)
    )


def test_bradley_terry_is_the_two_option_choice_and_thurstone_is_probit():
    from scipy.stats import norm

    rng = np.random.default_rng(2)
    options = rng.normal(size=(10, 2, 3))
    chosen = rng.integers(2, size=10)
    W = rng.normal(size=(4, 3))
    bt = Comparison(options, chosen, beta=2.0)
    np.testing.assert_allclose(
        bt.log_likelihood(W), Choice(options, chosen, beta=2.0).log_likelihood(W)
    )
    thurstone = Comparison(options, chosen, beta=2.0, model="thurstone")
    margin = 2.0 * np.einsum("nd,md->nm", W, options[:, 0] - options[:, 1])
    expected = np.log(norm.cdf(np.where(chosen == 0, margin, -margin))).sum(axis=1)
    np.testing.assert_allclose(thurstone.log_likelihood(W), expected)


def test_weak_comparison_is_davidsons_model():
    options = np.array([[[1.0, 0.0], [0.0, 1.0]]])
    w = np.array([0.3, -0.2])
    r_a, r_b = options[0] @ w
    nu = 0.7
    weak = WeakComparison(options, [2], tie=nu)
    denominator = np.exp(r_a) + np.exp(r_b) + nu * np.exp((r_a + r_b) / 2)
    assert np.exp(weak.log_likelihood(w)) == pytest.approx(
        nu * np.exp((r_a + r_b) / 2) / denominator
    )


def test_demonstration_likelihood_is_the_maxent_likelihood():
    mdp, demos = small_world()
    W = np.random.default_rng(3).normal(size=(4, mdp.n_features))
    values = Demonstration(mdp, demos).log_likelihood(W)
    for w, value in zip(W, values, strict=True):
        assert value == pytest.approx(
            len(demos) * maxent_log_likelihood(mdp, demos, w).value, rel=1e-8
        )


def test_bad_input_names_the_argument():
    options = np.zeros((3, 2, 4))
    with pytest.raises(ValueError, match="chosen: answer 1 picks option 5"):
        Comparison(options, [0, 5, 1])
    with pytest.raises(ValueError, match="model: expected one of"):
        Comparison(options, [0, 1, 1], model="logit")
    with pytest.raises(ValueError, match="beta: expected a positive rationality"):
        Choice(options, [0, 1, 1], beta=0)
    with pytest.raises(ValueError, match="tie: expected a positive"):
        WeakComparison(options, [0, 2, 1], tie=0.0)
    with pytest.raises(ValueError, match="lists each option at most once"):
        Ranking(np.zeros((3, 4)), [0, 0])
    with pytest.raises(ValueError, match="W: expected 4 weights per row"):
        Comparison(options, [0, 1, 1]).log_likelihood(np.zeros(3))
    with pytest.raises(ValueError, match="options: expected 2 options per answer"):
        Comparison(np.zeros((3, 3, 4)), [0, 1, 1])
    with pytest.raises(ValueError, match="has not been answered yet"):
        Comparison(options).log_likelihood(np.zeros(4))


def test_estop_grounds_to_prefixes_that_stay_put():
    phi = np.array([[1.0, 0.0], [0.0, 1.0], [2.0, 0.0]])
    stop = EStop(phi, 1)
    np.testing.assert_allclose(
        stop.choice.options[0],
        [[3.0, 0.0], [1.0, 2.0], [3.0, 1.0]],  # stop at 0, stop at 1, never stopped
    )
    assert stop.choice.chosen[0] == 1
    assert EStop(phi, None).choice.chosen[0] == EStop(phi, 2).choice.chosen[0] == 2
    with pytest.raises(ValueError, match=r"stop: expected a step in \[0, 3\)"):
        EStop(phi, 3)


def test_credit_assignment_and_reward_punish_options():
    phi = np.arange(10.0).reshape(5, 2)
    credit = CreditAssignment(phi, 2, 2)
    np.testing.assert_allclose(credit.choice.options[0], [phi[i] + phi[i + 1] for i in range(4)])
    verdict = RewardPunish([[1.0, 0.0], [0.0, 1.0]], [0.5, 0.5], [True, False])
    np.testing.assert_array_equal(verdict.choice.chosen, [0, 1])


def test_initial_state_prefers_valuable_starts_and_proxy_reward_recovers_the_designer():
    mdp, _ = small_world()
    w = mdp.true_weights
    V = rl.planning.value_iteration(mdp, mdp.reward(w)).V
    best, worst = int(V.argmax()), int(V.argmin())
    assert InitialState(mdp, best).log_likelihood(w) > InitialState(mdp, worst).log_likelihood(w)
    # inverse reward design: the proxy the designer chose makes the truth more likely than its
    # opposite
    proxies = np.stack([w, -w, np.roll(w, 1)])
    chosen = ProxyReward(mdp, proxies, 0, beta=5.0)
    assert chosen.log_likelihood(w) > chosen.log_likelihood(-w)


def test_planning_based_feedback_needs_a_discounted_world():
    finite = rl.envs.random_mdp(6, 3, 3, gamma=0.9, horizon=4, rng=0)
    with pytest.raises(ValueError, match="Critique uses Q\\* of a discounted"):
        Critique(finite, [0], [0], [True])
    with pytest.raises(ValueError, match="InitialState uses V\\* of a discounted"):
        InitialState(finite, [0])


def test_critique_marks():
    mdp, _ = small_world()
    w = mdp.true_weights
    optimal = rl.planning.value_iteration(mdp, mdp.reward(w)).policy.argmax(axis=1)
    wrong = (optimal + 1) % 5
    states = np.arange(9)
    good = Critique(mdp, states, optimal, np.ones(9, bool), beta=5.0)
    bad = Critique(mdp, states, wrong, np.zeros(9, bool), beta=5.0)
    assert good.log_likelihood(w) > good.log_likelihood(-w)
    assert bad.log_likelihood(w) > bad.log_likelihood(-w)


def test_sampled_demonstrations_approach_the_exact_choice_set():
    # a world small enough to list every trajectory: the exact MaxEnt choice set
    mdp = rl.envs.feature_gridworld(2, 2, gamma=1.0, horizon=2, rng=0)
    mdp = mdp.replace(initial=0)
    uniform = np.full((4, 5), 0.2)
    many = rl.data.rollouts(mdp, uniform, 4000, rng=0)
    features = rl.data.trajectory_features(mdp, many)
    demo = many[0]
    sampled = SampledDemonstration(features[0], features[1:])
    w = mdp.true_weights
    # 25 action sequences, drawn uniformly: the sampled normaliser is 4000/25 times the exact
    exact = Demonstration(mdp, [demo]).log_likelihood(w)
    assert sampled.log_likelihood(w) - np.log(1 / 4000) == pytest.approx(
        exact - np.log(1 / 25), abs=0.15
    )

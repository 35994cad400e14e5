"""Bad arguments to the feedback types fail with a ValueError or TypeError naming them."""

import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn.data import Trajectory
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
    action_counts,
    boltzmann_log_likelihood,
    log_softmax_choice,
)

MDP = rl.envs.feature_gridworld(3, 3, gamma=0.9, slip=0.1, rng=0)
D = MDP.n_features
DEMOS = rl.data.rollouts(MDP, np.full((9, 5), 0.2), 2, 4, rng=0)
PHI = np.arange(12.0).reshape(4, 3) / 10


def every_feedback():
    """One item of every type, all with D features."""
    options = np.random.default_rng(0).normal(size=(2, 3, D))
    return {
        "Choice": Choice(options, [0, 2]),
        "Comparison": Comparison(options[:, :2], [0, 1]),
        "Thurstone": Comparison(options[:, :2], [0, 1], model="thurstone"),
        "WeakComparison": WeakComparison(options[:, :2], [2, 1]),
        "Ranking": Ranking(options, [[0, 1], [2, 0]]),
        "Improvement": Improvement(options[:, 0], options[:, 1]),
        "Correction": Correction(options[0, 0], options[0, 1], options[1]),
        "EStop": EStop(PHI, 1),
        "RewardPunish": RewardPunish(options[:, 0], options[0, 1], [True, False]),
        "CreditAssignment": CreditAssignment(PHI, 1, 2),
        "MetaChoice": MetaChoice(options[0], 1),
        "SampledDemonstration": SampledDemonstration(options[:, 0], options[1]),
        "InitialState": InitialState(MDP, [0, 4]),
        "ProxyReward": ProxyReward(MDP, np.eye(D), 1),
        "Critique": Critique(MDP, [0, 1], [2, 3], [True, False]),
        "Demonstration": Demonstration(MDP, DEMOS),
        "StateActionDemonstration": StateActionDemonstration(MDP, DEMOS),
    }


FEEDBACK = every_feedback()


@pytest.mark.parametrize("name", sorted(FEEDBACK))
def test_an_empty_batch_of_weights_gives_an_empty_likelihood(name):
    item = FEEDBACK[name]
    values = item.log_likelihood(np.zeros((0, D)))
    assert values.shape == (0,)
    assert item.choice_log_probabilities(np.zeros((0, D))).shape[0] == 0


@pytest.mark.parametrize("name", sorted(FEEDBACK))
@pytest.mark.parametrize(
    "W",
    [np.zeros(D + 1), np.zeros((2, D - 1)), np.full(D, np.nan), np.zeros((1, 1, D)), "x", None],
    ids=["wrong-d", "wrong-d-batch", "nan", "3-d", "str", "none"],
)
def test_log_likelihood_names_bad_weights(name, W):
    with pytest.raises((ValueError, TypeError), match=r"^W: "):
        FEEDBACK[name].log_likelihood(W)


def test_a_single_weight_vector_gives_a_float():
    for item in FEEDBACK.values():
        assert isinstance(item.log_likelihood(np.ones(D) / 3), float)


@pytest.mark.parametrize(
    ("make", "name"),
    [
        # indices must be integers in range: no truncated floats, no wrapped negatives
        (lambda: Critique(MDP, [1.7], [0], [True]), "states"),
        (lambda: Critique(MDP, [1], [0.9], [True]), "actions"),
        (lambda: Critique(MDP, [-1], [0], [True]), "states"),
        (lambda: Critique(MDP, [1], [5], [True]), "actions"),
        (lambda: Critique(MDP, [1], [0], ["no"]), "good"),
        (lambda: Critique(MDP, [1], [0], [1]), "good"),
        (lambda: Critique(MDP, [1, 2], [0], [True, False]), "actions"),
        (lambda: Critique(MDP, [1, 2], [0, 1], [True]), "good"),
        (lambda: Critique(MDP, [], [], []), "states"),
        (lambda: Critique(MDP, [[0, 1], [2]], [0], [True]), "states"),
        (lambda: Critique(None, [0], [0], [True]), "mdp"),
        (lambda: Critique("grid", [0], [0], [True]), "mdp"),
        (lambda: RewardPunish(np.ones((1, D)), np.zeros(D), ["no"]), "rewarded"),
        (lambda: RewardPunish(np.ones((2, D)), np.zeros((3, D)), [True, False]), "baseline"),
        (lambda: RewardPunish(np.ones((2, D)), np.zeros(D + 1), [True, False]), "baseline"),
        (lambda: RewardPunish(np.ones((2, D)), np.zeros(D), [True]), "rewarded"),
        (lambda: InitialState(MDP, [-1], candidates=[-1, 0]), "candidates"),
        (lambda: InitialState(MDP, [-1]), "chosen"),
        (lambda: InitialState(MDP, [1.0]), "chosen"),
        (lambda: InitialState(MDP, [9]), "chosen"),
        (lambda: InitialState(MDP, [3], candidates=[0, 1]), "chosen"),
        (lambda: InitialState(MDP, [0], candidates=[]), "candidates"),
        (lambda: InitialState(MDP, []), "chosen"),
        (lambda: InitialState(MDP, [0], candidates=[0.5]), "candidates"),
        (lambda: InitialState(None, [0]), "mdp"),
        # shapes that numpy would otherwise fail to broadcast
        (lambda: SampledDemonstration(np.ones((2, D)), np.zeros((3, 4, D))), "alternatives"),
        (lambda: SampledDemonstration(np.ones((2, D)), np.zeros((4, D + 1))), "alternatives"),
        (lambda: SampledDemonstration(np.ones((2, D)), np.zeros((0, D))), "alternatives"),
        (lambda: Correction(np.ones(D), np.ones(D + 1), np.ones((2, D))), "original"),
        (lambda: Correction(np.ones(D), np.ones(D), np.ones((2, D + 1))), "alternatives"),
        (lambda: Correction(np.ones((2, D)), np.ones(D), np.ones((2, D))), "corrected"),
        (lambda: Improvement(np.ones((2, D)), np.ones((3, D))), "original"),
        (lambda: Improvement(np.ones((2, D)), np.ones((2, D + 1))), "original"),
        # steps and segments
        (lambda: EStop(PHI, 1.5), "stop"),
        (lambda: EStop(PHI, True), "stop"),
        (lambda: EStop(PHI, -1), "stop"),
        (lambda: EStop(PHI[:1], None), "step_features"),
        (lambda: CreditAssignment(PHI, 1.5, 2), "start"),
        (lambda: CreditAssignment(PHI, -1, 2), "start"),
        (lambda: CreditAssignment(PHI, 3, 2), "start"),
        (lambda: CreditAssignment(PHI, 0, 2.0), "length"),
        (lambda: CreditAssignment(PHI, 0, 4), "length"),
        (lambda: CreditAssignment(PHI, 0, 0), "length"),
        (lambda: MetaChoice(PHI, 1.0), "chosen"),
        (lambda: MetaChoice(PHI, -1), "chosen"),
        (lambda: MetaChoice(PHI[:1], 0), "groundings"),
        (lambda: ProxyReward(MDP, np.eye(D), -1), "chosen"),
        (lambda: ProxyReward(MDP, np.eye(D), 0.0), "chosen"),
        (lambda: ProxyReward(MDP, np.ones((2, D + 1)), 0), "proxies"),
        (lambda: ProxyReward(None, np.eye(D), 0), "mdp"),
        # choices
        (lambda: Choice(np.ones((2, 3, D)), [True, False]), "chosen"),
        (lambda: Choice(np.ones((2, 3, D)), [0.0, 1.0]), "chosen"),
        (lambda: Choice(np.ones((2, 3, D)), [-1, 0]), "chosen"),
        (lambda: Choice(np.ones((2, 3, D)), "01"), "chosen"),
        (lambda: Choice(np.ones((2, 1, D))), "options"),
        (lambda: Choice(np.ones((2, 3, D)), [[0, 1], [2]]), "chosen"),
        (lambda: Comparison(np.ones((2, 2, D)), model=["thurstone"]), "model"),
        (lambda: Ranking(np.ones((2, 3, D)), [[0, 1], [2]]), "chosen"),
        (lambda: Ranking(np.ones((2, 3, D)), [[0.0, 1.0], [2.0, 0.0]]), "chosen"),
        (lambda: Ranking(np.ones((1, 3, D)), [[-1, 0]]), "chosen"),
        (lambda: Ranking(np.ones((0, 3, D)), np.zeros((0, 2), int) - 1), None),
        # demonstrations
        (lambda: Demonstration(None, DEMOS), "mdp"),
        (lambda: Demonstration(MDP, None), "trajectories"),
        (lambda: Demonstration(MDP, DEMOS[0]), "trajectories"),
        (lambda: Demonstration(MDP, [Trajectory(np.array([0, 1]), np.array([0.5, 1.0]))]), "traj"),
        (lambda: Demonstration(MDP, DEMOS, horizon=2.5), "horizon"),
        (lambda: StateActionDemonstration(MDP, DEMOS, tol="1e-8"), "tol"),
        (lambda: StateActionDemonstration(MDP, DEMOS, tol=0.0), "tol"),
        (lambda: StateActionDemonstration("grid", DEMOS), "mdp"),
        (lambda: action_counts(None, DEMOS), "mdp"),
        (lambda: action_counts(MDP, [Trajectory(np.array([0]), np.array([True]))]), "demo"),
    ],
)
def test_bad_constructor_arguments_are_named(make, name):
    if name is None:  # an empty ranking set is valid
        assert len(make()) == 0
        return
    with pytest.raises((ValueError, TypeError), match=rf"^{name}"):
        make()


@pytest.mark.parametrize(
    "make",
    [
        lambda beta: Choice(np.ones((1, 2, D)), [0], beta=beta),
        lambda beta: Ranking(np.ones((1, 3, D)), [[0, 1]], beta=beta),
        lambda beta: EStop(PHI, 1, beta=beta),
        lambda beta: Critique(MDP, [0], [0], [True], beta=beta),
        lambda beta: InitialState(MDP, [0], beta=beta),
        lambda beta: Demonstration(MDP, DEMOS, beta=beta),
        lambda beta: StateActionDemonstration(MDP, DEMOS, beta=beta),
        lambda beta: boltzmann_log_likelihood(np.zeros((1, 9, 5)), np.ones((9, 5)), beta),
    ],
)
@pytest.mark.parametrize("beta", [0, -1.0, np.nan, np.inf, "2", True, None, [1.0]])
def test_rationality_must_be_a_positive_finite_number(make, beta):
    with pytest.raises(ValueError, match=r"^beta: expected a positive rationality"):
        make(beta)


@pytest.mark.parametrize("tie", [0, np.inf, "1", True, None])
def test_tie_must_be_a_positive_finite_number(tie):
    with pytest.raises(ValueError, match=r"^tie: expected a positive"):
        WeakComparison(np.ones((1, 2, D)), [2], tie=tie)


def test_empty_answer_sets_are_valid_and_score_zero():
    W = np.ones((2, D))
    for item in (
        Choice(np.ones((0, 3, D)), []),
        Improvement(np.ones((0, D)), np.ones((0, D))),
        RewardPunish(np.ones((0, D)), np.ones(D), []),
    ):
        np.testing.assert_array_equal(item.log_likelihood(W), [0.0, 0.0])


def test_integer_arrays_of_any_width_are_accepted():
    item = Critique(MDP, np.array([1], np.uint8), np.array([2], np.int32), np.array([True]))
    assert item.states.dtype == item.actions.dtype == np.int64
    assert EStop(PHI, np.int64(2)).stop == 2


def test_boltzmann_log_likelihood_checks_its_arrays():
    Q = np.zeros((2, 9, 5))
    with pytest.raises(ValueError, match=r"^counts: expected shape"):
        boltzmann_log_likelihood(Q, np.ones((9, 4)), 1.0)
    with pytest.raises(ValueError, match=r"^Q: expected an array with 3"):
        boltzmann_log_likelihood(Q[0], np.ones((9, 5)), 1.0)
    with pytest.raises(ValueError, match=r"^Q: entries must be finite"):
        boltzmann_log_likelihood(np.full((2, 9, 5), np.nan), np.ones((9, 5)), 1.0)
    with pytest.raises(ValueError, match=r"^counts: entries must be finite"):
        boltzmann_log_likelihood(Q, np.full((9, 5), np.inf), 1.0)
    with pytest.raises(ValueError, match=r"^counts: expected non-negative"):
        boltzmann_log_likelihood(Q, -np.ones((9, 5)), 1.0)
    assert boltzmann_log_likelihood(Q, np.ones((9, 5)), 1.0).shape == (2,)


def test_log_softmax_choice_checks_its_indices():
    utilities = np.zeros((1, 2, 3))
    with pytest.raises(ValueError, match=r"^chosen: answer 0 picks option 5"):
        log_softmax_choice(utilities, np.array([5, 0]))
    with pytest.raises(ValueError, match=r"^chosen: expected 2 integer"):
        log_softmax_choice(utilities, np.array([-0.5, 0.0]))
    with pytest.raises(ValueError, match=r"^utilities: expected an array with 3"):
        log_softmax_choice(utilities[0], np.array([0]))
    np.testing.assert_allclose(log_softmax_choice(utilities, [0, 2]), np.log([[1 / 3, 1 / 3]]))


def test_torch_likelihoods_check_the_returns():
    torch = pytest.importorskip("torch")
    for item in (FEEDBACK["Choice"], FEEDBACK["Comparison"], FEEDBACK["Ranking"]):
        with pytest.raises(ValueError, match=r"^returns: expected shape"):
            item.torch_log_likelihood(torch.zeros(5, 2))
        with pytest.raises(TypeError, match=r"^returns: expected a torch tensor"):
            item.torch_log_likelihood(np.zeros(item.options.shape[:2]))

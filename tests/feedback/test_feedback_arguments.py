"""Bad arguments to the feedback types fail with a ValueError or TypeError naming them."""

import json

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
    feedback_metadata,
    load_feedback,
    log_softmax_choice,
    save_feedback,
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


HEADER = json.dumps({"format": "rewardlearn.feedback", "version": 1})


def write(tmp_path, *records, raw=None):
    path = tmp_path / "answers.jsonl"
    lines = [HEADER, *(json.dumps(record) for record in records)]
    path.write_bytes(("\n".join(lines) + "\n").encode() if raw is None else raw)
    return path


def test_line_separators_inside_strings_do_not_split_records(tmp_path):
    path = tmp_path / "answers.jsonl"
    header = {"format": "rewardlearn.feedback", "version": 1, "metadata": {"who": "a\u2028b\x85c"}}
    record = {"type": "Comparison", "options": [[[0, 1], [1, 0]]], "chosen": [0], "note": "\u2029"}
    text = json.dumps(header, ensure_ascii=False) + "\r\n" + json.dumps(record, ensure_ascii=False)
    path.write_text(text + "\r\n", encoding="utf-8")
    [item] = load_feedback(path)
    assert isinstance(item, Comparison) and item.chosen.tolist() == [0]
    assert feedback_metadata(path) == {"who": "a\u2028b\x85c"}


def test_deeply_nested_json_names_the_line(tmp_path):
    path = write(tmp_path, raw=(HEADER + "\n" + "[" * 100_000 + "]" * 100_000 + "\n").encode())
    with pytest.raises(ValueError, match=r"answers\.jsonl: line 2: not JSON \(nested too deeply"):
        load_feedback(path)
    path.write_bytes(b"[" * 100_000 + b"]" * 100_000)
    with pytest.raises(ValueError, match=r"answers\.jsonl: line 1 is not JSON"):
        load_feedback(path)
    with pytest.raises(ValueError, match=r"answers\.jsonl: line 1 is not JSON"):
        feedback_metadata(path)


def test_text_that_is_not_utf8_names_the_path(tmp_path):
    path = write(tmp_path, raw=HEADER.encode() + b"\n\xff\xfe\n")
    with pytest.raises(ValueError, match=r"answers\.jsonl: expected UTF-8 text"):
        load_feedback(path)
    path.write_bytes(b"\xff" + HEADER.encode())
    with pytest.raises(ValueError, match=r"answers\.jsonl: expected UTF-8 text"):
        feedback_metadata(path)


@pytest.mark.parametrize(
    ("record", "message"),
    [
        (
            {"type": "Demonstration", "trajectories": [{"states": [0, 1], "actions": [0.0, 1.5]}]},
            r"line 2: trajectories\[0\]\.actions: expected an array of integer action",
        ),
        (
            {"type": "Demonstration", "trajectories": [{"states": [0.0, 1.0], "actions": [0, 1]}]},
            r"line 2: trajectories\[0\]\.states: expected an array of integer state",
        ),
        (
            {"type": "Demonstration", "trajectories": [{"states": [0, 1], "actions": [True, 0]}]},
            r"line 2: trajectories\[0\]\.actions",
        ),
        ({"type": "Demonstration", "trajectories": {"states": [0]}}, "line 2: trajectories"),
        ({"type": "Demonstration", "trajectories": [[0, 1]]}, r"line 2: trajectories\[0\]"),
        (
            {
                "type": "Demonstration",
                "trajectories": [{"states": [0], "actions": [0]}],
                "horizon": True,
            },
            "line 2: horizon",
        ),
        ({"type": "Comparison", "options": [[[True, 0], [1, 0]]], "chosen": [0]}, "options"),
        ({"type": "Comparison", "options": [[["a", 0], [1, 0]]], "chosen": [0]}, "options"),
        ({"type": "Comparison", "options": [[[0], [1, 0]]], "chosen": [0]}, "options"),
        ({"type": "Comparison", "options": [[[0, 1], [1, 0]]], "chosen": [0.0]}, "chosen"),
        ({"type": "Comparison", "options": [[[0, 1], [1, 0]]], "chosen": [True]}, "chosen"),
        ({"type": "Comparison", "options": [[[0, 1], [1, 0]]], "chosen": [-1]}, "chosen"),
        ({"type": "Comparison", "options": [[[0, 1], [1, 0]]], "chosen": [0], "beta": "2"}, "beta"),
        (
            {"type": "Comparison", "options": [[[0, 1], [1, 0]]], "chosen": [0], "beta": 1e999},
            "beta",
        ),
        (
            {"type": "Comparison", "options": [[[0, 1], [1, 0]]], "chosen": [0], "beta": 10**400},
            "beta",
        ),
        (
            {"type": "WeakComparison", "options": [[[0, 1], [1, 0]]], "chosen": [2], "tie": True},
            "tie",
        ),
        ({"type": "Comparison", "options": [[[0, 1], [1, 0]]], "chosen": [0], "model": 3}, "model"),
        ({"type": "EStop", "step_features": [[0, 1], [1, 0]], "stop": 0.5}, "stop"),
        ({"type": "EStop", "step_features": [[0, 1], [1, 0]], "stop": False}, "stop"),
        ({"type": "EStop", "step_features": [[0, True], [1, 0]], "stop": 0}, "step_features"),
        ({"type": "Critique", "states": [1.0], "actions": [0], "good": [True]}, "states"),
        ({"type": "Critique", "states": [1], "actions": [0], "good": ["no"]}, "good"),
        ({"type": "Critique", "states": [1], "actions": [0], "good": [1]}, "good"),
        ({"type": "Critique", "states": [-1], "actions": [0], "good": [True]}, "states"),
        ({"type": ["Comparison"]}, "line 2: expected an object with a 'type'"),
        ([1, 2], "line 2: expected an object with a 'type'"),
    ],
)
def test_records_of_the_wrong_kind_are_refused_by_name(tmp_path, record, message):
    with pytest.raises(ValueError, match=message):
        load_feedback(write(tmp_path, record), mdp=MDP)


def test_saved_demonstrations_and_critiques_load_back(tmp_path):
    path = tmp_path / "answers.jsonl"
    items = [FEEDBACK["Demonstration"], FEEDBACK["Critique"], FEEDBACK["EStop"]]
    save_feedback(path, items, metadata={"env": "grid"})
    loaded = load_feedback(path, mdp=MDP)
    W = np.random.default_rng(0).normal(size=(3, D))
    for before, after in zip(items, loaded, strict=True):
        np.testing.assert_allclose(after.log_likelihood(W), before.log_likelihood(W))


@pytest.mark.parametrize("version", [True, 1.0, "1", None])
def test_the_version_must_be_the_integer_one(tmp_path, version):
    path = tmp_path / "answers.jsonl"
    path.write_text(json.dumps({"format": "rewardlearn.feedback", "version": version}) + "\n")
    with pytest.raises(ValueError, match="schema version"):
        load_feedback(path)


class Unsaved(rl.feedback.Improvement, register=False):
    """A feedback type that declares no record."""

    record_fields = None


def test_io_arguments_are_named(tmp_path):
    path = tmp_path / "saved.jsonl"
    item = FEEDBACK["Comparison"]
    with pytest.raises(TypeError, match=r"^path: expected a file path"):
        load_feedback(None)
    with pytest.raises(TypeError, match=r"^path: expected a file path"):
        feedback_metadata(3)
    with pytest.raises(TypeError, match=r"^path: expected a file path"):
        save_feedback(None, [item])
    with pytest.raises(TypeError, match=r"^mdp: expected a TabularMDP"):
        load_feedback(write(tmp_path), mdp="grid")
    with pytest.raises(TypeError, match=r"^feedback: expected a sequence"):
        save_feedback(path, item)
    with pytest.raises(TypeError, match=r"^feedback\[1\]: expected a feedback item"):
        save_feedback(path, [item, "yes"])
    with pytest.raises(TypeError, match=r"^feedback\[0\]: saving Unsaved is not supported"):
        save_feedback(path, [Unsaved(np.ones((1, 2)), np.zeros((1, 2)))])
    with pytest.raises(TypeError, match=r"^metadata: expected a dict"):
        save_feedback(path, [item], metadata=["env"])
    with pytest.raises(TypeError, match=r"^metadata: expected JSON-serialisable"):
        save_feedback(path, [item], metadata={"seed": np.arange(3)})
    with pytest.raises(ValueError, match=r"^metadata: expected finite numbers"):
        save_feedback(path, [item], metadata={"score": float("nan")})
    assert not path.exists()

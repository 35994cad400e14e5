"""Every registered feedback type passes ``check_feedback``, and the check catches each trap."""

import json
from dataclasses import dataclass

import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn.feedback import (
    Choice,
    Comparison,
    Correction,
    CreditAssignment,
    Critique,
    Demonstration,
    EStop,
    Field,
    Improvement,
    InitialState,
    LanguageComparison,
    MetaChoice,
    ProxyReward,
    Ranking,
    Rating,
    RewardPunish,
    SampledDemonstration,
    StateActionDemonstration,
    WeakComparison,
    feedback_types,
    load_feedback,
    save_feedback,
)
from rewardlearn.inference import pool_feedback
from rewardlearn.testing import check_feedback

MDP = rl.envs.feature_gridworld(3, 3, gamma=0.9, slip=0.1, rng=0)
D = MDP.n_features
DEMOS = rl.data.rollouts(MDP, np.full((9, 5), 0.2), 2, 4, rng=0)


def instances(rng=0) -> dict[str, list]:
    """Test items of every built-in feedback type, by type name."""
    rng = np.random.default_rng(rng)
    options = rng.normal(size=(3, 4, D))
    steps = rng.normal(size=(5, D))
    return {
        "Choice": [Choice(options, rng.integers(0, 4, 3), beta=1.5), Choice(options[:1, :2], [1])],
        "Comparison": [
            Comparison(options[:, :2], rng.integers(0, 2, 3)),
            Comparison(options[:, 2:], [1, 0, 1], model="thurstone", beta=2.0),
        ],
        "WeakComparison": [WeakComparison(options[:, :2], [2, 0, 1], tie=0.4)],
        "Ranking": [
            Ranking(options, [[0, 1], [2, 0], [3, 1]]),
            Ranking(options[:1], [[3, 2, 1, 0]]),
        ],
        "Rating": [
            Rating(options[:, 0], [0, 4, 2], cutpoints=[-1.5, -0.5, 0.5, 1.5], beta=1.5),
            Rating(steps, [1, 0, 1, 1, 0], cutpoints=[0.3]),
        ],
        "LanguageComparison": [
            LanguageComparison(options, [0, 3, 1], sentences=["Go faster.", "Slow down.", "Hi."]),
            LanguageComparison.from_pairs(options[:, :2], np.eye(D)[:3], [2, 0, 1], beta=2.0),
        ],
        "Improvement": [Improvement(options[:, 0], options[:, 1], beta=0.7)],
        "Correction": [Correction(options[0, 0], options[0, 1], options[1])],
        "EStop": [EStop(steps, 2, beta=1.2), EStop(steps[:3], None)],
        "RewardPunish": [
            RewardPunish(options[:, 0], options[0, 1], [True, False, True]),
            RewardPunish(options[:, 0], options[:, 1], [False, False, True], beta=3.0),
        ],
        "CreditAssignment": [CreditAssignment(steps, 1, 2)],
        "MetaChoice": [MetaChoice(options[0], 3)],
        "SampledDemonstration": [
            SampledDemonstration(options[:, 0], options[1]),
            SampledDemonstration(options[:, 0], options[:, 1:]),
        ],
        "InitialState": [InitialState(MDP, [0, 4]), InitialState(MDP, [5], candidates=[2, 5, 7])],
        "ProxyReward": [ProxyReward(MDP, np.eye(D)[:3], 1)],
        "Critique": [Critique(MDP, [0, 1, 4], [2, 3, 0], [True, False, True], beta=1.5)],
        "Demonstration": [Demonstration(MDP, DEMOS), Demonstration(MDP, DEMOS[:1], horizon=6)],
        "StateActionDemonstration": [StateActionDemonstration(MDP, DEMOS, beta=2.0)],
    }


BUILT_IN = sorted(
    name for name, cls in feedback_types().items() if cls.__module__.startswith("rewardlearn.")
)


def test_the_registry_holds_every_built_in_type():
    assert len(BUILT_IN) >= 16
    assert set(instances()) == set(BUILT_IN)


@pytest.mark.parametrize("name", BUILT_IN)
def test_every_registered_type_passes_check_feedback(name):
    items = instances().get(name)
    assert items, f"{name} is registered but has no test instance in instances()"
    for seed, item in enumerate(items):
        assert type(item).__name__ == name
        check_feedback(item, rng=seed)


@pytest.mark.parametrize("seed", range(3))
def test_pooling_keeps_the_summed_log_likelihood(seed):
    rng = np.random.default_rng(seed)
    items = [item for group in instances(seed).values() for item in group]
    items += [item for group in instances(seed + 10).values() for item in group]
    items = [items[i] for i in rng.permutation(len(items))]
    pooled = pool_feedback(items)
    assert len(pooled) < len(items)
    W = rng.normal(size=(6, D)) * 0.5
    total = sum(item.log_likelihood(W) for item in items)
    np.testing.assert_allclose(sum(item.log_likelihood(W) for item in pooled), total, rtol=1e-9)


def test_a_file_of_every_type_loads_with_the_same_likelihoods(tmp_path):
    items = [item for group in instances().values() for item in group]
    path = tmp_path / "every.jsonl"
    save_feedback(path, items)
    loaded = load_feedback(path, mdp=MDP)
    W = np.random.default_rng(0).normal(size=(4, MDP.n_features)) * 0.5
    assert [type(item) for item in loaded] == [type(item) for item in items]
    for before, after in zip(items, loaded, strict=True):
        np.testing.assert_allclose(after.log_likelihood(W), before.log_likelihood(W))
    path.write_text(
        json.dumps({"format": "rewardlearn.feedback", "version": 1}) + '\n{"type": "Gesture"}\n'
    )
    with pytest.raises(ValueError, match=r"line 2: unknown feedback type 'Gesture' .*ProxyReward"):
        load_feedback(path)


# Traps: each type below breaks one contract, and check_feedback must say which.


@dataclass(frozen=True, eq=False)
class CutPointChoice(Choice):
    """The first option's utility is raised by a cut point; the pool key forgets it."""

    cut: float = 0.0
    record_fields = (*Choice.record_fields, Field("cut", optional=True))

    def _utilities(self, W):
        utilities, single = super()._utilities(W)
        utilities[..., 0] += self.cut
        return utilities, single

    def option_utilities(self, W):
        utilities = super().option_utilities(W)
        utilities[0] += self.cut
        return utilities


@dataclass(frozen=True, eq=False)
class UnrecordedCutChoice(CutPointChoice):
    """Pools by its cut point but leaves it out of its record."""

    record_fields = Choice.record_fields
    pool_fields = ("beta", "cut")


@dataclass(frozen=True, eq=False)
class FirstRowChoice(Choice):
    """Scores every row of W by the first row's log-likelihood."""

    def log_likelihood(self, W):
        weights, single = self._weights(W)
        first = super().log_likelihood(weights[:1])
        return float(first[0]) if single else np.repeat(first, len(weights))


@dataclass(frozen=True, eq=False)
class SumOnlyChoice(Choice):
    """Gives an empty batch of weights a scalar."""

    def log_likelihood(self, W):
        total = super().log_likelihood(W)
        weights, _ = self._weights(W)
        return np.float64(0.0) if len(weights) == 0 else total


def trap(cls, **fields):
    options = np.random.default_rng(5).normal(size=(4, 3, D))
    return cls(options, [0, 1, 2, 0], **fields)


def test_a_pool_key_that_forgets_a_field_is_caught():
    with pytest.raises(AssertionError, match=r"CutPointChoice: pooling .* another 'cut'"):
        check_feedback(trap(CutPointChoice, cut=0.8))
    check_feedback(
        trap(
            type("CutPointChoiceFixed", (CutPointChoice,), {"pool_fields": ("beta", "cut")}),
            cut=0.8,
        )
    )


def test_a_record_that_forgets_a_field_is_caught():
    with pytest.raises(AssertionError, match="UnrecordedCutChoice: a save and load round trip"):
        check_feedback(trap(UnrecordedCutChoice, cut=0.8))


def test_a_likelihood_not_vectorised_over_w_is_caught():
    with pytest.raises(AssertionError, match="FirstRowChoice: log_likelihood vectorised over W"):
        check_feedback(trap(FirstRowChoice))
    with pytest.raises(AssertionError, match=r"SumOnlyChoice: .* \(0, d\) batch has shape \(0,\)"):
        check_feedback(trap(SumOnlyChoice))


def test_a_likelihood_that_is_not_the_chosen_answer_is_caught():
    item = trap(type("ReversedChoice", (Choice,), {"answer_indices": lambda self: (
        2 - self.chosen, np.ones(len(self.chosen)))}))  # fmt: skip
    with pytest.raises(AssertionError, match="log-probability of the answers given"):
        check_feedback(item)


def test_an_unregistered_type_is_caught():
    unregistered = type("Hidden", (Choice,), {}, register=False)
    with pytest.raises(AssertionError, match="Hidden: registered by name"):
        check_feedback(trap(unregistered))
    with pytest.raises(TypeError, match=r"^item: expected a feedback item"):
        check_feedback("Choice")
    with pytest.raises(ValueError, match=r"^item: expected an answered item"):
        check_feedback(Choice(np.ones((2, D))))

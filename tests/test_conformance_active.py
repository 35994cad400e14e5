"""The shipped conformance checks pass for every registered acquisition and both beliefs,
and catch acquisitions and beliefs that break the contracts."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn.active import (
    ACQUISITIONS,
    ActiveLearner,
    active_var,
    mutual_information,
    optimise_pair,
    register_acquisition,
    score,
    select,
    select_batch,
)
from rewardlearn.feedback import Comparison
from rewardlearn.humans.teachers import BoltzmannTeacher
from rewardlearn.inference import Belief, ParticleBelief, particle_belief, posterior
from rewardlearn.testing import check_acquisition, check_belief

D = 3
TRUTH = np.ones(D) / np.sqrt(D)
POOL = Comparison(np.random.default_rng(0).normal(size=(8, 2, D)))


def answered(n: int = 5, seed: int = 0) -> Comparison:
    queries = Comparison(np.random.default_rng(seed).normal(size=(n, 2, D)))
    return BoltzmannTeacher(TRUTH, rng=seed).answer(queries)


@pytest.mark.parametrize("name", list(ACQUISITIONS))
def test_every_registered_acquisition_keeps_the_contract(name):
    check_acquisition(ACQUISITIONS[name])
    check_acquisition(ACQUISITIONS[name], rng=7)


def test_particle_beliefs_keep_the_protocol():
    belief = particle_belief(D, n_particles=200, rng=0)
    assert isinstance(belief, Belief)
    check_belief(belief, answered())
    check_belief(belief.update(answered(seed=1), rng=0), [answered(2, seed=2)], rng=3)


def test_sample_beliefs_keep_the_protocol():
    belief = posterior(answered(), n_samples=200, burn_in=50, rng=0)
    check_belief(belief, answered(seed=1))


@dataclass(frozen=True)
class ResampledBelief:
    """A belief outside the library: prior draws reweighted and resampled at each update."""

    samples: np.ndarray

    @property
    def n_features(self) -> int:
        return self.samples.shape[1]

    def mean(self) -> np.ndarray:
        return self.samples.mean(axis=0)

    def interval(self, level: float = 0.95):
        tail = (1.0 - level) / 2.0
        low, high = np.quantile(self.samples, [tail, 1.0 - tail], axis=0)
        return low, high

    def update(self, more_feedback, *, rng=None) -> ResampledBelief:
        items = [more_feedback] if isinstance(more_feedback, rl.feedback.Feedback) else list(
            more_feedback
        )  # fmt: skip
        if not items:
            return self
        log_weights = sum(item.log_likelihood(self.samples) for item in items)
        weights = np.exp(log_weights - log_weights.max())
        picked = np.random.default_rng(rng).choice(
            len(self.samples), len(self.samples), p=weights / weights.sum()
        )
        return ResampledBelief(self.samples[picked])


def outside_belief() -> ResampledBelief:
    draws = np.random.default_rng(0).normal(size=(300, D))
    return ResampledBelief(draws / np.linalg.norm(draws, axis=1, keepdims=True))


def test_a_belief_from_outside_the_library_works_everywhere_a_belief_does():
    belief = outside_belief()
    check_belief(belief, answered())
    assert score(POOL, belief, "mutual_information").shape == (8,)
    assert select(POOL, belief, "thompson", rng=0)[0] in range(8)
    assert select_batch(POOL, belief, 2, method="medoids", rng=0).shape == (2,)
    learner = ActiveLearner(belief, POOL, "regret", BoltzmannTeacher(TRUTH, rng=0), rng=0)
    learner.step()
    assert isinstance(learner.belief, ResampledBelief) and len(learner.asked) == 1
    mdp = rl.envs.feature_gridworld(4, D, gamma=0.9, rng=0)
    policy = rl.planning.value_iteration(mdp, mdp.reward(mdp.true_weights)).policy
    assert active_var(mdp, belief, policy).var.shape == (16,)


def test_an_object_that_is_not_a_belief_is_refused_naming_belief():
    with pytest.raises(TypeError, match=r"^belief: expected a belief"):
        score(POOL, object(), "mutual_information")
    with pytest.raises(TypeError, match=r"^belief: expected a belief"):
        ActiveLearner(np.zeros((5, D)), POOL, teacher=BoltzmannTeacher(TRUTH, rng=0))


# Planted acquisitions that break the contract: the check must catch each one.


def no_rng(queries, samples):
    return mutual_information(queries, samples)


def positional_rng(queries, samples, rng=None):
    return mutual_information(queries, samples)


def required_extra(queries, samples, *, rng=None, temperature):
    return mutual_information(queries, samples) / temperature


def with_nan(queries, samples, *, rng=None):
    scores = mutual_information(queries, samples)
    scores[0] = np.nan
    return scores


def order_dependent(queries, samples, *, rng=None):
    return np.cumsum(mutual_information(queries, samples))


def wrong_shape(queries, samples, *, rng=None):
    return mutual_information(queries, samples)[:-1]


def accepts_no_samples(queries, samples, *, rng=None):
    return np.zeros(queries.n_answers)


def not_replayable(queries, samples, *, rng=None):
    return np.random.default_rng().random(queries.n_answers)


@pytest.mark.parametrize(
    ("trap", "contract"),
    [
        (no_rng, "signature"),
        (positional_rng, "signature"),
        (required_extra, "signature"),
        ("mutual_information", "signature"),
        (with_nan, "finite scores"),
        (order_dependent, "permuting the queries permutes the scores"),
        (wrong_shape, r"expected an \(12,\) array"),
        (accepts_no_samples, r"samples \(0, d\) are refused"),
        (not_replayable, "the same rng gives the same scores"),
    ],
)
def test_acquisition_traps_are_caught(trap, contract):
    with pytest.raises(AssertionError, match=contract):
        check_acquisition(trap)


def test_registration_checks_the_signature_and_feeds_score_by_name():
    with pytest.raises(TypeError, match=r"^function: expected a function f\(queries"):
        register_acquisition("trap")(no_rng)
    with pytest.raises(ValueError, match=r"^name: an acquisition 'random' is already"):
        register_acquisition("random")(with_nan)
    assert "trap" not in ACQUISITIONS

    def first_option_norm(queries, samples, *, rng=None):
        mutual_information(queries, samples)  # the same checks of queries and samples
        return np.linalg.norm(queries.options[:, 0], axis=1)

    register_acquisition()(first_option_norm)
    try:
        check_acquisition(first_option_norm)
        index, _ = select(POOL, outside_belief(), "first_option_norm")
        assert index == int(np.argmax(np.linalg.norm(POOL.options[:, 0], axis=1)))
    finally:
        del ACQUISITIONS["first_option_norm"]


def test_acquisitions_refuse_queries_they_cannot_score():
    choices = rl.feedback.Choice(np.random.default_rng(1).normal(size=(4, 3, D)))
    samples = outside_belief().samples
    with pytest.raises(ValueError, match=r"^query: volume_removal_rss17 is defined for pair"):
        ACQUISITIONS["volume_removal_rss17"](choices, samples, rng=0)
    one = rl.feedback.Choice(np.ones((3, 2, D)))
    object.__setattr__(one, "options", np.ones((3, 1, D)))
    for name in ("regret", "disagreement"):
        with pytest.raises(ValueError, match=r"^query: expected queries of at least two"):
            ACQUISITIONS[name](one, samples, rng=0)


# Planted beliefs that break the protocol.


@dataclass(frozen=True)
class Broken:
    """Wraps a particle belief and breaks one contract."""

    inner: ParticleBelief
    fault: str = ""

    @property
    def samples(self) -> np.ndarray:
        return self.inner.samples

    @property
    def n_features(self) -> int:
        return self.inner.n_features

    def mean(self) -> np.ndarray:
        shift = 10.0 if self.fault == "mean" else 0.0
        return self.inner.mean() + shift

    def interval(self, level: float = 0.95):
        low, high = self.inner.interval(level)
        if self.fault == "interval":
            return low - (1.0 - level), high + (1.0 - level)  # widens as the level falls
        return low, high

    def update(self, more_feedback, *, rng=None):
        if self.fault == "keeps" and isinstance(more_feedback, list) and not more_feedback:
            return replace(self, inner=self.inner.update(answered(seed=9), rng=rng))
        if self.fault == "seed":
            rng = None
        inner = self.inner.update(more_feedback, rng=rng)
        if self.fault == "dimension":
            samples = inner.samples[:, :-1]
            return Broken(replace(inner, samples=samples, prior=rl.inference.unit_sphere(D - 1)))
        return replace(self, inner=inner)


@pytest.mark.parametrize(
    ("fault", "contract"),
    [
        ("dimension", "keeps the dimension d"),
        ("mean", "inside the convex hull"),
        ("interval", "narrows as the level falls"),
        ("seed", "the same for the same seed"),
        ("keeps", r"update\(\[\]\) keeps the belief"),
    ],
)
def test_belief_traps_are_caught(fault, contract):
    belief = Broken(particle_belief(D, n_particles=100, rng=0), fault)
    with pytest.raises(AssertionError, match=contract):
        check_belief(belief, answered())


def test_an_object_without_the_protocol_is_not_a_belief():
    with pytest.raises(AssertionError, match="lacks samples, n_features, interval, update"):
        check_belief(np.zeros((5, D)), answered())
    with pytest.raises(TypeError, match=r"^rng: "):
        check_belief(outside_belief(), answered(), rng=np.random.default_rng(0))
    with pytest.raises(TypeError, match=r"^rng: "):
        check_acquisition(mutual_information, rng="0")


def test_the_pair_optimiser_takes_any_belief():
    class Line:
        n_controls = 1

        def features(self, controls):
            return np.hstack([controls, controls**2, np.ones_like(controls)])

    controls, query = optimise_pair(Line(), outside_belief(), restarts=1, rng=0)
    assert controls.shape == (2, 1) and query.n_answers == 1

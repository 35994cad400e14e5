"""Fuzz specs of rl.inference and rl.active: priors, posteriors, beliefs and query selection."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st
from strategies import (
    ITER,
    ITER0,
    ITER0_OPT,
    OMIT,
    Arg,
    Opaque,
    array_kind,
    bad,
    bool_kind,
    choice_kind,
    float_kind,
    int_kind,
    mdp_kind,
    policy_kind,
    rng_kind,
    sequence_kind,
    spec,
)

import rewardlearn as rl

POS = int_kind(1)
POS_FLOAT = float_kind(0.0, low_open=True)
UNIT = float_kind(0.0, 1.0, low_open=True, high_open=True)
RNG = Arg("rng", 0, rng_kind())


def _feedback(w, v):
    """Feedback lists: wrong types, wrong feature dimension, junk entries."""
    return sequence_kind([w.wrong_feedback, [w.comparison, None], w.comparison.options],
                         empty_ok=True, names=("feedback", "more_feedback"))  # fmt: skip


def _prior(w, v):
    invalid = ["sphere", 3, Opaque(), np.zeros(3), w.comparison]
    other = [rl.inference.unit_sphere(w.d + 1), rl.inference.gaussian(w.d + 1)]
    return st.one_of(bad(invalid, [None, rl.inference.gaussian(w.d)]), bad(other, names=("*",)))


def _inference(name):
    return lambda **kw: getattr(rl.inference, name)(**kw)


spec("inference", "unit_sphere", [Arg("d", 3, POS)], _inference("unit_sphere"), examples=30)

spec("inference", "gaussian", [
    Arg("d", 3, POS), Arg("scale", OMIT, POS_FLOAT),
], _inference("gaussian"), examples=30)  # fmt: skip

spec("inference", "posterior", [
    Arg("feedback", lambda w: w.feedback, _feedback),
    Arg("prior", lambda w: rl.inference.unit_sphere(w.d), _prior),
    Arg("n_samples", 20, POS), Arg("n_chains", 2, POS), Arg("burn_in", 10, ITER0),
    Arg("thin", OMIT, ITER), Arg("step_size", OMIT, POS_FLOAT),
    Arg("target_acceptance", OMIT, UNIT), Arg("infer_beta", OMIT, bool_kind()),
    Arg("log_beta_prior", OMIT, bad([(0.0, -1.0), (np.nan, 1.0), (0.0, 0.0), "x", (1.0,), None,
                                     (0.0, np.inf), Opaque(), ("0", "1")], [(0.0, 2.0)])),
    RNG,
], _inference("posterior"), examples=40)  # fmt: skip

spec("inference", "particle_belief", [
    Arg("d", 3, int_kind(1, nullable=True)), Arg("prior", OMIT, _prior),
    Arg("n_particles", 20, POS), Arg("moves", 2, ITER0),
    Arg("step_size", OMIT, POS_FLOAT), RNG,
], _inference("particle_belief"), examples=40)  # fmt: skip

spec("inference", "SampleBelief.update", [
    Arg("more_feedback", lambda w: w.comparison, _feedback),
    Arg("burn_in", OMIT, ITER0_OPT), RNG,
], lambda **kw: __import__("fuzz_world").world().belief.update(**kw), examples=30)  # fmt: skip

spec("inference", "ParticleBelief.update", [
    Arg("more_feedback", lambda w: w.comparison, _feedback), RNG,
], lambda **kw: __import__("fuzz_world").world().particles.update(**kw), examples=30)  # fmt: skip

spec("inference", "ParticleBelief.interval", [
    Arg("level", 0.9, UNIT),
], lambda **kw: __import__("fuzz_world").world().particles.interval(**kw), examples=30)  # fmt: skip

spec("inference", "map_estimate", [
    Arg("feedback", lambda w: w.feedback, _feedback),
    Arg("prior", lambda w: rl.inference.gaussian(w.d), _prior),
    Arg("x0", OMIT, lambda w, v: array_kind(np.ones(w.d) / 2, nullable=True)),
    Arg("step", OMIT, POS_FLOAT),
], _inference("map_estimate"), examples=30)  # fmt: skip

spec("inference", "systematic_resample", [
    Arg("rng", lambda w: np.random.default_rng(0), bad(["1", Opaque(), 1.5, True], [None, 0])),
    Arg("log_weights", lambda w: np.log(np.linspace(0.1, 1, 6)), lambda w, v: bad(
        [np.full(6, -np.inf), np.full(6, np.nan), np.append(v[1:], np.inf), None, "a", v + 1j],
        [np.append(v[1:], -np.inf), v[:3], v * 1e300])),
], _inference("systematic_resample"), examples=30)  # fmt: skip


# --- active --------------------------------------------------------------------------------


def _candidates(w, v):
    invalid = [None, "pool", Opaque(), w.feedback, rl.feedback.Demonstration(w.mdp, w.demos),
               w.comparison.options]  # fmt: skip
    empty = rl.feedback.Comparison(np.ones((0, 2, w.d)))
    return st.one_of(
        bad(invalid, names=("candidates", "query")),
        bad([], [empty], names=("*",)),
        bad([], [rl.feedback.Comparison(np.ones((3, 2, w.d + 1)))], names=("*",)),
    )


def _belief(w, v):
    invalid = [None, "b", 1, Opaque(), np.zeros((0, w.d)), np.full((5, w.d), np.nan), [],
               np.zeros(w.d), np.full((5, w.d), np.inf)]  # fmt: skip
    return st.one_of(
        bad(invalid, [w.samples, w.particles]), bad([], [np.ones((5, w.d + 1))], names=("*",))
    )


CANDIDATES = Arg("candidates", lambda w: w.pool, _candidates)
BELIEF = Arg("belief", lambda w: w.belief, _belief)
ACQUISITION = Arg("acquisition", "mutual_information",
                  choice_kind(sorted(rl.active.ACQUISITIONS)))  # fmt: skip


def _active(name):
    return lambda **kw: getattr(rl.active, name)(**kw)


spec("active", "score", [CANDIDATES, BELIEF, ACQUISITION, Arg("rng", OMIT, rng_kind())],
     _active("score"), examples=40)  # fmt: skip

spec("active", "select", [CANDIDATES, BELIEF, ACQUISITION, Arg("rng", OMIT, rng_kind())],
     _active("select"), examples=30)  # fmt: skip


def _weights(w, v):
    return st.one_of(array_kind(v), bad([], [np.ones((3, w.d + 1)), np.zeros((0, w.d))],
                                        names=("*",)))  # fmt: skip


for _name in sorted(rl.active.ACQUISITIONS):
    _args = [Arg("query", lambda w: w.pool, _candidates), Arg("W", lambda w: w.samples, _weights)]
    if _name in ("random", "thompson"):
        _args.append(Arg("rng", OMIT, rng_kind()))
    spec("active", _name, _args, _active(_name), examples=20)


def _learner(**kw):
    learner = rl.active.ActiveLearner(**kw)
    return learner.step(), learner.belief


spec("active", "ActiveLearner", [
    BELIEF, CANDIDATES, ACQUISITION,
    Arg("teacher", lambda w: rl.humans.PerfectTeacher(w.weights),
        bad([None, Opaque(), "teacher", 3, rl.humans.PerfectTeacher(np.ones(4))])),
    Arg("rng", 0, rng_kind()),
], _learner, examples=30)  # fmt: skip

spec("active", "select_batch", [
    CANDIDATES, BELIEF, Arg("size", 2, int_kind(1, high=6)), ACQUISITION,
    Arg("method", OMIT, choice_kind(list(rl.active.BATCH_METHODS))),
    Arg("pool_factor", OMIT, ITER), Arg("rng", 0, rng_kind()),
], _active("select_batch"), examples=40)  # fmt: skip

spec("active", "active_var", [
    Arg("mdp", lambda w: w.mdp, lambda w, v: mdp_kind(w.other)),
    Arg("samples", lambda w: w.samples, _weights),
    Arg("policy", lambda w: w.policy, lambda w, v: policy_kind(v)),
    Arg("alpha", OMIT, UNIT),
], _active("active_var"), examples=30)  # fmt: skip

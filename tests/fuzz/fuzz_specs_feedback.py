"""Fuzz specs of rl.feedback: every feedback type's constructor and likelihood, and files."""

from __future__ import annotations

import json

import numpy as np
from hypothesis import strategies as st
from strategies import (
    OMIT,
    Arg,
    Opaque,
    array_kind,
    bad,
    choice_kind,
    float_kind,
    index_kind,
    int_kind,
    json_values,
    mdp_kind,
    sequence_kind,
    spec,
)

import rewardlearn as rl

BETA = Arg("beta", OMIT, float_kind(0.0, low_open=True))


def indices_kind(valid, n: int, *, nullable=False, names=()) -> st.SearchStrategy:
    """Bad index arrays into ``n`` things: out of range, negative, fractional, bool, lengths."""
    v = np.asarray(valid)
    invalid = [np.full(v.shape, n), np.full(v.shape, -1), v + 0.5, v.astype(str), "0", Opaque(),
               np.full(v.shape, np.nan), v.astype(complex) + 1j, np.full(v.shape, True),
               np.full(v.shape, 2**64)]  # fmt: skip
    if not nullable:
        invalid.append(None)
    edge = [v.astype(float), v.tolist()]
    lengths = [v[:-1], np.concatenate([v, v])] if v.ndim else [[0, 0, 0], [0, 1]]
    return st.one_of(bad(invalid, edge, names), bad([], lengths, (*names, "*")))


def flags_kind(valid, names=()) -> st.SearchStrategy:
    """Bad boolean arrays: strings, fractions, other integers, wrong length."""
    v = np.asarray(valid, dtype=bool)
    invalid = [np.array(["false"] * len(v)), np.full(len(v), 0.5), np.full(len(v), 2), v[:-1],
               None, "true", np.full(len(v), np.nan), Opaque()]  # fmt: skip
    return bad(invalid, [v.astype(int), v.tolist()], names)


def _arr(w, v):
    return array_kind(v)


def _mdp(w, v):
    return mdp_kind(w.other)


def _fb(name):
    return lambda **kw: getattr(rl.feedback, name)(**kw)


def _options(shape_seed, shape):
    return lambda w: np.random.default_rng(shape_seed).normal(size=shape)


def _chosen(n, **options):
    return lambda w, v: indices_kind(v, n, **options)


spec("feedback", "Choice", [
    Arg("options", lambda w: w.options3, _arr), Arg("chosen", lambda w: np.array([0, 2]),
                                                    _chosen(3, nullable=True)), BETA,
], _fb("Choice"), examples=40)  # fmt: skip

spec("feedback", "Comparison", [
    Arg("options", lambda w: w.options, _arr),
    Arg("chosen", lambda w: np.array([0, 1]), _chosen(2, nullable=True)), BETA,
    Arg("model", OMIT, choice_kind(["bradley_terry", "thurstone"])),
], _fb("Comparison"), examples=40)  # fmt: skip

spec("feedback", "WeakComparison", [
    Arg("options", lambda w: w.options, _arr),
    Arg("chosen", lambda w: np.array([0, 2]), _chosen(3, nullable=True)), BETA,
    Arg("tie", OMIT, float_kind(0.0, low_open=True)),
], _fb("WeakComparison"), examples=40)  # fmt: skip

spec("feedback", "Ranking", [
    Arg("options", lambda w: w.options3, _arr),
    Arg("chosen", lambda w: np.array([[0, 2, 1], [1, 0, 2]]), lambda w, v: st.one_of(
        indices_kind(v, 3, nullable=True), bad([[[0, 0, 1], [1, 0, 2]], [[0, 1, 2, 0]] * 2]))),
    BETA,
], _fb("Ranking"), examples=40)  # fmt: skip


def _sentences(w, v):
    invalid = ["Go faster.", ["one"], ["a", "b", "c"], [1, 2], Opaque(), b"ab", [None, "b"]]
    return bad(invalid, [None, ("a", "b"), ["", "x" * 20]])


spec("feedback", "LanguageComparison", [
    Arg("options", lambda w: w.options3, _arr),
    Arg("chosen", lambda w: np.array([0, 2]), _chosen(3, nullable=True)), BETA,
    Arg("sentences", ["Drive faster.", "Slow down."], _sentences),
], _fb("LanguageComparison"), examples=40)  # fmt: skip

spec("feedback", "LanguageComparison.from_pairs", [
    Arg("pairs", lambda w: w.options, _arr), Arg("directions", lambda w: w.options3[0], _arr),
    Arg("chosen", lambda w: np.array([0, 2]), _chosen(3, nullable=True)), BETA,
], lambda **kw: rl.feedback.LanguageComparison.from_pairs(**kw), examples=40)  # fmt: skip

spec("feedback", "imagined_changes", [
    Arg("pairs", lambda w: w.options, _arr), Arg("directions", lambda w: w.options3, _arr),
], _fb("imagined_changes"), examples=30)  # fmt: skip

CUTS = np.array([-1.0, 0.0, 1.5])


def _cutpoints(w, v, nullable=False):
    return st.one_of(array_kind(v, rank_ok=(1,), nullable=nullable),
                     bad([v[::-1], np.zeros(3), np.array([])]))  # fmt: skip


spec("feedback", "Rating", [
    Arg("options", lambda w: w.batch[:4], _arr),
    Arg("chosen", lambda w: np.array([0, 3, 1, 2]), _chosen(4, nullable=True)),
    Arg("cutpoints", CUTS, _cutpoints), BETA,
], _fb("Rating"), examples=40)  # fmt: skip

spec("feedback", "even_cutpoints", [
    Arg("levels", 5, int_kind(2)), Arg("spacing", OMIT, float_kind(0.0, low_open=True)),
], _fb("even_cutpoints"), examples=30)  # fmt: skip


def _ratings(w, v):
    one = rl.feedback.Rating(w.batch[:2], [0, 1], cutpoints=[0.0])
    return bad([rl.feedback.Rating(w.batch[:2], None, cutpoints=CUTS), [], [v, one], [w.comparison],
                w.comparison, "ratings", Opaque()], [[v, v]])  # fmt: skip


spec("feedback", "fit_cutpoints", [
    Arg("ratings", lambda w: rl.feedback.Rating(w.batch, [0, 3, 1, 2, 2, 1], cutpoints=CUTS),
        _ratings),
    Arg("W", lambda w: w.batch, lambda w, v: _weights(w, v)),
    Arg("prior_scale", OMIT, float_kind(0.0, low_open=True)),
    Arg("initial", OMIT, lambda w, v: st.one_of(_cutpoints(w, CUTS, True), bad([CUTS[:2]]))),
], _fb("fit_cutpoints"), examples=40)  # fmt: skip


def _demos(w, v):
    wrong = [[rl.data.Trajectory(np.array([0, w.S]), np.array([0, 0]))],
             [rl.data.Trajectory(np.array([0, 1]), np.array([0, -1]))], w.demos[0]]  # fmt: skip
    return sequence_kind(wrong, names=("trajectories", "demonstrations"))


spec("feedback", "Demonstration", [
    Arg("mdp", lambda w: w.mdp, _mdp), Arg("trajectories", lambda w: w.demos, _demos), BETA,
    Arg("horizon", OMIT, int_kind(1, nullable=True)),
], _fb("Demonstration"), examples=30)  # fmt: skip

spec("feedback", "StateActionDemonstration", [
    Arg("mdp", lambda w: w.mdp, _mdp), Arg("trajectories", lambda w: w.demos, _demos), BETA,
    Arg("tol", OMIT, float_kind(0.0, low_open=True)),
], _fb("StateActionDemonstration"), examples=30)  # fmt: skip

spec("feedback", "Improvement", [
    Arg("improved", lambda w: w.batch[:2], _arr),
    Arg("original", lambda w: w.batch[2:4], _arr), BETA,
], _fb("Improvement"), examples=30)  # fmt: skip

spec("feedback", "Correction", [
    Arg("corrected", lambda w: w.batch[0], _arr), Arg("original", lambda w: w.batch[1], _arr),
    Arg("alternatives", lambda w: w.batch[2:5], _arr), BETA,
], _fb("Correction"), examples=30)  # fmt: skip

spec("feedback", "CreditAssignment", [
    Arg("step_features", lambda w: w.step_features, _arr),
    Arg("start", 1, index_kind(5)), Arg("length", 3, int_kind(1, high=5)), BETA,
], _fb("CreditAssignment"), examples=30)  # fmt: skip

spec("feedback", "Critique", [
    Arg("mdp", lambda w: w.mdp, _mdp),
    Arg("states", lambda w: np.array([0, 1, 2]), _chosen(4)),
    Arg("actions", lambda w: np.array([0, 1, 1]), _chosen(2)),
    Arg("good", lambda w: np.array([True, False, True]), lambda w, v: flags_kind(v)), BETA,
], _fb("Critique"), examples=30)  # fmt: skip

spec("feedback", "EStop", [
    Arg("step_features", lambda w: w.step_features, _arr),
    Arg("stop", 2, index_kind(5, nullable=True)), BETA,
], _fb("EStop"), examples=30)  # fmt: skip

spec("feedback", "InitialState", [
    Arg("mdp", lambda w: w.mdp, _mdp), Arg("chosen", lambda w: np.array([0, 3]), _chosen(4)),
    Arg("candidates", OMIT, lambda w, v: st.one_of(indices_kind(np.array([0, 1, 3]), 4,
                                                                nullable=True))),
    BETA,
], _fb("InitialState"), examples=30)  # fmt: skip

spec("feedback", "MetaChoice", [
    Arg("groundings", lambda w: w.batch[:3], _arr), Arg("chosen", 1, index_kind(3)), BETA,
], _fb("MetaChoice"), examples=30)  # fmt: skip

spec("feedback", "ProxyReward", [
    Arg("mdp", lambda w: w.mdp, _mdp), Arg("proxies", lambda w: w.batch[:3], _arr),
    Arg("chosen", 1, index_kind(3)), BETA,
], _fb("ProxyReward"), examples=30)  # fmt: skip

spec("feedback", "RewardPunish", [
    Arg("trajectory", lambda w: w.batch[:2], _arr), Arg("baseline", lambda w: w.batch[2], _arr),
    Arg("rewarded", lambda w: np.array([True, False]), lambda w, v: flags_kind(v)), BETA,
], _fb("RewardPunish"), examples=30)  # fmt: skip

spec("feedback", "SampledDemonstration", [
    Arg("demonstrated", lambda w: w.batch[:2], _arr),
    Arg("alternatives", lambda w: w.batch[2:6], _arr),
    BETA,
], _fb("SampledDemonstration"), examples=30)  # fmt: skip


def _items(w):
    F, rng, d = rl.feedback, np.random.default_rng(8), w.d
    return [
        F.Choice(w.options3, [0, 2]), w.comparison, F.WeakComparison(w.options, [0, 2], tie=0.5),
        F.Ranking(w.options3, [[0, 2, 1], [1, 0, 2]]), F.Demonstration(w.mdp, w.demos),
        F.StateActionDemonstration(w.mdp, w.demos), F.Improvement(w.batch[:2], w.batch[2:4]),
        F.Correction(w.batch[0], w.batch[1], w.batch[2:5]),
        F.CreditAssignment(w.step_features, 1, 3),
        F.Critique(w.mdp, [0, 1, 2], [0, 1, 1], [True, False, True]),
        F.EStop(w.step_features, 2), F.InitialState(w.mdp, [0, 3]),
        F.MetaChoice(w.batch[:3], 1), F.ProxyReward(w.mdp, rng.normal(size=(3, d)), 1),
        F.RewardPunish(w.batch[:2], w.batch[2], [True, False]),
        F.SampledDemonstration(w.batch[:2], w.batch[2:6]),
        F.Rating(w.batch[:3], [0, 2, 3], cutpoints=CUTS, beta=2.0),
        F.LanguageComparison(w.options3, [1, 0], sentences=["Go faster.", "Stop."]),
    ]  # fmt: skip


def _weights(w, v):
    return st.one_of(array_kind(v, rank_ok=(1,)), bad([np.ones((3, w.d + 1)), np.ones(w.d + 1)]))


spec("feedback", "Feedback.log_likelihood", [
    Arg("item", lambda w: st.sampled_from(_items(w))), Arg("W", lambda w: w.batch, _weights),
], lambda item, W: item.log_likelihood(W), examples=80)  # fmt: skip

spec("feedback", "as_weights", [
    Arg("W", lambda w: w.batch, _weights), Arg("n_features", 3, int_kind(1)),
], _fb("as_weights"), examples=30)  # fmt: skip

spec("feedback", "log_softmax_choice", [
    Arg("utilities", lambda w: w.batch[None, :2], _arr),
    Arg("chosen", lambda w: np.array([0, 2]), _chosen(3)),
], _fb("log_softmax_choice"), examples=30)  # fmt: skip

spec("feedback", "boltzmann_log_likelihood", [
    Arg("Q", lambda w: np.random.default_rng(9).normal(size=(5, w.S, w.A)), _arr),
    Arg("counts", lambda w: np.ones((w.S, w.A)), lambda w, v: st.one_of(
        array_kind(v), bad([-v]))),
    Arg("beta", 1.0, float_kind(0.0, low_open=True)),
], _fb("boltzmann_log_likelihood"), examples=30)  # fmt: skip

spec("feedback", "action_counts", [
    Arg("mdp", lambda w: w.mdp, _mdp),
    Arg("demonstrations", lambda w: w.demos, _demos, aliases=("trajectories",)),
], _fb("action_counts"), examples=30)  # fmt: skip

spec("feedback", "feedback_to_text", [
    Arg("feedback", lambda w: w.feedback, lambda w, v: sequence_kind([[Opaque()]], empty_ok=True)),
    Arg("metadata", OMIT, bad([[1], "x", 3, {"a": np.nan}, {"a": Opaque()}], [None, {}])),
], _fb("feedback_to_text"), examples=30)  # fmt: skip


def _fuzzed_feedback(line: int, key: str, junk) -> str:
    from fuzz_world import world

    lines = world().feedback_document.splitlines()
    record = json.loads(lines[line])
    record[key] = junk
    lines[line] = json.dumps(record, allow_nan=True)
    return "\n".join(lines) + "\n"


def _feedback_documents(w, v):
    keys = st.sampled_from(["format", "version", "type", "options", "chosen", "beta", "model"])
    junk = st.one_of(json_values(), st.sampled_from([-1, 2, 0.5, "false", 1e400, None, [[0]]]))
    names = _document_names(w)
    fuzzed = st.tuples(st.sampled_from([0, 1]), keys, junk).map(lambda t: (
        _fuzzed_feedback(*t), (t[0], t[1]) in ((0, "format"), (1, "type"), (1, "options")),
        names))  # fmt: skip
    raw = st.sampled_from(["", "{", "[]\n", "null\n", '{"format": 1}\n', b"\xff\xfe\x00"])
    return st.one_of(fuzzed, raw.map(lambda d: (d, True, names)))


def _load(document, mdp):
    from fuzz_world import world

    path = world().path("fuzzed-feedback.jsonl")
    path.write_text(document) if isinstance(document, str) else path.write_bytes(document)
    return rl.feedback.load_feedback(path, mdp)


def _document_names(w):
    return ("path", str(w.path("fuzzed-feedback.jsonl")), "format", "version", "type",
            "options", "chosen", "beta", "model", "line", "mdp")  # fmt: skip


spec("feedback", "load_feedback", [
    Arg("document", lambda w: w.feedback_document, _feedback_documents),
    Arg("mdp", None, lambda w, v: bad(["mdp", 3, Opaque(), {}], [w.mdp])),
], _load, examples=50)  # fmt: skip

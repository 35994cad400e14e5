"""Fuzz specs of rl.humans: simulated teachers, the session store and the session manager.

A perturbed token or query id may raise the store's documented lookup errors,
``UnknownSessionError`` and ``UnknownQueryError``; anything else must be a ``ValueError`` or
``TypeError`` naming the argument (``AlreadyAnsweredError`` and ``InvalidAnswerError`` are
``ValueError`` subclasses).
"""

from __future__ import annotations

import math

import numpy as np
from fuzz_world import world
from hypothesis import strategies as st
from strategies import (
    NON_NUMBERS,
    OMIT,
    Arg,
    Opaque,
    array_kind,
    bad,
    float_kind,
    index_kind,
    int_kind,
    json_values,
    rng_kind,
    spec,
)

import rewardlearn as rl

FRESH = type("Fresh", (), {"__repr__": lambda self: "<a fresh session>"})()
"""The valid token (or query id): a session created for this one call."""

TOKEN = Arg("token", FRESH, bad([None, 3, "", "nope", b"x", Opaque(), ["t"], 1.5, math.nan]))
QUERY_ID = Arg("query_id", FRESH, index_kind(1))
BAD_JSON = [math.nan, math.inf, Opaque(), {"a": math.nan}, {"a": Opaque()}, b"x", {(1, 2): 3},
            [1, Opaque()], {1j: 1}]  # fmt: skip


def _query(w, v):
    invalid = [None, "query", Opaque(), w.feedback, w.comparison.options,
               rl.feedback.Comparison(np.ones((2, 2, w.d + 1)))]  # fmt: skip
    return bad(invalid, names=("query", "weights", "*"))


def _teacher(cls):
    def answer(query, **kw):
        return getattr(rl.humans, cls)(**kw).answer(query)

    return answer


QUERY = Arg("query", lambda w: w.pool, _query)
WEIGHTS = Arg("weights", lambda w: w.weights, lambda w, v: array_kind(v))

spec("humans", "BoltzmannTeacher", [
    QUERY, WEIGHTS, Arg("beta", OMIT, float_kind(0.0, low_open=True)), Arg("rng", 0, rng_kind()),
], _teacher("BoltzmannTeacher"), examples=30)  # fmt: skip

spec("humans", "PerfectTeacher", [QUERY, WEIGHTS], _teacher("PerfectTeacher"), examples=30)


def _bpref(segments, **kw):
    return rl.humans.BPrefTeacher(**kw).compare(segments)


def _segments(w, v):
    return st.one_of(array_kind(v), bad([np.ones((2, 3, 3, w.d)), np.ones((2, 2, 3, w.d + 1))],
                                        names=("segments", "weights")))  # fmt: skip


spec("humans", "BPrefTeacher", [
    Arg("segments", lambda w: np.random.default_rng(10).normal(size=(2, 2, 3, w.d)), _segments),
    WEIGHTS, Arg("beta", OMIT, float_kind(0.0, low_open=True, inf_ok=True)),
    Arg("myopia", OMIT, float_kind(0.0, 1.0, low_open=True)),
    Arg("skip_below", OMIT, float_kind(nullable=True)),
    Arg("equal_within", OMIT, float_kind(0.0, nullable=True)),
    Arg("mistake", OMIT, float_kind(0.0, 1.0)), Arg("rng", 0, rng_kind()),
], _bpref, examples=30)  # fmt: skip


def _store_call(method):
    def call(token=FRESH, query_id=FRESH, **kw):
        store = world().store
        fresh = store.create_session({})
        store.add_query(fresh, {"kind": "comparison"})
        token = fresh if token is FRESH else token
        if method == "answer":
            return store.answer(token, 0 if query_id is FRESH else query_id, **kw)
        if method == "query":
            return store.query(token, 0 if query_id is FRESH else query_id)
        return getattr(store, method)(token, **kw)

    return call


spec("humans", "SessionStore", [
    Arg("path", lambda w: w.path("opened.db"), bad([None, 3, Opaque(), 1.5, [], "", b"\x00"],
                                                   names=("path",))),
], lambda path: rl.humans.SessionStore(path).close(), examples=20)  # fmt: skip

spec("humans", "SessionStore.create_session", [
    Arg("settings", OMIT, bad([*BAD_JSON, "x", 3, [1, 2], Opaque()], [None, {}, {"a": [1]}])),
], lambda **kw: world().store.create_session(**kw), examples=30)  # fmt: skip

spec("humans", "SessionStore.answer", [
    TOKEN, QUERY_ID, Arg("answer", {"choice": 0}, st.one_of(
        json_values().map(lambda v: (v, False, ())), bad(BAD_JSON))),
], _store_call("answer"), examples=50)  # fmt: skip

spec("humans", "SessionStore.query", [TOKEN, QUERY_ID], _store_call("query"), examples=30)

spec("humans", "SessionStore.add_query", [
    TOKEN, Arg("query", {"kind": "choice"}, bad([*BAD_JSON, "x", 3, [1, 2], None])),
    Arg("expected_id", OMIT, bad([0.5, True, "1", Opaque()], [None, 1, 5, -1, 2**64])),
], _store_call("add_query"), examples=30)  # fmt: skip

SETTINGS = {"env": "gridworld", "particles": 20, "scoring_samples": 10, "queries": 3}
KINDS = sorted(rl.humans.domains.make_domain("gridworld").query_kinds)  # every kind the grid
# of SETTINGS offers, ratings included (language queries need the Driver domain)


def _settings_kinds():
    count = int_kind(1)
    return {
        "env": bad(["nope", "", None, 3, Opaque(), ["driver"]], ["driver", "FeatureGrid-5x5-v0"]),
        "query": bad(["nope", "", None, 3, ["comparison"]], KINDS),
        "acquisition": bad(["nope", None, 3, ""], sorted(rl.active.ACQUISITIONS)),
        "queries": count, "options": count,
        "particles": bad([9, 0, -1, 10.5, "20", True, None, math.nan, *NON_NUMBERS], [10, 30]),
        "moves": int_kind(0), "scoring_samples": bad([9, 0, 12.5, "10", True, None], [10, 40]),
        "beta": float_kind(0.0, low_open=True, nullable=True),
        "tie": float_kind(0.0, low_open=True), "pool_seed": int_kind(0),
        "seed": bad([-1, 1.5, "1", True, None, math.nan, Opaque()], [0, 2**31]),
    }  # fmt: skip


spec("humans", "SessionManager", [
    Arg("store", lambda w: w.store, bad([None, 3, Opaque(), 1.5, b"\x00"])),
    Arg("defaults", SETTINGS, bad([*BAD_JSON, "x", 3, [1, 2], {"unknown": 1}, {"env": "x"},
                                   {"queries": 0}, {"beta": -1.0}],
                                  [None, {}], names=(*SETTINGS, "settings", "*"))),
], lambda **kw: rl.humans.SessionManager(**kw), examples=30)  # fmt: skip

spec("humans", "SessionManager.create", [
    Arg(name, OMIT, kind, aliases=("settings",)) for name, kind in _settings_kinds().items()
], lambda **kw: world().manager.create(**kw), examples=60)  # fmt: skip

VALID_ANSWERS = [{"skip": True}, {"choice": 0}, {"choice": 1}, {"choice": "equal"},
                 {"order": [0, 1, 2]}, {"order": [1]}, {"bad": []}, {"bad": [0, 2]},
                 {"stop": None}, {"stop": 3}, {"rating": 1}, {"rating": 5}]  # fmt: skip
BAD_ANSWERS = [{"choice": True}, {"choice": 0.0}, {"choice": -1}, {"choice": "0"},
               {"skip": "true"}, {"skip": 1}, {"order": [0, 0]}, {"bad": [-1]}, {"stop": 1.5},
               {"stop": -1}, {"path": [0.5]}, {"choice": 2**64}, {"choice": math.nan},
               {"order": [True]}, {"path": [-1, 0]}, {"stop": "1"}, {"rating": 0},
               {"rating": 6}, {"rating": 2.5}, {"rating": True}, *BAD_JSON]  # fmt: skip


def _manager_answer(kind, token=FRESH, query_id=FRESH, answer=None):
    manager = world().manager
    fresh = manager.create(query=kind)
    token = fresh if token is FRESH else token
    return manager.answer(token, 0 if query_id is FRESH else query_id, answer)


spec("humans", "SessionManager.answer", [
    Arg("kind", st.sampled_from(KINDS)), TOKEN, QUERY_ID,
    Arg("answer", {"skip": True}, st.one_of(
        json_values().map(lambda v: (v, False, ())), st.sampled_from(VALID_ANSWERS).map(
            lambda v: (v, False, ())), bad(BAD_ANSWERS))),
], _manager_answer, examples=80)  # fmt: skip

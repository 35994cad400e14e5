"""Fuzz specs of rl.envs and rl.data: MDPs, builders, trajectories, rollouts, files."""

from __future__ import annotations

import numpy as np
from strategies import (
    NON_FINITE,
    OMIT,
    Arg,
    Opaque,
    array_kind,
    bad,
    bool_kind,
    float_kind,
    index_kind,
    int_kind,
    json_values,
    mdp_kind,
    policy_kind,
    rng_kind,
    sequence_kind,
    spec,
)

import rewardlearn as rl

POS = int_kind(1)
OPT_POS = int_kind(1, nullable=True)
GAMMA = float_kind(0.0, 1.0, high_open=True)
PROB = float_kind(0.0, 1.0)
OPT_RNG = rng_kind()


def _mdp(w, v):
    return mdp_kind(w.other)


def _arr(w, v):
    return array_kind(v)


def _steps(w, v):
    """States or actions of one trajectory: fractions, NaN, strings, ragged, wrong length.

    Fractional 1-D values are edge cases, not invalid: a Trajectory also holds gym
    observations and continuous actions (a scalar Box action space gives actions of shape
    ``(T,)``), so it keeps them, and :func:`_trajectory_check` asks instead that every
    tabular consumer refuse such a trajectory rather than truncate its indices.

    Lengths 0 and 3 are wrong only against the other argument's length 4: when both are
    drawn alike the trajectory is valid (empty ones included, as trajectory files allow),
    and :func:`_trajectory_check` asks that states and actions stay aligned.
    """
    invalid = [np.array([0, np.nan, 1, 0]), np.array(["0", "1", "0", "1"]),
               np.array([1j, 0, 0, 0]), [[0, 1], [2]], None, 3, Opaque(), "0101",
               np.array([0, np.inf, 0, 0])]  # fmt: skip
    edge = [np.array([-1, 0, 1, 0]), np.array([0.0, 1.0, 1.0, 0.0]), np.zeros((4, 2)),
            np.array([True, False, True, False]), [0, 1, 0, 1],
            np.array([2**40, 0, 0, 0]), np.array([0.5, 1.0, 0.0, 1.0]),
            np.array([0, 1, 2.5, 0]), np.zeros(0, dtype=int), np.array([0, 1, 0])]  # fmt: skip
    return bad(invalid, edge, names=("states", "actions"))


def _trajectories(w, v):
    S, A = w.S, w.A
    wrong = [[rl.data.Trajectory(np.array([0, S]), np.array([0, 0]))],
             [rl.data.Trajectory(np.array([0, -1]), np.array([0, 0]))],
             [rl.data.Trajectory(np.array([0, 1]), np.array([A, 0]))],
             [rl.data.Trajectory(np.array([0, 1]), np.array([0, -1]))],
             [rl.data.Trajectory(np.zeros((2, 3)), np.zeros((2, 1)))],
             w.demos[0], [w.demos[0], None]]  # fmt: skip
    return sequence_kind(wrong, names=("trajectories", "demonstrations", "trajectory"))


def _transitions(w, v):
    dense = w.mdp.dense_transitions()
    half = dense * 0.5
    negative = dense.copy()
    negative[0, 0] = -negative[0, 0] - 0.5
    negative[0, 0, 1:] = (1 - negative[0, 0, 0]) / (w.S - 1)
    return st_one(array_kind(dense), bad([half, negative, dense[:, :, :-1], v[:-1]]))


def st_one(*strategies):
    from hypothesis import strategies as st

    return st.one_of(strategies)


def _initial(w, v):
    return st_one(array_kind(v), index_kind(w.S), bad([np.full(w.S, 0.5), -v]))


def _terminal(w, v):
    invalid = [np.array([True, False]), [w.S], [-1], [0.5], ["0"], "0", 2.5,
               np.full(w.S, np.nan), Opaque(), 1j]  # fmt: skip
    edge = [np.zeros(w.S, bool), [0], [], np.array([True, False, False, False]), np.array([0, 2])]
    return bad(invalid, edge)


spec("envs", "TabularMDP", [
    Arg("transitions", lambda w: w.mdp.transitions, _transitions),
    Arg("features", lambda w: w.mdp.features, _arr),
    Arg("gamma", 0.9, GAMMA),
    Arg("initial", lambda w: w.mdp.initial, _initial),
    Arg("horizon", OMIT, OPT_POS),
    Arg("terminal", OMIT, _terminal),
    Arg("true_weights", OMIT, lambda w, v: array_kind(w.weights, nullable=True)),
    Arg("grid_shape", OMIT, bad([(2, 3), (2.0, 2.0), (-2, -2), "2x2", (2,), (True, 4), 4], [None])),
    Arg("name", OMIT, bad([3, b"x", ["a"], Opaque()], [None, ""])),
], lambda **kw: rl.envs.TabularMDP(**kw), examples=50)  # fmt: skip

spec("envs", "random_mdp", [
    Arg("n_states", 4, POS), Arg("n_actions", 2, POS), Arg("n_features", 3, POS),
    Arg("branching", 2, POS), Arg("gamma", 0.9, GAMMA), Arg("horizon", OMIT, OPT_POS),
    Arg("rng", 0, OPT_RNG),
], lambda **kw: rl.envs.random_mdp(**kw), examples=40)  # fmt: skip

spec("envs", "feature_gridworld", [
    Arg("size", 3, st_one(POS, bad([(3, 0), (3, 2.5), (3,), (3, 3, 3), ("3", "3"), (-3, 3)]))),
    Arg("n_features", 3, POS), Arg("slip", OMIT, PROB), Arg("gamma", OMIT, GAMMA),
    Arg("terminals", OMIT, bad([[9], [-1], [0.5], [(0, 0, 0)], "00", [(3, 3)], [(-1, 0)], 1j,
                               [(0.5, 0)], Opaque()], [[], [0], [(0, 1)]])),
    Arg("horizon", OMIT, OPT_POS), Arg("rng", OMIT, OPT_RNG),
], lambda **kw: rl.envs.feature_gridworld(**kw), examples=40)  # fmt: skip

spec("envs", "make", [
    Arg("id", "FeatureGrid-5x5-v0", bad(["", "nope", "FeatureGrid-5x5-v9", None, 3, b"x",
                                         ["FeatureGrid-5x5-v0"], Opaque()])),
    Arg("gamma", OMIT, GAMMA), Arg("slip", OMIT, PROB), Arg("horizon", OMIT, OPT_POS),
], lambda **kw: rl.envs.make(**kw), examples=30)  # fmt: skip

spec("envs", "lava_world", [
    Arg("layout", OMIT, bad([[], [""], ["S.", "."], ["S.X"], None, "S.G",
                             [1, 2], ["S.G", 3]], [["S.G"], ["..", ".."]])),
    Arg("weights", OMIT, lambda w, v: array_kind([-0.1, -1.0, 1.0])),
    Arg("slip", OMIT, PROB), Arg("gamma", OMIT, GAMMA), Arg("horizon", OMIT, OPT_POS),
], lambda **kw: rl.envs.lava_world(**kw), examples=30)  # fmt: skip

spec("envs", "grid_transitions", [
    Arg("rows", 2, POS), Arg("cols", 3, POS), Arg("slip", OMIT, PROB),
], lambda **kw: rl.envs.grid_transitions(**kw), examples=30)  # fmt: skip

spec("envs", "TabularMDP.reward", [
    Arg("weights", lambda w: w.weights, lambda w, v: array_kind(v, rank_ok=(2,))),
], lambda **kw: rl.envs.random_mdp(4, 2, 3, branching=2, gamma=0.9, rng=0).reward(**kw),
   examples=30)  # fmt: skip


def _tabular_consumers(w):
    """The public callables that read a trajectory's states and actions as indices."""
    return {
        "check_trajectories": lambda t: rl.data.check_trajectories(w.mdp, t),
        "feature_counts": lambda t: rl.data.feature_counts(w.mdp, t),
        "trajectory_features": lambda t: rl.data.trajectory_features(w.mdp, t),
        "empirical_occupancy": lambda t: rl.data.empirical_occupancy(w.mdp, t),
        "trajectory_returns": lambda t: rl.data.trajectory_returns(w.mdp, t, w.reward),
        "BehavioralCloning.fit": lambda t: rl.algorithms.BehavioralCloning().fit(w.mdp, t),
    }


def _trajectory_check(result):
    """A kept fractional state or action must be refused by every tabular consumer.

    A Trajectory may hold continuous values (gym observations and actions), so keeping
    ``[0.5, 1, 0, 1]`` is right; reading it as indices (truncating 0.5 to 0) would not be.
    """
    from fuzz_world import world

    if len(result.states) != len(result.actions):
        return f"{len(result.states)} states kept with {len(result.actions)} actions"
    for name in ("states", "actions"):
        values = np.asarray(getattr(result, name))
        if values.ndim == 1 and values.dtype.kind == "f" and np.any(values != np.round(values)):
            for consumer, call in _tabular_consumers(world()).items():
                try:
                    call([result])
                except (ValueError, TypeError):
                    continue
                return f"{consumer} read fractional Trajectory.{name} {values} as indices"
    if not isinstance(result.terminated, (bool, np.bool_)):
        return f"Trajectory.terminated is {result.terminated!r}"
    return None


spec("data", "Trajectory", [
    Arg("states", lambda w: np.array([0, 1, 2, 3]), _steps),
    Arg("actions", lambda w: np.array([0, 1, 1, 0]), _steps),
    Arg("rewards", OMIT, lambda w, v: array_kind(np.ones(4), nullable=True)),
    Arg("terminated", OMIT, bool_kind()),
], lambda **kw: rl.data.Trajectory(**kw), examples=50, check=_trajectory_check)  # fmt: skip

spec("data", "rollouts", [
    Arg("mdp", lambda w: w.mdp, _mdp),
    Arg("policy", lambda w: w.policy, lambda w, v: policy_kind(v)),
    Arg("n", 3, POS), Arg("horizon", 4, OPT_POS), Arg("rng", 0, OPT_RNG),
    Arg("reward", OMIT, lambda w, v: array_kind(w.reward, nullable=True)),
], lambda **kw: rl.data.rollouts(**kw), examples=40)  # fmt: skip

DISCOUNT = float_kind(0.0, 1.0, nullable=True)
for _name in ("feature_counts", "trajectory_features", "empirical_occupancy"):
    spec("data", _name, [
        Arg("mdp", lambda w: w.mdp, _mdp), Arg("trajectories", lambda w: w.demos, _trajectories),
        Arg("discount", OMIT, DISCOUNT),
    ], (lambda f: lambda **kw: getattr(rl.data, f)(**kw))(_name), examples=30)  # fmt: skip

spec("data", "trajectory_returns", [
    Arg("mdp", lambda w: w.mdp, _mdp), Arg("trajectories", lambda w: w.demos, _trajectories),
    Arg("reward", lambda w: w.reward, _arr), Arg("discount", OMIT, DISCOUNT),
], lambda **kw: rl.data.trajectory_returns(**kw), examples=30)  # fmt: skip

spec("data", "check_trajectories", [
    Arg("mdp", lambda w: w.mdp, _mdp), Arg("trajectories", lambda w: w.demos, _trajectories),
], lambda **kw: rl.data.check_trajectories(**kw), examples=30)  # fmt: skip


def _sample_next(**kw):
    return rl.data.sample_next_states(**kw)


spec("data", "sample_next_states", [
    Arg("mdp", lambda w: w.mdp, _mdp),
    Arg("states", lambda w: np.array([0, 1, 3]), lambda w, v: bad(
        [np.array([0, 4, 1]), np.array([-1, 0, 0]), np.array([0.5, 1, 1]), None, "0"],
        [np.array([0.0, 1.0, 2.0]), np.array([0, 1])], names=("states", "actions"))),
    Arg("actions", lambda w: np.array([1, 0, 1]), lambda w, v: bad(
        [np.array([0, 2, 1]), np.array([-1, 0, 0]), np.array([0.5, 1, 1]), None, "0"],
        [np.array([0.0, 1.0, 1.0]), np.array([0, 1])], names=("states", "actions"))),
    Arg("rng", lambda w: np.random.default_rng(0), bad(["1", Opaque(), 1.5, True], [None, 0])),
], _sample_next, examples=30)  # fmt: skip


def _document(field, junk):
    import json

    from fuzz_world import world

    document = json.loads(world().demo_document)
    target = document
    path = field.split(".")
    for key in path[:-1]:
        target = target[int(key)] if isinstance(target, list) else target[key]
    last = path[-1]
    target[int(last) if isinstance(target, list) else last] = junk
    return json.dumps(document, allow_nan=True)


def _load(document, mdp):
    from fuzz_world import world

    path = world().path("fuzzed-demos.json")
    path.write_text(document) if isinstance(document, str) else path.write_bytes(document)
    loaded = rl.data.load_trajectories(path, mdp)
    if mdp is None:
        # Without an MDP the file may hold observations (floats, any sign), kept exactly as
        # written; a tabular consumer is then the one that must refuse what is not an index.
        rl.data.check_trajectories(world().mdp, loaded)
    return loaded


def _index_ok(v) -> bool:
    return type(v) is int and v >= 0


def _must_fail(field, junk) -> bool:
    """Whether a document with ``junk`` at ``field`` holds no valid trajectories."""
    if field in ("format", "trajectories.0"):
        return True
    if field == "trajectories":
        return junk != []
    if field == "version":
        return not (type(junk) is int and junk == 1)
    if field.endswith((".0", ".1")):  # one state or action index
        return not _index_ok(junk)
    if field.endswith((".states", ".actions")):
        return not (isinstance(junk, list) and len(junk) == 4 and all(map(_index_ok, junk)))
    if field.endswith(".rewards"):
        return not (
            junk is None
            or (
                isinstance(junk, list)
                and len(junk) == 4
                and all(type(r) in (int, float) and np.isfinite(r) for r in junk)
            )
        )
    return field.endswith(".terminated") and not isinstance(junk, bool)


def _documents(w, v):
    from hypothesis import strategies as st

    fields = ["format", "version", "metadata", "trajectories", "trajectories.0",
              "trajectories.0.states", "trajectories.0.actions", "trajectories.0.rewards",
              "trajectories.0.terminated", "trajectories.1.states.0",
              "trajectories.1.actions.1"]  # fmt: skip
    junk = st.one_of(json_values(), st.sampled_from([-1, 4, 0.5, 2.5, "false", 1e400, None,
                                                     [[0]], [], {"a": 1}, True]))  # fmt: skip
    fuzzed = st.tuples(st.sampled_from(fields), junk).map(
        lambda fj: (_document(*fj), _must_fail(*fj), names)
    )
    raw = st.sampled_from(["", "{", "[]", "null", '{"format": 1}', "\ufeff{}", b"\xff\xfe\x00"])
    names = ("path", str(w.path("fuzzed-demos.json")), *fields, "states", "actions", "rewards",
             "terminated", "format", "version", "trajectories", "metadata", "mdp")  # fmt: skip
    return st.one_of(fuzzed, raw.map(lambda d: (d, True, names)))


spec("data", "load_trajectories", [
    Arg("document", lambda w: w.demo_document, _documents),
    Arg("mdp", lambda w: w.mdp, lambda w, v: st_one(
        bad(["mdp", 3, Opaque(), {}], [None]), bad([w.other], names=("*",)))),
], _load, examples=60)  # fmt: skip


def _save(**kw):
    from fuzz_world import world

    return rl.data.save_trajectories(world().path("saved-demos.json"), **kw)


spec("data", "save_trajectories", [
    Arg("trajectories", lambda w: w.demos, lambda w, v: sequence_kind([w.demos[0]], empty_ok=True)),
    Arg("metadata", OMIT, bad([[1], "x", 3, {"a": np.nan}, {"a": Opaque()}, *NON_FINITE],
                              [None, {}, {"a": [1, 2]}, {1: 2}])),
], _save, examples=30)  # fmt: skip

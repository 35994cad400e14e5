"""Fuzz specs of rl.planning, rl.metrics and rl.teaching."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st
from strategies import (
    ITER_OPT,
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
    spec,
)

import rewardlearn as rl

OPT_POS = int_kind(1, nullable=True)
POS_FLOAT = float_kind(0.0, low_open=True)
OPT_NONNEG = float_kind(0.0, nullable=True)
DISCOUNT = float_kind(0.0, 1.0, nullable=True)
ALPHA = float_kind(0.0, 1.0, low_open=True, high_open=True)
AXIS = bad([2, 5, -3, 0.5, "1", True, None, 1j, Opaque(), [0]], [0, 1, -1, -2, np.int64(0)])


def _mdp(w, v):
    return mdp_kind(w.other)


def _reward(w, v):
    """Rewards: the shared bad arrays, plus a batch whose shape matches nothing."""
    return st.one_of(array_kind(v), bad([np.zeros((2, 3, 4, 5)), np.zeros((2, w.S, 3))]))


def _policy(w, v):
    return policy_kind(v)


def _initial(w, v):
    return st.one_of(array_kind(w.mdp.initial, nullable=True),
                     bad([-w.mdp.initial, w.S, -1, 0.5], [np.full(w.S, 0.5)]))  # fmt: skip


MDP = Arg("mdp", lambda w: w.mdp, _mdp)
REWARD = Arg("reward", lambda w: w.reward, _reward)
POLICY = Arg("policy", lambda w: w.policy, _policy)
HORIZON = Arg("horizon", OMIT, OPT_POS)


def _planner(name):
    return lambda **kw: getattr(rl.planning, name)(**kw)


spec("planning", "value_iteration", [
    MDP, REWARD, Arg("tol", OMIT, POS_FLOAT), Arg("max_iter", OMIT, ITER_OPT),
    Arg("V0", OMIT, lambda w, v: array_kind(np.zeros(w.S), nullable=True)), HORIZON,
    Arg("tie_tol", OMIT, OPT_NONNEG), Arg("extrapolate", OMIT, bool_kind()),
], _planner("value_iteration"), examples=50)  # fmt: skip

spec("planning", "soft_value_iteration", [
    MDP, REWARD, Arg("beta", OMIT, POS_FLOAT), HORIZON, Arg("tol", OMIT, POS_FLOAT),
    Arg("max_iter", OMIT, ITER_OPT),
    Arg("V0", OMIT, lambda w, v: array_kind(np.zeros(w.S), nullable=True)),
    Arg("extrapolate", OMIT, bool_kind()),
], _planner("soft_value_iteration"), examples=50)  # fmt: skip

spec("planning", "policy_evaluation", [
    MDP, POLICY, REWARD, HORIZON, Arg("tol", OMIT, POS_FLOAT),
    Arg("method", OMIT, choice_kind(["iterative", "direct"])),
], _planner("policy_evaluation"), examples=40)  # fmt: skip

spec("planning", "occupancy", [
    MDP, POLICY, HORIZON, Arg("discount", OMIT, DISCOUNT), Arg("tol", OMIT, POS_FLOAT),
    Arg("method", OMIT, choice_kind(["iterative", "direct"])), Arg("initial", OMIT, _initial),
], _planner("occupancy"), examples=40)  # fmt: skip

spec("planning", "boltzmann_policy", [
    MDP, REWARD, Arg("beta", 2.0, POS_FLOAT),
], _planner("boltzmann_policy"), examples=30)  # fmt: skip

spec("planning", "feature_expectations", [
    MDP, POLICY, HORIZON, Arg("discount", OMIT, DISCOUNT), Arg("initial", OMIT, _initial),
], _planner("feature_expectations"), examples=30)  # fmt: skip

spec("planning", "greedy_policy", [
    Arg("Q", lambda w: w.reward_sa, lambda w, v: array_kind(v, rank_ok=(1, 3))),
    Arg("tie_tol", OMIT, float_kind(0.0)), Arg("axis", OMIT, AXIS),
], _planner("greedy_policy"), examples=30)  # fmt: skip

spec("planning", "softmax_policy", [
    Arg("Q", lambda w: w.reward_sa, lambda w, v: array_kind(v, rank_ok=(1, 3))),
    Arg("beta", OMIT, POS_FLOAT), Arg("axis", OMIT, AXIS),
], _planner("softmax_policy"), examples=30)  # fmt: skip


def _metric(name):
    return lambda **kw: getattr(rl.metrics, name)(**kw)


for _name in ("evd", "nevd", "expected_return"):
    spec("metrics", _name, [MDP, POLICY, REWARD, HORIZON], _metric(_name), examples=30)

spec("metrics", "policy_loss", [
    MDP, POLICY, REWARD, Arg("ord", OMIT, bad(["x", None, -1, 0, 0.5, Opaque(), np.nan],
                                               [1, 2, np.inf])), HORIZON,
], _metric("policy_loss"), examples=30)  # fmt: skip

spec("metrics", "fraction_wrong_actions", [
    MDP, POLICY, REWARD,
    Arg("states", OMIT, bad([[4], [-1], [0.5], ["0"], "0", 1j, [[0]], [True]],
                            [None, [0, 1], np.array([3])])),
    HORIZON, Arg("tie_tol", OMIT, OPT_NONNEG),
], _metric("fraction_wrong_actions"), examples=30)  # fmt: skip

spec("metrics", "optimal_actions", [
    MDP, REWARD, HORIZON, Arg("tie_tol", OMIT, OPT_NONNEG),
], _metric("optimal_actions"), examples=30)  # fmt: skip

spec("metrics", "alignment", [
    Arg("weights", lambda w: w.batch, lambda w, v: array_kind(v, rank_ok=(1,))),
    Arg("reference", lambda w: w.weights, lambda w, v: array_kind(v)),
], _metric("alignment"), examples=30)  # fmt: skip

spec("metrics", "return_correlation", [
    MDP, Arg("trajectories", lambda w: w.demos, lambda w, v: bad(
        [None, [], "x", [None], [w.demos[0]]], [], names=("trajectories",))),
    REWARD, Arg("reference_reward", lambda w: -w.reward, _reward),
    Arg("method", OMIT, choice_kind(["pearson", "spearman"])),
    Arg("discount", OMIT, DISCOUNT),
], _metric("return_correlation"), examples=30)  # fmt: skip


def _teaching(name):
    return lambda **kw: getattr(rl.teaching, name)(**kw)


spec("teaching", "value_at_risk", [
    Arg("losses", lambda w: np.linspace(0, 1, 30), lambda w, v: array_kind(v, rank_ok=(2,))),
    Arg("alpha", OMIT, ALPHA), Arg("delta", OMIT, ALPHA), Arg("axis", OMIT, AXIS),
], _teaching("value_at_risk"), examples=30)  # fmt: skip

spec("teaching", "var_order_statistic", [
    Arg("n", 50, int_kind(1)), Arg("alpha", 0.9, ALPHA), Arg("delta", 0.1, ALPHA),
], _teaching("var_order_statistic"), examples=30)  # fmt: skip

for _name in ("abbeel_ng_bound", "syed_schapire_bound"):
    spec("teaching", _name, [
        Arg("epsilon", 0.1, float_kind(0.0, low_open=True)), Arg("delta", 0.1, ALPHA),
        Arg("gamma", 0.9, float_kind(0.0, 1.0, high_open=True)), Arg("k", 3, int_kind(1)),
    ], _teaching(_name), examples=30)  # fmt: skip


def _samples(w, v):
    return st.one_of(array_kind(v), bad([np.zeros((0, w.d)), np.ones((3, w.d + 1))]))


spec("teaching", "demonstration_sufficiency", [
    MDP, Arg("samples", lambda w: w.samples, _samples),
    Arg("map_weights", lambda w: w.weights, lambda w, v: array_kind(v)),
    Arg("alpha", OMIT, ALPHA), Arg("delta", OMIT, ALPHA),
], _teaching("demonstration_sufficiency"), examples=30)  # fmt: skip

spec("teaching", "normalised_evd_by_start", [
    MDP, Arg("samples", lambda w: w.samples, _samples), POLICY,
], _teaching("normalised_evd_by_start"), examples=30)  # fmt: skip

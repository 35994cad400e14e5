import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn.humans import BoltzmannTeacher, BPrefTeacher, PerfectTeacher, SessionManager
from rewardlearn.teaching import (
    abbeel_ng_bound,
    demonstration_sufficiency,
    syed_schapire_bound,
    value_at_risk,
    var_order_statistic,
)


@pytest.mark.parametrize(
    ("setting", "value"),
    [("pool_seed", 1.5), ("pool_seed", -1), ("queries", True), ("queries", 2.0),
     ("beta", "10"), ("beta", True), ("beta", float("nan")), ("tie", None), ("seed", -3),
     ("seed", 1.5), ("env", 3), ("env", ["driver"]), ("query", None), ("acquisition", 5)],
)  # fmt: skip
def test_session_settings_are_checked_not_cast(tmp_path, setting, value):
    with pytest.raises((ValueError, TypeError), match=setting):
        SessionManager(tmp_path / "s.db").create(**{setting: value})


@pytest.mark.parametrize(
    "make",
    [lambda w: BoltzmannTeacher(w, beta="2"), lambda w: BoltzmannTeacher(w, beta=True),
     lambda w: BPrefTeacher(w, beta="inf"), lambda w: BPrefTeacher(w, myopia=float("nan")),
     lambda w: BPrefTeacher(w, mistake=True), lambda w: BPrefTeacher(w, skip_below="low"),
     lambda w: BPrefTeacher(w, equal_within=-1.0)],
)  # fmt: skip
def test_teacher_settings_are_checked(make):
    with pytest.raises((ValueError, TypeError)):
        make(np.ones(3))


@pytest.mark.parametrize(
    "teacher", [BoltzmannTeacher(np.ones(3), rng=0), PerfectTeacher(np.ones(3))]
)
def test_teachers_refuse_queries_of_other_features(teacher):
    for kind in (rl.feedback.Comparison, rl.feedback.Ranking):
        with pytest.raises(ValueError, match="query"):
            teacher.answer(kind(np.ones((4, 2, 5))))
    with pytest.raises(TypeError, match="query"):
        teacher.answer("which is better?")


@pytest.mark.parametrize(
    ("call", "name"),
    [(lambda: abbeel_ng_bound(0.0, 0.05, 0.9, 4), "epsilon"),
     (lambda: abbeel_ng_bound(1e-300, 0.05, 0.9, 4), "epsilon"),
     (lambda: abbeel_ng_bound(0.1, 0.05, 1.0, 4), "gamma"),
     (lambda: syed_schapire_bound(0.1, 0.05, 0.9, -2), "k"),
     (lambda: syed_schapire_bound(0.1, 1.5, 0.9, 2), "delta"),
     (lambda: var_order_statistic(10.5, 0.9, 0.05), "n"),
     (lambda: var_order_statistic(10, "0.9", 0.05), "alpha"),
     (lambda: value_at_risk(np.ones(5), axis=3), "axis"),
     (lambda: value_at_risk(2.0), "losses"),
     (lambda: value_at_risk([], 0.9), "losses")],
)  # fmt: skip
def test_sufficiency_arguments_are_checked(call, name):
    with pytest.raises((ValueError, TypeError), match=name):
        call()


def test_sufficiency_refuses_mismatched_samples_and_weights():
    mdp = rl.envs.make("FeatureGrid-5x5-v0")
    d = mdp.n_features
    with pytest.raises(ValueError, match="samples"):
        demonstration_sufficiency(mdp, np.ones((0, d)), np.ones(d))
    with pytest.raises(ValueError, match="samples"):
        demonstration_sufficiency(mdp, np.ones((3, d + 1)), np.ones(d))
    with pytest.raises(ValueError, match="map_weights"):
        demonstration_sufficiency(mdp, np.ones((3, d)), np.ones(d + 1))
    with pytest.raises(TypeError, match="mdp"):
        demonstration_sufficiency(None, np.ones((3, d)), np.ones(d))
    result = demonstration_sufficiency(mdp, np.ones((3, d)), np.ones(d))
    with pytest.raises(ValueError, match="epsilon"):
        result.is_sufficient("small")

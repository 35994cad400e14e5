import json
import os

import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn.feedback import (
    Choice,
    Comparison,
    Demonstration,
    Ranking,
    WeakComparison,
    load_feedback,
    save_feedback,
)


def items():
    rng = np.random.default_rng(0)
    mdp = rl.envs.feature_gridworld(3, 3, gamma=0.9, rng=0)
    demos = rl.data.rollouts(mdp, np.full((9, 5), 0.2), 2, 4, rng=0)
    return mdp, [
        Comparison(rng.normal(size=(3, 2, 3)), [0, 1, 1], model="thurstone", beta=2.0),
        WeakComparison(rng.normal(size=(2, 2, 3)), [2, 0], tie=0.4),
        Choice(rng.normal(size=(1, 4, 3)), [3]),
        Ranking(rng.normal(size=(2, 4, 3)), [[1, 0], [3, 2]]),
        Demonstration(mdp, demos, beta=3.0, horizon=6),
    ]


def test_round_trip_keeps_every_likelihood(tmp_path):
    mdp, feedback = items()
    path = tmp_path / "answers.jsonl"
    save_feedback(path, feedback, metadata={"env": "FeatureGrid"})
    loaded = load_feedback(path, mdp=mdp)
    W = np.random.default_rng(1).normal(size=(5, 3))
    assert [type(x) for x in loaded] == [type(x) for x in feedback]
    for before, after in zip(feedback, loaded, strict=True):
        np.testing.assert_allclose(after.log_likelihood(W), before.log_likelihood(W))
    assert json.loads(path.read_text().splitlines()[0])["version"] == 1


@pytest.mark.parametrize(
    ("line", "message"),
    [
        (
            {"type": "Comparison", "options": [[[0, 1], [1, 0]]]},
            r"line 2: missing field\(s\) \['chosen'\]",
        ),
        ({"type": "Gesture", "chosen": [0]}, "line 2: unknown feedback type 'Gesture'"),
        (
            {"type": "Comparison", "options": [[[0, 1], [1, 0]]], "chosen": [4]},
            "line 2: chosen: answer 0 picks option 4",
        ),
        (
            {"type": "Demonstration", "trajectories": []},
            "line 2: a Demonstration record needs the mdp",
        ),
    ],
)
def test_bad_records_are_named(tmp_path, line, message):
    path = tmp_path / "bad.jsonl"
    path.write_text(
        json.dumps({"format": "rewardlearn.feedback", "version": 1})
        + "\n"
        + json.dumps(line)
        + "\n"
    )
    with pytest.raises(ValueError, match=message):
        load_feedback(path)


def test_header_checks_and_atomic_writes(tmp_path, monkeypatch):
    path = tmp_path / "answers.jsonl"
    path.write_text('{"format": "something else"}\n')
    with pytest.raises(ValueError, match="not a rewardlearn feedback file"):
        load_feedback(path)
    path.write_text('{"format": "rewardlearn.feedback", "version": 7}\n')
    with pytest.raises(ValueError, match="schema version 7 is not supported"):
        load_feedback(path)
    _, feedback = items()
    save_feedback(path, feedback[:1])
    before = path.read_text()
    monkeypatch.setattr(os, "replace", lambda *a: (_ for _ in ()).throw(OSError("disk full")))
    with pytest.raises(OSError, match="disk full"):
        save_feedback(path, feedback)
    assert path.read_text() == before


def test_a_trajectory_without_actions_is_named(tmp_path):
    mdp, _ = items()
    path = tmp_path / "bad.jsonl"
    record = {"type": "Demonstration", "trajectories": [{"states": [0, 1]}]}
    path.write_text(
        json.dumps({"format": "rewardlearn.feedback", "version": 1}) + "\n" + json.dumps(record)
    )
    with pytest.raises(ValueError, match="line 2: missing field 'actions'"):
        load_feedback(path, mdp=mdp)

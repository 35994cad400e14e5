"""Undoing the last answer, and sessions whose skips do not count."""

import numpy as np
import pytest

from rewardlearn.humans import SessionManager
from rewardlearn.humans.progress import UNDO, NothingToUndoError
from rewardlearn.humans.store import AlreadyAnsweredError

SETTINGS = {"env": "driver", "query": "comparison", "queries": 4, "particles": 60, "moves": 2}


def test_an_undone_answer_is_asked_again_kept_in_the_store_and_left_out_of_the_feedback(tmp_path):
    manager = SessionManager(tmp_path / "s.db", SETTINGS)
    token = manager.create(seed=1)
    first = manager.state(token)
    assert first["can_undo"] is False
    prior = manager.belief(token).mean()
    after = manager.answer(token, first["query"]["id"], {"choice": 0})
    assert after["can_undo"] is True and after["answered"] == 1
    undone = manager.undo(token, after["query"]["id"])
    assert undone["answered"] == 0 and undone["undone"] == 1 and not undone["can_undo"]
    again = undone["query"]
    assert again["id"] == 2 and again["options"] == first["query"]["options"]
    np.testing.assert_allclose(manager.belief(token).mean(), prior)
    manager.answer(token, again["id"], {"choice": 1})
    stored = [(query_id, answer) for query_id, _, answer in manager.store.answers(token)]
    assert stored == [(0, {"choice": 0}), (1, UNDO), (2, {"choice": 1})]
    items = manager.feedback(token)
    assert [item.chosen.tolist() for item in items] == [[1]]
    # a restarted server rebuilds the same belief and the same next query
    restarted = SessionManager(tmp_path / "s.db", SETTINGS)
    np.testing.assert_allclose(restarted.belief(token).mean(), manager.belief(token).mean())
    assert restarted.state(token)["query"] == manager.state(token)["query"]


def test_what_cannot_be_undone_is_refused_and_changes_nothing(tmp_path):
    manager = SessionManager(tmp_path / "s.db", SETTINGS)
    token = manager.create(seed=2)
    with pytest.raises(NothingToUndoError, match="query_id: no answer before query 0"):
        manager.undo(token, 0)
    state = manager.answer(token, 0, {"skip": True})
    assert state["skipped"] == 1
    state = manager.undo(token, 1)  # a skip can be undone too
    assert state["skipped"] == 0
    with pytest.raises(NothingToUndoError, match="right after an undo"):
        manager.undo(token, state["query"]["id"])
    with pytest.raises(AlreadyAnsweredError):
        manager.undo(token, 0)
    with pytest.raises(ValueError, match="answer"):
        manager.answer(token, state["query"]["id"], UNDO)  # only undo() stores an undo
    assert len(manager.store.answers(token)) == 2


def test_skips_that_do_not_count_leave_the_session_open_until_enough_answers(tmp_path):
    manager = SessionManager(tmp_path / "s.db", {**SETTINGS, "queries": 3, "skips_count": False})
    token = manager.create(seed=3)
    answers = [{"skip": True}, {"skip": True}, {"choice": 0}, {"choice": 1}, {"choice": 0}]
    for answer in answers:
        state = manager.answer(token, manager.state(token)["query"]["id"], answer)
    assert state["done"] and state["answered"] == 3 and state["skipped"] == 2
    # a person who skips everything is asked at most twice the number of queries
    token = manager.create(seed=4)
    for n in range(6):
        assert not manager.state(token)["done"], n
        state = manager.answer(token, manager.state(token)["query"]["id"], {"skip": True})
    assert state["done"] and state["skipped"] == 6 and state["answered"] == 0
    counting = SessionManager(tmp_path / "t.db", {**SETTINGS, "queries": 2, "skips_count": True})
    token = counting.create(seed=3)
    for _ in range(2):
        state = counting.answer(token, counting.state(token)["query"]["id"], {"skip": True})
    assert state["done"] and state["answered"] == 0


def test_skips_count_and_participant_are_checked_settings(tmp_path):
    manager = SessionManager(tmp_path / "s.db", SETTINGS)
    with pytest.raises(TypeError, match="skips_count"):
        manager.create(skips_count="no")
    with pytest.raises(ValueError, match="participant"):
        manager.create(participant="x" * 201)
    token = manager.create(participant="P-17")
    assert manager.store.settings(token)["participant"] == "P-17"
    manager.answer(token, 0, {"choice": 0})
    assert '"participant": "P-17"' in manager.export(token)

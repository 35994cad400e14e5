"""The session manager over a store whose records were edited by hand."""

import json
import sqlite3

import pytest

from rewardlearn.humans import OutOfOrderAnswerError, SessionManager, SessionStore, StoreError

SETTINGS = {"env": "gridworld", "query": "comparison", "particles": 40, "moves": 1,
            "scoring_samples": 20}  # fmt: skip


def a_session(tmp_path, answers=2):
    path = tmp_path / "sessions.db"
    manager = SessionManager(path)
    token = manager.create(queries=5, seed=3, **SETTINGS)
    for _ in range(answers):
        query = manager.state(token)["query"]
        manager.answer(token, query["id"], {"choice": 0})
    manager.store.close()
    return path, token


def edit(path, statement, *parameters):
    with sqlite3.connect(path) as db:
        db.execute(statement, parameters)


@pytest.mark.parametrize(
    "change",
    [lambda s: s.pop("seed"), lambda s: s.update(seed="7"), lambda s: s.update(env=3),
     lambda s: s.update(query="poem"), lambda s: s.update(particles=-1)],
)  # fmt: skip
def test_unusable_settings_name_the_file_and_the_session(tmp_path, change):
    path, token = a_session(tmp_path)
    settings = SessionStore(path).settings(token)
    change(settings)
    edit(path, "UPDATE sessions SET settings = ? WHERE token = ?", json.dumps(settings), token)
    manager = SessionManager(path)
    for call in (manager.state, manager.export, manager.belief, manager.domain):
        with pytest.raises(StoreError, match=f"{path.name}.*{token[:8]}") as caught:
            call(token)
        assert "settings" in str(caught.value)


@pytest.mark.parametrize(
    ("table", "column", "value"),
    [
        ("queries", "record", {"kind": "comparison"}),  # no features
        ("queries", "record", {"kind": "comparison", "features": [[1.0], [2.0]]}),  # wrong d
        ("answers", "chosen", {"choice": 7}),
        ("answers", "chosen", {"order": [0, 1]}),
    ],
)
def test_a_record_of_the_wrong_shape_names_its_query(tmp_path, table, column, value):
    path, token = a_session(tmp_path)
    edit(path, f"UPDATE {table} SET {column} = ? WHERE token = ? AND query_id = 1",
         json.dumps(value), token)  # fmt: skip
    manager = SessionManager(path)
    for call in (manager.state, manager.export, manager.feedback):
        with pytest.raises(StoreError, match=f"{path.name}.*query 1"):
            call(token)


def test_the_other_sessions_of_a_store_are_unaffected(tmp_path):
    path, broken = a_session(tmp_path)
    manager = SessionManager(path)
    fine = manager.create(queries=3, seed=5, **SETTINGS)
    edit(path, "UPDATE answers SET chosen = ? WHERE token = ?", '{"choice": 9}', broken)
    manager = SessionManager(path)
    with pytest.raises(StoreError):
        manager.state(broken)
    state = manager.state(fine)
    assert manager.answer(fine, state["query"]["id"], {"choice": 1})["answered"] == 1


def test_answers_are_taken_in_the_order_asked(tmp_path):
    path, token = a_session(tmp_path)
    manager = SessionManager(path)
    pending = manager.state(token)["query"]["id"]
    manager.store.add_query(token, manager.store.query(token, pending))  # a second pending query
    with pytest.raises(OutOfOrderAnswerError, match=f"before query {pending}"):
        manager.answer(token, pending + 1, {"choice": 0})


def test_a_read_only_store_still_exports_and_refuses_new_answers_by_name(tmp_path):
    path, token = a_session(tmp_path)
    writable = SessionManager(path).export(token)
    manager = SessionManager(SessionStore(path, read_only=True))
    assert manager.export(token) == writable
    with pytest.raises(StoreError, match=path.name):
        manager.create()
    with pytest.raises(StoreError, match=path.name):
        manager.answer(token, manager.state(token)["query"]["id"], {"choice": 0})

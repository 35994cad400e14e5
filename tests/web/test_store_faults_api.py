"""The web API over a store that cannot take an answer: nothing acknowledged that was not stored."""

import pytest

pytest.importorskip("fastapi")
pytest.importorskip("httpx")
from fastapi.testclient import TestClient

from rewardlearn.humans import SessionStore, StoreError
from rewardlearn.web import create_app


def a_session(path):
    client = TestClient(create_app(path, {"queries": 4, "particles": 40}))
    token = client.post("/api/sessions", json={}).json()["token"]
    return client, token, client.get(f"/api/sessions/{token}").json()["query"]["id"]


def test_a_busy_store_answers_503_and_the_same_answer_is_taken_later(tmp_path, caplog):
    client, token, query_id = a_session(tmp_path / "s.db")
    store = client.app.state.manager.store
    answer = store.answer

    def full_disk(*arguments, **keywords):
        raise StoreError("database or disk is full", path=store.path, retry=True)

    store.answer = full_disk
    refused = client.post(f"/api/sessions/{token}/answers",
                          json={"query_id": query_id, "answer": {"choice": 1}})  # fmt: skip
    assert refused.status_code == 503 and refused.headers["retry-after"] == "2"
    assert "not be saved" in refused.json()["error"]
    assert str(store.path) not in refused.text  # the path is for the server's log
    assert "disk is full" in caplog.text
    assert store.n_answers(token) == 0
    store.answer = answer
    taken = client.post(f"/api/sessions/{token}/answers",
                        json={"query_id": query_id, "answer": {"choice": 1}})  # fmt: skip
    assert taken.status_code == 200 and taken.json()["answered"] == 1
    assert [a for _, _, a in store.answers(token)] == [{"choice": 1}]


def test_a_read_only_store_refuses_answers_and_still_exports(tmp_path):
    path = tmp_path / "s.db"
    client, token, query_id = a_session(path)
    client.post(f"/api/sessions/{token}/answers",
                json={"query_id": query_id, "answer": {"choice": 0}})  # fmt: skip
    exported = client.get(f"/api/sessions/{token}/feedback.jsonl").text
    reader = TestClient(create_app(SessionStore(path, read_only=True), {"queries": 4}))
    pending = reader.get(f"/api/sessions/{token}").json()["query"]["id"]
    refused = reader.post(f"/api/sessions/{token}/answers",
                          json={"query_id": pending, "answer": {"choice": 0}})  # fmt: skip
    assert refused.status_code == 500 and "store cannot be used" in refused.json()["error"]
    assert reader.post("/api/sessions", json={}).status_code == 500
    assert reader.get(f"/api/sessions/{token}/feedback.jsonl").text == exported
    assert SessionStore(path).n_answers(token) == 1

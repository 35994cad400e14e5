import subprocess
import sys
import threading

import numpy as np
import pytest

from rewardlearn.humans import (
    AlreadyAnsweredError,
    OutOfOrderAnswerError,
    SessionStore,
    UnknownQueryError,
    UnknownSessionError,
    open_store,
)


def pair(rng):
    return {"kind": "comparison", "features": rng.normal(size=(2, 3)).tolist()}


def test_answers_survive_a_restart_and_the_session_resumes(store_location):
    rng = np.random.default_rng(0)
    store = open_store(store_location)
    assert isinstance(store, SessionStore)
    token = store.create_session({"env": "driver"})
    ids = [store.add_query(token, pair(rng)) for _ in range(5)]
    first = store.query(token, 0)
    store.answer(token, ids[0], 1)
    store.answer(token, ids[1], 0)
    store.close()
    reopened = open_store(store_location)
    assert reopened.next_query(token) == 2
    assert [(i, a) for i, _, a in reopened.answers(token)] == [(0, 1), (1, 0)]
    assert reopened.query(token, 0) == first
    assert reopened.settings(token) == {"env": "driver"}


def test_an_acknowledged_answer_is_on_disk_when_the_process_dies(store_location):
    script = f"""
import os
from rewardlearn.humans import open_store
store = open_store({store_location!r})
token = store.create_session()
q = store.add_query(token, {{"kind": "comparison"}})
store.answer(token, q, 1)
print(token, flush=True)
os.kill(os.getpid(), signal.SIGKILL)  # no close, no cleanup, no commit after the fact
"""
    script = script.replace("import os", "import os, signal")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == -9, done.stderr
    assert [a for _, _, a in open_store(store_location).answers(done.stdout.strip())] == [1]


def test_bad_requests_change_nothing(store_location):
    rng = np.random.default_rng(1)
    store = open_store(store_location)
    token = store.create_session()
    query_id = store.add_query(token, pair(rng))
    with pytest.raises(UnknownSessionError):
        store.answer("not-a-token", query_id, 0)
    with pytest.raises(UnknownQueryError):
        store.answer(token, 99, 0)
    with pytest.raises(UnknownQueryError):
        store.answer(token, "0", 0)  # ids are integers, not strings that look like them
    with pytest.raises(UnknownSessionError):
        store.answer("no\x00such", query_id, 0)
    with pytest.raises(UnknownQueryError):
        store.answer(token, 2**63, 0)
    with pytest.raises(ValueError):
        store.answer(token, query_id, float("nan"))  # not JSON
    later = store.add_query(token, pair(rng))
    with pytest.raises(OutOfOrderAnswerError):
        store.answer(token, later, 0)
    assert store.add_query(token, pair(rng), expected_id=2) is None  # query 0 is unanswered
    store.answer(token, query_id, 0)
    with pytest.raises(AlreadyAnsweredError):
        store.answer(token, query_id, 1)  # a replay
    assert [a for _, _, a in store.answers(token)] == [0]
    assert store.n_answers(token) == 1
    assert store.add_query(token, pair(rng), expected_id=1) is None  # id 1 is taken
    assert store.next_query(token) == 1
    assert len(store.create_session()) >= 43  # 256 random bits, URL-safe
    assert len(set(store.sessions())) == 2
    assert store.check() == []


def test_concurrent_answers_are_neither_lost_nor_duplicated(store_location):
    store = open_store(store_location)
    rng = np.random.default_rng(3)
    sessions = []
    for _ in range(50):
        token = store.create_session()
        sessions.append((token, [store.add_query(token, pair(rng)) for _ in range(20)]))

    failures = []

    def client(token, ids):
        try:
            for query_id in ids:
                store.answer(token, query_id, query_id % 2)
                try:
                    store.answer(token, query_id, 0)
                    failures.append(("replay accepted", token, query_id))
                except AlreadyAnsweredError:
                    continue
        except Exception as error:  # a thread's failure must fail the test
            failures.append(repr(error))

    threads = [threading.Thread(target=client, args=item) for item in sessions]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert failures == []
    for token, ids in sessions:
        assert [a for _, _, a in store.answers(token)] == [i % 2 for i in ids]
        assert store.next_query(token) is None


def test_two_processes_on_one_store_add_one_next_query(store_location):
    from rewardlearn.humans import SessionManager

    path, settings = store_location, {"env": "gridworld", "particles": 50}
    serving = SessionManager(open_store(path), settings)
    asking = SessionManager(open_store(path), settings)  # rewardlearn ask on the same file
    token = serving.create()
    asking.state(token)
    serving.store.answer(token, 0, {"choice": 0})  # committed; no next query yet
    first, second = serving._session(token), asking._session(token)
    assert first.pending is None and second.pending is None
    added = serving._ensure_query(token, first)
    assert asking._ensure_query(token, second) == added  # found, not added again
    assert [i for i, _ in serving.store.queries(token)] == [0, 1]
    fresh = SessionManager(path, settings)
    state = fresh.answer(token, added, {"choice": 1})
    assert state["answered"] == 2 and state["query"]["id"] == 2
    assert serving.state(token) == state  # the other process catches up

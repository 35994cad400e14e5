import subprocess
import sys
import threading

import numpy as np
import pytest

from rewardlearn.feedback import Comparison, Ranking
from rewardlearn.humans import (
    AlreadyAnsweredError,
    SessionStore,
    UnknownQueryError,
    UnknownSessionError,
)
from rewardlearn.inference import posterior


def pair(rng):
    return Comparison(rng.normal(size=(1, 2, 3)))


def test_answers_survive_a_restart_and_the_session_resumes(tmp_path):
    rng = np.random.default_rng(0)
    store = SessionStore(tmp_path / "sessions.db")
    token = store.create_session({"env": "driver"})
    ids = [store.add_query(token, pair(rng)) for _ in range(5)]
    store.answer(token, ids[0], 1)
    store.answer(token, ids[1], 0)
    store.close()
    reopened = SessionStore(tmp_path / "sessions.db")
    assert reopened.next_query(token) == 2
    answers = reopened.answered(token)
    assert [int(a.chosen[0]) for a in answers] == [1, 0]
    assert posterior(answers, n_samples=50, burn_in=10, rng=0).samples.shape == (50, 3)


def test_an_acknowledged_answer_is_on_disk_when_the_process_dies(tmp_path):
    path = tmp_path / "sessions.db"
    script = f"""
import numpy as np, os
from rewardlearn.feedback import Comparison
from rewardlearn.humans import SessionStore
store = SessionStore({str(path)!r})
token = store.create_session()
q = store.add_query(token, Comparison(np.ones((1, 2, 3))))
store.answer(token, q, 1)
print(token, flush=True)
os._exit(1)  # no close, no cleanup
"""
    token = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True
    ).stdout.strip()
    assert [int(a.chosen[0]) for a in SessionStore(path).answered(token)] == [1]


def test_bad_requests_change_nothing(tmp_path):
    rng = np.random.default_rng(1)
    store = SessionStore(tmp_path / "sessions.db")
    token = store.create_session()
    query_id = store.add_query(token, pair(rng))
    with pytest.raises(UnknownSessionError):
        store.answer("not-a-token", query_id, 0)
    with pytest.raises(UnknownQueryError):
        store.answer(token, 99, 0)
    with pytest.raises(ValueError, match="picks option 5"):
        store.answer(token, query_id, 5)
    store.answer(token, query_id, 0)
    with pytest.raises(AlreadyAnsweredError):
        store.answer(token, query_id, 1)  # a replay
    assert [int(a.chosen[0]) for a in store.answered(token)] == [0]
    with pytest.raises(ValueError, match="one unanswered question"):
        store.add_query(token, Comparison(rng.normal(size=(2, 2, 3))))
    assert len(store.create_session()) >= 43  # 256 random bits, URL-safe


def test_rankings_are_stored_as_orders(tmp_path):
    store = SessionStore(tmp_path / "sessions.db")
    token = store.create_session()
    query_id = store.add_query(token, Ranking(np.random.default_rng(2).normal(size=(1, 3, 2))))
    store.answer(token, query_id, [2, 0, 1])
    np.testing.assert_array_equal(store.answered(token)[0].chosen, [[2, 0, 1]])


def test_concurrent_answers_are_neither_lost_nor_duplicated(tmp_path):
    store = SessionStore(tmp_path / "sessions.db")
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
        assert [int(a.chosen[0]) for a in store.answered(token)] == [i % 2 for i in ids]
        assert store.next_query(token) is None

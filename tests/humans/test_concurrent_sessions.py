"""One session answered from two processes on one store: no false "done", none lost or doubled."""

import multiprocessing
import random
import time

import pytest

from rewardlearn.humans import AlreadyAnsweredError, SessionManager

# skips count, so that a session has a fixed number of queries
SETTINGS = {"env": "driver", "query": "comparison", "particles": 200, "moves": 2,
            "scoring_samples": 200, "skips_count": True}  # fmt: skip
ANSWERS = [{"choice": 0}, {"choice": 1}, {"choice": "equal"}, {"skip": True}]
STORED = [{"choice": 0}, {"choice": 1}, {"choice": 2}, {"skip": True}]


def test_a_refused_next_query_is_chosen_again_not_reported_as_done(tmp_path):
    """Process 1 answers while process 2 is adding the next query; 2 must not say "done"."""
    db = tmp_path / "sessions.db"
    first = SessionManager(db)
    token = first.create(queries=20, seed=1, **SETTINGS)
    first.store.answer(token, 0, {"choice": 0})  # committed; first is computing query 1
    second = SessionManager(db)
    add_query = second.store.add_query

    def add_query_while_the_other_answers(token, record, expected_id=None):
        second.store.add_query = add_query  # once
        add_query(token, record, expected_id=expected_id)
        first.store.answer(token, expected_id, {"choice": 1})
        return add_query(token, record, expected_id=expected_id)  # refused: id taken

    second.store.add_query = add_query_while_the_other_answers
    state = second.state(token)
    assert state["done"] is False
    assert state["answered"] == 2 and state["total"] == 20
    assert state["query"]["id"] == 2
    assert second.store.next_query(token) == 2


def test_done_means_every_query_is_answered_in_the_store(tmp_path):
    manager = SessionManager(tmp_path / "sessions.db")
    token = manager.create(queries=3, seed=4, **SETTINGS)
    for _ in range(3):
        state = manager.state(token)
        assert not state["done"]
        state = manager.answer(token, state["query"]["id"], {"choice": 0})
    assert state["done"] and state["query"] is None
    assert manager.store.n_answers(token) == 3
    # another manager on the same store agrees and adds nothing
    other = SessionManager(tmp_path / "sessions.db")
    assert other.state(token)["done"]
    assert len(other.store.queries(token)) == 3


def test_a_pool_smaller_than_the_session_is_refused(tmp_path):
    manager = SessionManager(tmp_path / "sessions.db")
    with pytest.raises(ValueError, match="queries"):
        manager.create(env="gridworld", query="comparison", queries=10**6)


def _answer_until_done(db, token, seed, results, barrier):
    """Answer the session's pending queries at random moments until the session is done."""
    manager = SessionManager(db)
    rng = random.Random(seed)
    manager.belief(token)  # imports and the first replay done before the race starts
    barrier.wait(timeout=60)
    acknowledged, done_reports = [], []
    while True:
        state = manager.state(token)
        if state["done"]:
            done_reports.append(
                (manager.store.n_answers(token), state["answered"] + state["skipped"])
            )
            break
        query_id, pick = state["query"]["id"], rng.randrange(len(ANSWERS))
        time.sleep(rng.choice([0.0, 0.0, 0.001, 0.003]))
        try:
            state = manager.answer(token, query_id, ANSWERS[pick])
        except AlreadyAnsweredError:
            continue  # the other process answered it first
        acknowledged.append((query_id, pick))
        if state["done"]:
            done_reports.append(
                (manager.store.n_answers(token), state["answered"] + state["skipped"])
            )
            break
    results.put((acknowledged, done_reports))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_two_processes_answering_one_session(tmp_path, seed):
    _two_processes_answer_one_session(tmp_path / "sessions.db", seed, total=60)


def test_two_processes_answering_one_session_on_postgresql(postgres_url):
    _two_processes_answer_one_session(postgres_url, 0, total=60)


def _two_processes_answer_one_session(db, seed: int, *, total: int) -> None:
    token = SessionManager(db).create(queries=total, seed=seed, **SETTINGS)
    context = multiprocessing.get_context("spawn")
    results, barrier = context.Queue(), context.Barrier(2)
    workers = [
        context.Process(
            target=_answer_until_done, args=(str(db), token, 10 * seed + k, results, barrier)
        )
        for k in range(2)
    ]
    for worker in workers:
        worker.start()
    reports = [results.get(timeout=120) for _ in workers]
    for worker in workers:
        worker.join(timeout=30)
        assert worker.exitcode == 0
    store = SessionManager(db).store
    stored = store.answers(token)
    # every query asked was answered once, in order, and no query beyond the total was added
    assert [query_id for query_id, _, _ in stored] == list(range(total))
    assert len(store.queries(token)) == total
    # no process said "done" before the store held every answer
    for _, done_reports in reports:
        assert done_reports, "a process stopped without reaching the end"
        for in_store, seen in done_reports:
            assert in_store == total and seen == total
    # every acknowledged answer is stored as given, and nothing unacknowledged is stored
    acknowledged = [entry for entries, _ in reports for entry in entries]
    assert sorted(query_id for query_id, _ in acknowledged) == list(range(total))
    assert {query_id: STORED[pick] for query_id, pick in acknowledged} == {
        query_id: answer for query_id, _, answer in stored
    }
    assert all(len(entries) > 0 for entries, _ in reports), "one process answered everything"


def test_an_answer_given_elsewhere_between_two_reads_adds_no_query_beyond_the_total(tmp_path):
    db = tmp_path / "sessions.db"
    first = SessionManager(db)
    token = first.create(queries=2, seed=5, **SETTINGS)
    first.answer(token, 0, {"choice": 0})  # query 1, the last, is now pending
    second = SessionManager(db)
    reads = second.store.answers

    def answers_then_the_other_process_answers(*arguments, **keywords):
        seen = reads(*arguments, **keywords)
        if len(first.store.answers(token)) == 1:
            first.answer(token, 1, {"choice": 1})  # just after this process read the answers
        return seen

    second.store.answers = answers_then_the_other_process_answers
    second.state(token)
    assert [query_id for query_id, _ in first.store.queries(token)] == [0, 1]
    second.store.answers = reads
    assert second.state(token)["done"] and first.state(token)["done"]

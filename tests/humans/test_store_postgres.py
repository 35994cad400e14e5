"""The PostgreSQL store: processes racing on the same sessions, and the faults of a server."""

import multiprocessing
import random
import sys
import threading
from pathlib import Path

import pytest

from rewardlearn.humans import (
    AlreadyAnsweredError,
    OutOfOrderAnswerError,
    PostgresSessionStore,
    SessionStore,
    StoreError,
    open_store,
)


def _hammer(location, tokens, total, seed, results, barrier):
    """Answer the sessions' queries, adding each next one, until every session has ``total``."""
    store = open_store(location)
    rng = random.Random(seed)
    barrier.wait(timeout=60)
    acknowledged, refused, pending = [], 0, list(tokens)
    while pending:
        token = rng.choice(pending)
        answered = store.n_answers(token)
        if answered >= total:
            pending.remove(token)
            continue
        query_id = store.next_query(token)
        if query_id is None:
            query_id = store.add_query(token, {"by": seed}, expected_id=answered)
            if query_id is None:  # another process added it (or answered it) first
                refused += 1
                continue
        answer = {"by": seed, "pick": rng.randrange(1000)}
        try:
            store.answer(token, query_id, answer)
        except (AlreadyAnsweredError, OutOfOrderAnswerError):
            refused += 1
            continue
        acknowledged.append((token, query_id, answer))
    store.close()
    results.put((acknowledged, refused))


def test_processes_racing_on_the_same_sessions_lose_and_duplicate_nothing(store_location):
    """Three processes add and answer the next queries of four sessions, all at once."""
    total, processes = 8, 3
    store = open_store(store_location)
    tokens = [store.create_session({"n": i}) for i in range(4)]
    context = multiprocessing.get_context("spawn")
    results, barrier = context.Queue(), context.Barrier(processes)
    workers = [
        context.Process(
            target=_hammer, args=(store_location, tokens, total, k, results, barrier)
        )
        for k in range(processes)
    ]  # fmt: skip
    for worker in workers:
        worker.start()
    reports = [results.get(timeout=120) for _ in workers]
    for worker in workers:
        worker.join(timeout=30)
        assert worker.exitcode == 0
    acknowledged = [entry for entries, _ in reports for entry in entries]
    for token in tokens:
        mine = sorted((i, a) for t, i, a in acknowledged if t == token)
        assert [i for i, _ in mine] == list(range(total))  # each acknowledged exactly once
        assert [i for i, _ in store.queries(token)] == list(range(total))  # none added twice
        assert [(i, a) for i, _, a in store.answers(token)] == mine  # stored as acknowledged
        assert store.next_query(token) is None
    assert store.check() == []


def test_a_url_opens_postgresql_and_a_path_opens_sqlite(postgres_url, tmp_path):
    store = open_store(postgres_url)
    assert isinstance(store, PostgresSessionStore) and isinstance(store, SessionStore)
    folded = open_store(Path(postgres_url))  # one slash lost, as an argparse Path does
    assert isinstance(folded, PostgresSessionStore)
    assert type(open_store(tmp_path / "sessions.db")) is SessionStore
    token = store.create_session()
    assert folded.sessions() == [token]
    store.close()
    folded.close()


def test_many_stores_opening_a_new_database_at_once_make_its_tables_once(postgres_url):
    stores, errors = [], []

    def open_one():
        try:
            stores.append(open_store(postgres_url))
        except Exception as error:  # a thread's failure must fail the test
            errors.append(repr(error))

    threads = [threading.Thread(target=open_one) for _ in range(6)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert errors == [] and len(stores) == 6
    token = stores[0].create_session()
    assert all(store.sessions() == [token] for store in stores)


def test_an_unreachable_server_is_a_store_error_without_the_password(postgres_server):
    import psycopg.conninfo

    port = psycopg.conninfo.conninfo_to_dict(postgres_server)["port"]
    url = f"postgresql://someone:s3cret@127.0.0.1:{int(port) + 1}/nothing"
    with pytest.raises(StoreError) as caught:
        open_store(url, timeout=1)
    assert caught.value.retry and "s3cret" not in str(caught.value)
    assert "127.0.0.1" in str(caught.value)
    with pytest.raises(StoreError, match="database does not exist"):
        open_store(postgres_server.rsplit("/", 1)[0] + "/no_such_database")


def test_a_missing_driver_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "psycopg", None)
    with pytest.raises(ImportError, match=r"pip install 'rewardlearn\[postgres\]'"):
        open_store("postgresql://someone@127.0.0.1:1/db")


def test_a_lock_held_too_long_is_a_retry_and_nothing_is_stored(postgres_url):
    import psycopg

    store = open_store(postgres_url, timeout=0.2)
    token = store.create_session()
    query_id = store.add_query(token, {"kind": "comparison"})
    with psycopg.connect(postgres_url) as other:  # a transaction that holds the session
        other.execute("SELECT 1 FROM sessions WHERE token = %s FOR UPDATE", (token,))
        with pytest.raises(StoreError, match="locked") as caught:
            store.answer(token, query_id, 1)
        assert caught.value.retry and "the answer was not stored" in str(caught.value)
    assert store.answers(token) == []
    store.answer(token, query_id, 1)  # the lock is gone: it goes through
    assert [a for _, _, a in store.answers(token)] == [1]


def test_a_read_only_store_reads_and_refuses_writes(postgres_url):
    writer = open_store(postgres_url)
    token = writer.create_session({"env": "driver"})
    writer.answer(token, writer.add_query(token, {"q": 0}), 0)
    reader = open_store(postgres_url, read_only=True)
    assert reader.read_only and reader.answers(token) == writer.answers(token)
    for write in (lambda: reader.create_session(), lambda: reader.add_query(token, {"q": 1})):
        with pytest.raises(StoreError, match="read-only"):
            write()
    assert len(writer.queries(token)) == 1


def test_tables_of_another_program_and_damaged_records_are_named(postgres_url):
    import psycopg

    with psycopg.connect(postgres_url, autocommit=True) as db:
        db.execute("CREATE TABLE sessions (id INTEGER)")
    with pytest.raises(StoreError, match="sessions table lacks the column"):
        open_store(postgres_url)
    with psycopg.connect(postgres_url, autocommit=True) as db:
        db.execute("DROP TABLE sessions")
    store = open_store(postgres_url)
    token = store.create_session()
    store.add_query(token, {"q": 0})
    with psycopg.connect(postgres_url, autocommit=True) as db:
        db.execute("UPDATE queries SET record = 'not json'")
    with pytest.raises(StoreError, match="not valid JSON"):
        store.queries(token)
    assert any("query 0" in problem for problem in store.check())
    store.close()
    with pytest.raises(StoreError, match="closed"):
        store.sessions()

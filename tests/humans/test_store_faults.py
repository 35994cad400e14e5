"""The session store under faults: every failure is a StoreError naming the file, no answer
is silently forgotten, and what can be read is read."""

import json
import os
import shutil
import sqlite3
import subprocess
import sys
import tempfile
import textwrap
import threading

import numpy as np
import pytest

from rewardlearn.humans import SessionManager
from rewardlearn.humans.store import (
    AlreadyAnsweredError,
    OutOfOrderAnswerError,
    SessionStore,
    StoreError,
    UnknownSessionError,
)

ROOT = os.geteuid() == 0


def filled(path, sessions=1, queries=4, answered=2, size=3):
    """A closed store; returns its tokens and each session's answers."""
    rng = np.random.default_rng(0)
    store = SessionStore(path)
    tokens = []
    for s in range(sessions):
        token = store.create_session({"env": "driver", "seed": s})
        for q in range(queries):
            store.add_query(
                token, {"kind": "comparison", "features": rng.normal(size=(2, size)).tolist()}
            )
            if q < answered:
                store.answer(token, q, {"choice": q % 2})
        tokens.append(token)
    store.close()
    return tokens


def raw(path):
    """A plain connection, as a person editing the file by hand would use."""
    return sqlite3.connect(path, isolation_level=None)


def refused(call, path, *words):
    """Calls ``call``; asserts a StoreError naming the file (and ``words``); returns it."""
    with pytest.raises(StoreError) as caught:
        call()
    message = str(caught.value)
    assert str(path) in message, message
    for word in words:
        assert word in message, message
    assert isinstance(caught.value, ValueError) and not isinstance(caught.value, sqlite3.Error)
    return caught.value


def run_script(script, *, unprivileged=False, cwd=None):
    """Runs ``script`` in a fresh interpreter and returns what it printed as JSON.

    With ``unprivileged``, the script runs as nobody (if this process is root, which ignores
    file permissions), after it has imported the store.
    """
    head = "import json, os, sys\nfrom rewardlearn.humans.store import SessionStore, StoreError\n"
    if unprivileged and ROOT:
        head += "os.setgroups([]); os.setgid(65534); os.setuid(65534)\n"
    done = subprocess.run(
        [sys.executable, "-c", head + textwrap.dedent(script)],
        capture_output=True, text=True, cwd=cwd, timeout=120,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.fixture
def shared_dir():
    """A folder that an unprivileged user can enter (pytest's own are root's alone)."""
    folder = tempfile.mkdtemp(prefix="rewardlearn-store-")
    os.chmod(folder, 0o755)
    yield folder
    os.chmod(folder, 0o755)
    shutil.rmtree(folder)


# -- read-only files ---------------------------------------------------------------------------


def test_a_read_only_store_reads_and_exports_and_refuses_every_write(tmp_path):
    path = tmp_path / "sessions.db"
    settings = {"env": "gridworld", "particles": 50, "queries": 3}
    writable = SessionManager(path, settings)
    token = writable.create()
    writable.answer(token, 0, {"choice": 1})
    writable.answer(token, 1, {"choice": "equal"})
    expected = writable.export(token)
    writable.store.close()
    before = path.read_bytes()

    store = SessionStore(path, read_only=True)
    assert store.read_only and "read_only=True" in store.read_only_reason
    assert SessionManager(store, settings).export(token) == expected
    assert store.n_answers(token) == 2 and store.next_query(token) == 2
    for write in (lambda: store.answer(token, 2, {"skip": True}),
                  lambda: store.create_session({}),
                  lambda: store.add_query(token, {"kind": "comparison"})):  # fmt: skip
        refused(write, path, "read-only", "was not stored")
    assert store.n_answers(token) == 2
    store.close()
    assert path.read_bytes() == before
    refused(lambda: SessionStore(tmp_path / "missing.db", read_only=True), tmp_path / "missing.db")


def test_an_unwritable_file_opens_read_only(shared_dir):
    path = os.path.join(shared_dir, "sessions.db")
    (token,) = filled(path)
    os.chmod(path, 0o444)
    os.chmod(shared_dir, 0o777)  # the folder stays writable: only the file is not
    result = run_script(f"""
        store = SessionStore({path!r})
        answers = [a for _, _, a in store.answers({token!r})]
        try:
            store.answer({token!r}, 2, {{"choice": 1}})
            refusal = None
        except StoreError as error:
            refusal = str(error)
        print(json.dumps([store.read_only_reason, answers, refusal, store.n_answers({token!r})]))
    """, unprivileged=True)  # fmt: skip
    reason, answers, refusal, count = result
    assert reason == "the file is not writable"
    assert answers == [{"choice": 0}, {"choice": 1}] and count == 2
    assert path in refusal and "read-only" in refusal and "the answer was not stored" in refusal


def test_a_store_in_an_unwritable_folder_opens_read_only(shared_dir):
    path = os.path.join(shared_dir, "sessions.db")
    (token,) = filled(path)
    if ROOT:
        os.chown(path, 65534, 65534)  # nobody's file in root's folder
    else:
        os.chmod(shared_dir, 0o555)
    result = run_script(f"""
        store = SessionStore({path!r})
        answers = [a for _, _, a in store.answers({token!r})]
        try:
            store.create_session()
            refusal = None
        except StoreError as error:
            refusal = str(error)
        print(json.dumps([store.read_only_reason, answers, refusal]))
    """, unprivileged=True)  # fmt: skip
    reason, answers, refusal = result
    assert "folder" in reason and "not writable" in reason
    assert answers == [{"choice": 0}, {"choice": 1}]
    assert path in refusal and "the new session was not stored" in refusal


def test_a_read_only_folder_never_hides_the_answers_in_the_write_ahead_log(shared_dir):
    path = os.path.join(shared_dir, "sessions.db")
    token = run_script(f"""
        store = SessionStore({path!r})
        token = store.create_session()
        for i in range(3):
            store.add_query(token, {{"kind": "comparison"}})
            store.answer(token, i, i)
        print(json.dumps(token), flush=True)
        os._exit(0)  # no checkpoint: the answers are in the -wal file alone
    """)  # fmt: skip
    assert os.path.getsize(path + "-wal") > 0
    os.chmod(shared_dir, 0o555)
    script = f"""
        try:
            store = SessionStore({path!r})
            print(json.dumps([a for _, _, a in store.answers({token!r})]))
        except StoreError as error:
            print(json.dumps(str(error)))
    """
    assert run_script(script, unprivileged=True) == [0, 1, 2]  # read through the -shm index
    os.chmod(shared_dir, 0o755)
    os.remove(path + "-shm")
    os.chmod(shared_dir, 0o555)
    if ROOT or not os.access(shared_dir, os.W_OK):
        outcome = run_script(script, unprivileged=True)
        assert outcome == [0, 1, 2] or (path in outcome and "make the folder writable" in outcome)


# -- a full disk, a lock ------------------------------------------------------------------------


def test_a_full_disk_refuses_the_answer_and_keeps_every_acknowledged_one(tmp_path):
    path = tmp_path / "sessions.db"
    acknowledged, refusals = run_script(f"""
        import resource, signal
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails instead
        path = {str(path)!r}
        store = SessionStore(path)
        token = store.create_session({{"seed": 1}})
        for _ in range(4):
            store.add_query(token, {{"kind": "comparison"}})
        store.answer(token, 0, {{"choice": 0}})
        acknowledged = [0]
        full = max(os.path.getsize(p) for p in (path, path + "-wal") if os.path.exists(p))
        resource.setrlimit(resource.RLIMIT_FSIZE, (full, resource.RLIM_INFINITY))
        refusals = []
        for attempt in (lambda: store.answer(token, 1, {{"note": "x" * 200_000}}),
                        lambda: store.create_session({{"note": "y" * 200_000}})):
            try:
                attempt()
                refusals.append(None)
            except StoreError as error:
                refusals.append([str(error), error.retry])
        assert store.n_answers(token) == 1 and store.next_query(token) == 1
        resource.setrlimit(resource.RLIMIT_FSIZE, (resource.RLIM_INFINITY,) * 2)
        store.answer(token, 1, {{"choice": 1}})
        acknowledged.append(1)
        print(json.dumps([acknowledged, refusals]))
    """)  # fmt: skip
    for refusal in refusals:
        assert refusal is not None, "a write past the file size limit was acknowledged"
        message, retry = refusal
        assert str(path) in message and "free disk space" in message and retry
        assert "was not stored" in message
    assert "the answer was not stored" in refusals[0][0]
    store = SessionStore(path)
    (token,) = store.sessions()
    assert [i for i, _, _ in store.answers(token)] == acknowledged
    assert [a for _, _, a in store.answers(token)] == [{"choice": 0}, {"choice": 1}]


def test_a_lock_held_too_long_is_a_store_error_and_nothing_is_stored(tmp_path):
    path = tmp_path / "sessions.db"
    (token,) = filled(path)
    store = SessionStore(path, timeout=0.05)
    other = raw(path)
    other.execute("BEGIN IMMEDIATE")  # another program holds the write lock
    error = refused(lambda: store.answer(token, 2, {"choice": 0}), path, "locked",
                    "the answer was not stored")  # fmt: skip
    assert error.retry
    assert store.n_answers(token) == 2  # reading still works
    other.execute("ROLLBACK")
    store.answer(token, 2, {"choice": 0})
    assert store.n_answers(token) == 3


# -- damaged files ------------------------------------------------------------------------------


def sweep(path):
    """Every read of every session; returns the StoreErrors, failing on any other error."""
    errors = []

    def attempt(call, *args):
        try:
            return call(*args)
        except StoreError as error:
            assert str(path) in str(error), error
            errors.append(error)
        except (KeyError, AlreadyAnsweredError, OutOfOrderAnswerError):
            pass  # the store's other public errors, for a token or id the damage changed

    store = attempt(SessionStore, path)
    if store is None:
        return errors
    for token in attempt(store.sessions) or []:
        for call in (store.settings, store.queries, store.answers, store.next_query,
                     store.n_answers):  # fmt: skip
            attempt(call, token)
        attempt(store.answer, token, 2, {"choice": 0})
    attempt(store.create_session)
    return errors


def test_a_file_that_is_not_a_store_is_refused_at_open(tmp_path):
    path = tmp_path / "notes.db"
    path.write_text("a person's notes, not a database\n" * 100)
    refused(lambda: SessionStore(path), path, "not an SQLite database")
    assert path.read_text().startswith("a person's notes")
    short = tmp_path / "short.db"
    short.write_bytes(b"SQLite")
    refused(lambda: SessionStore(short), short)


def test_an_empty_file_is_a_new_store(tmp_path):
    path = tmp_path / "sessions.db"
    path.touch()
    store = SessionStore(path)
    token = store.create_session({"seed": 3})
    assert store.sessions() == [token] and store.settings(token) == {"seed": 3}


def test_a_truncated_store_is_refused_at_open(tmp_path):
    path = tmp_path / "sessions.db"
    filled(path, sessions=30, queries=6, size=20)
    data = path.read_bytes()
    assert len(data) > 8 * 4096
    path.write_bytes(data[: len(data) // 2])
    refused(lambda: SessionStore(path), path, "truncated", "restore it from a backup")


@pytest.mark.parametrize("where", [0.5, 0.25, 0.75])
def test_random_bytes_in_the_file_are_a_store_error(tmp_path, where):
    path = tmp_path / "sessions.db"
    filled(path, sessions=30, queries=6, size=20)
    data = bytearray(path.read_bytes())
    start = int(len(data) * where) // 4096 * 4096  # one page, header and all
    data[start : start + 4096] = np.random.default_rng(5).bytes(4096)
    path.write_bytes(bytes(data))
    errors = sweep(path)
    assert any(isinstance(error, StoreError) for error in errors), "the damage went unnoticed"
    try:
        problems = SessionStore(path).check()
    except StoreError as error:
        problems = [str(error)]
    assert problems and all(str(path) in problem for problem in problems)


def test_a_store_of_another_program_is_refused_and_left_alone(tmp_path):
    path = tmp_path / "other.db"
    db = raw(path)
    db.execute("CREATE TABLE notes (text TEXT)")
    db.close()
    refused(lambda: SessionStore(path), path, "something else", "notes")
    db = raw(path)
    db.execute("PRAGMA application_id = 42")
    db.execute("DROP TABLE notes")
    db.close()
    refused(lambda: SessionStore(path), path, "another program")
    tables = raw(path).execute("SELECT name FROM sqlite_master").fetchall()
    assert tables == []


@pytest.mark.parametrize("table", ["answers", "queries", "sessions"])
def test_a_lost_table_is_refused_not_recreated_empty(tmp_path, table):
    path = tmp_path / "sessions.db"
    filled(path)
    db = raw(path)
    db.execute(f"DROP TABLE {table}")
    db.close()
    for read_only in (False, True):
        refused(lambda read_only=read_only: SessionStore(path, read_only=read_only), path,
                f"lost its {table} table", "restore it from a backup")  # fmt: skip
    names = {row[0] for row in raw(path).execute("SELECT name FROM sqlite_master")}
    assert table not in names  # nothing was recreated


def test_a_store_that_lost_every_table_or_a_column_is_refused(tmp_path):
    path = tmp_path / "sessions.db"
    filled(path)
    db = raw(path)
    db.execute("ALTER TABLE answers RENAME COLUMN chosen TO picked")
    db.close()
    refused(lambda: SessionStore(path), path, "chosen")
    db = raw(path)
    for table in ("answers", "queries", "sessions"):
        db.execute(f"DROP TABLE {table}")
    db.close()
    refused(lambda: SessionStore(path), path, "lost its")


def test_a_store_of_an_earlier_release_opens_and_keeps_its_answers(tmp_path):
    path = tmp_path / "sessions.db"
    filled(path)
    db = raw(path)
    db.execute("PRAGMA application_id = 0")
    db.execute("PRAGMA user_version = 0")
    db.close()
    store = SessionStore(path)
    (token,) = store.sessions()
    assert store.n_answers(token) == 2
    assert raw(path).execute("PRAGMA application_id").fetchone()[0] != 0  # marked as a store


def test_an_empty_read_only_store_has_no_sessions(tmp_path):
    path = tmp_path / "sessions.db"
    path.touch()
    store = SessionStore(path, read_only=True)
    assert store.sessions() == []
    with pytest.raises(UnknownSessionError):
        store.settings("abc")
    assert path.stat().st_size == 0


# -- hand-edited records ------------------------------------------------------------------------


@pytest.mark.parametrize("text", ["{broken", "[1, 2]", 7, b"\xff\xfe{"])
def test_broken_settings_name_the_session_and_leave_its_answers(tmp_path, text):
    path = tmp_path / "sessions.db"
    first, second = filled(path, sessions=2)
    db = raw(path)
    db.execute("UPDATE sessions SET settings = ? WHERE token = ?", (text, first))
    db.close()
    store = SessionStore(path)
    refused(lambda: store.settings(first), path, "settings", first[:8])
    assert store.settings(second) == {"env": "driver", "seed": 1}
    assert store.n_answers(first) == 2 and len(store.answers(first)) == 2


def test_broken_query_records_and_answers_name_the_query_and_drop_nothing(tmp_path):
    path = tmp_path / "sessions.db"
    (token,) = filled(path, queries=4, answered=3)
    db = raw(path)
    (good,) = db.execute("SELECT record FROM queries WHERE query_id = 1").fetchone()
    db.execute("UPDATE queries SET record = '{\"kind\": ' WHERE query_id = 1")
    db.close()
    store = SessionStore(path)
    for call in (lambda: store.query(token, 1), lambda: store.queries(token),
                 lambda: store.answers(token)):  # fmt: skip
        refused(call, path, "query 1", token[:8], "query record")
    assert store.query(token, 0)["kind"] == "comparison"
    assert store.answers(token, after=1)[0][0] == 2
    db = raw(path)
    db.execute("UPDATE queries SET record = ? WHERE query_id = 1", (good,))
    db.execute("UPDATE answers SET chosen = 'choice: 1' WHERE query_id = 2")
    db.close()
    refused(lambda: store.answers(token), path, "query 2", "answer", "not valid JSON")
    assert [i for i, _, _ in store.answers(token, after=2)] == []
    db = raw(path)
    db.execute("UPDATE answers SET chosen = '{\"choice\": 0}' WHERE query_id = 2")
    db.close()
    assert [i for i, _, _ in store.answers(token)] == [0, 1, 2]  # repaired: every answer is back
    assert store.check() == []


def test_check_lists_every_damaged_record(tmp_path):
    path = tmp_path / "sessions.db"
    first, _, third = filled(path, sessions=3)
    assert SessionStore(path).check() == []
    db = raw(path)
    db.execute("UPDATE sessions SET settings = '{' WHERE token = ?", (first,))
    db.execute("UPDATE answers SET chosen = '' WHERE token = ? AND query_id = 1", (third,))
    db.close()
    problems = SessionStore(path).check()
    assert len(problems) == 2 and all(str(path) in problem for problem in problems)
    assert first[:8] in problems[0] and "settings" in problems[0]
    assert third[:8] in problems[1] and "query 1" in problems[1]


def test_a_record_error_names_the_file_the_session_and_the_query(tmp_path):
    store = SessionStore(tmp_path / "sessions.db")
    error = store.record_error("abcdefghijklmnop", "the settings have no 'seed'", query_id=3)
    message = str(error)
    assert isinstance(error, StoreError) and str(tmp_path / "sessions.db") in message
    assert "abcdefgh" in message and "abcdefghijklmnop" not in message and "query 3" in message


# -- the order of answers -----------------------------------------------------------------------


def test_answers_are_taken_in_the_order_asked(tmp_path):
    path = tmp_path / "sessions.db"
    (token,) = filled(path, queries=4, answered=1)
    store = SessionStore(path)
    with pytest.raises(OutOfOrderAnswerError) as caught:
        store.answer(token, 3, {"choice": 0})
    assert isinstance(caught.value, ValueError)
    assert (caught.value.query_id, caught.value.pending) == (3, 1)
    assert "query 1" in str(caught.value)
    assert store.n_answers(token) == 1 and store.next_query(token) == 1
    with pytest.raises(AlreadyAnsweredError):
        store.answer(token, 0, {"choice": 1})
    store.answer(token, 1, {"choice": 1})
    assert store.next_query(token) == 2


def test_a_missing_answer_before_later_ones_is_named_not_skipped(tmp_path):
    path = tmp_path / "sessions.db"
    (token,) = filled(path, queries=5, answered=4)
    db = raw(path)
    db.execute("DELETE FROM answers WHERE query_id = 1")
    db.close()
    store = SessionStore(path)
    for call in (lambda: store.answers(token), lambda: store.answers(token, after=1),
                 lambda: store.n_answers(token), lambda: store.next_query(token),
                 lambda: store.answer(token, 4, {"choice": 0}),
                 lambda: store.answer(token, 1, {"choice": 0})):  # fmt: skip
        refused(call, path, "query 1", "missing", token[:8])
    ids = [row[0] for row in raw(path).execute("SELECT query_id FROM answers ORDER BY 1")]
    assert ids == [0, 2, 3]  # the other answers are all there


def test_a_missing_query_or_an_answer_without_its_query_is_named(tmp_path):
    path = tmp_path / "sessions.db"
    (token,) = filled(path, queries=5, answered=2)
    db = raw(path)
    db.execute("DELETE FROM queries WHERE query_id = 3")
    db.close()
    store = SessionStore(path)
    for call in (lambda: store.queries(token), lambda: store.add_query(token, {"kind": "x"})):
        refused(call, path, "query 3", "missing")
    db = raw(path)
    db.execute("DELETE FROM queries WHERE query_id >= 1")
    db.close()
    refused(lambda: store.answers(token), path, "answer(s) to queries that are missing")


# -- the rest -----------------------------------------------------------------------------------


def test_a_closed_store_raises_store_errors(tmp_path):
    path = tmp_path / "sessions.db"
    (token,) = filled(path)
    store = SessionStore(path)
    store.close()
    for call in (store.sessions, lambda: store.answers(token),
                 lambda: store.answer(token, 2, 0), store.create_session):  # fmt: skip
        refused(call, path, "closed")


def test_tokens_never_look_like_command_line_options(tmp_path, monkeypatch):
    import secrets

    drawn = iter(["-looks-like-an-option", "fine-token"])
    monkeypatch.setattr(secrets, "token_urlsafe", lambda n: next(drawn))
    assert SessionStore(tmp_path / "s.db").create_session() == "fine-token"


def test_threads_answering_in_order_are_never_refused(tmp_path):
    store = SessionStore(tmp_path / "sessions.db")
    token = store.create_session()
    for _ in range(40):
        store.add_query(token, {"kind": "comparison"})
    failures = []

    def client():
        for query_id in range(40):
            try:
                store.answer(token, query_id, query_id)
            except (AlreadyAnsweredError, OutOfOrderAnswerError):
                continue
            except Exception as error:  # a thread's failure must fail the test
                failures.append(repr(error))

    threads = [threading.Thread(target=client) for _ in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert failures == []
    assert [a for _, _, a in store.answers(token)] == list(range(40))

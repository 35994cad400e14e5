"""Durable sessions of a person answering queries, in SQLite.

Every answer is committed (WAL journal, synchronous writes) before :meth:`SessionStore.answer`
returns, so nothing a person typed is lost to a crash after it is acknowledged. Each session
has an unguessable token; its queries are answered once each (a replayed answer is refused and
changes nothing) and in the order asked; a session survives restarts and resumes at its next
unanswered query.

For many server processes (``rewardlearn serve --workers N``, or servers on several machines),
:class:`rewardlearn.humans.PostgresSessionStore` keeps the same promises in PostgreSQL, and
:func:`rewardlearn.humans.open_store` opens either from a ``--db`` value.

Queries and answers are JSON documents: the store keeps them and enforces the order and the
one-answer rule, and :class:`rewardlearn.humans.SessionManager` gives them meaning.

What goes wrong with the file raises :class:`StoreError` (a ``ValueError``) naming the file
and what to do, never a raw ``sqlite3`` error: a locked database or a full disk (retry; the
write stored nothing), a read-only file or folder (opened read-only: reads and exports work,
writes are refused), a file that is not a session store, is corrupted or has lost a table
(restore it), and a hand-edited record that is not valid JSON or leaves a gap in a session's
queries or answers (every read of that session names the record instead of skipping it).
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import sqlite3
import threading
import time
from collections.abc import Iterator, Mapping

from rewardlearn.humans.store_file import (
    AlreadyAnsweredError,
    OutOfOrderAnswerError,
    StoreError,
    UnknownQueryError,
    UnknownSessionError,
    check_flag,
    check_path,
    check_timeout,
    connect,
    json_text,
    translate,
)

__all__ = [
    "AlreadyAnsweredError",
    "OutOfOrderAnswerError",
    "SessionStore",
    "StoreError",
    "UnknownQueryError",
    "UnknownSessionError",
]


def _short(token: str) -> str:
    return f"{token[:8]}..." if isinstance(token, str) else repr(token)


class SessionStore:
    """Sessions, their queries and their answers in one SQLite file.

    Safe to share between threads: every operation takes a lock and runs in its own
    transaction.

    Args:
        path: The database file (created if missing, unless ``read_only``).
        read_only: Open it for reading only (to export from a file that must not change).
            A file this process cannot write, or whose folder it cannot write, is opened
            read-only without asking.
        timeout: Seconds to wait for another process that holds the file's lock, after which
            the call raises a :class:`StoreError` with ``retry`` set.

    Attributes:
        path: The database file.
        read_only: Whether writes are refused; ``read_only_reason`` says why (None if not).

    Raises:
        StoreError: For a file that cannot be opened or is not a whole session store.
    """

    _VALID_ID = "typeof(query_id) = 'integer' AND query_id >= 0"  # a well-formed query id

    def __init__(
        self, path: str | os.PathLike, *, read_only: bool = False, timeout: float = 5.0
    ) -> None:
        self.path = check_path(path)
        read_only = check_flag(read_only, "read_only")
        self._lock = threading.Lock()
        self._timeout = check_timeout(timeout)
        self._db, self.read_only_reason = connect(
            self.path, read_only=read_only, timeout=self._timeout
        )
        self.read_only = self.read_only_reason is not None

    def close(self) -> None:
        """Close the database."""
        with self._lock:
            self._db.close()

    def record_error(self, token: str, problem: str, *, query_id: int | None = None) -> StoreError:
        """The error for a stored record that cannot be used, naming the file and the record.

        For callers that find a record unusable (settings without a key they need, say): the
        message says where it is and that nothing else is affected.

        Args:
            token: The session.
            problem: What is wrong with the record.
            query_id: The query whose record (or answer) it is, if any.
        """
        where = f"session {_short(token)}" + ("" if query_id is None else f", query {query_id}")
        return StoreError(
            f"session store {self.path}: {problem} ({where}): the file was damaged or edited; "
            "restore it from a backup, or repair that record (the other records are intact)",
            path=self.path,
        )

    def _load(self, text, what: str, token: str, query_id: int | None = None, *, kind=object):
        try:
            value = json.loads(text)
        except (TypeError, ValueError, RecursionError) as error:
            raise self.record_error(
                token, f"the {what} is not valid JSON ({error})", query_id=query_id
            ) from None
        if not isinstance(value, kind):
            raise self.record_error(token, f"the {what} is not a JSON object", query_id=query_id)
        return value

    def _fail(self, error: sqlite3.Error, unsaved: str | None) -> StoreError:
        return translate(error, self.path, unsaved=unsaved, timeout=self._timeout)

    @contextlib.contextmanager
    def _snapshot(self, *, unsaved: str | None = None) -> Iterator[sqlite3.Connection]:
        """A transaction: written (committed) only with ``unsaved``, what it stores."""
        if unsaved is not None and self.read_only:
            raise StoreError(
                f"session store {self.path} is read-only ({self.read_only_reason}): make the "
                f"file and its folder writable to change it (reading and exporting work); "
                f"{unsaved} was not stored", path=self.path,
            )  # fmt: skip
        with self._lock:
            try:
                self._db.execute("BEGIN" if unsaved is None else "BEGIN IMMEDIATE")
                try:
                    yield self._db
                    self._db.execute("COMMIT")
                except BaseException:
                    if self._db.in_transaction:
                        with contextlib.suppress(sqlite3.Error):
                            self._db.execute("ROLLBACK")
                    raise
            except sqlite3.Error as error:
                raise self._fail(error, unsaved) from error

    def _check_session(self, db: sqlite3.Connection, token: str) -> None:
        if (
            not isinstance(token, str)
            or not db.execute("SELECT 1 FROM sessions WHERE token = ?", (token,)).fetchone()
        ):
            raise UnknownSessionError(token)

    def _check_order(self, db: sqlite3.Connection, token: str) -> int:
        """The number of answers, after checking the ids of queries and answers count from 0.

        A gap (a record deleted by hand) would make later answers invisible to the readers
        that ask only for what is new, so it is an error, not something to skip.
        """
        n_queries, last_query, odd, n_answers, last_answer, orphans = db.execute(
            f"SELECT * FROM (SELECT COUNT(*), MAX(query_id), COUNT(*) - COUNT(CASE WHEN "
            f"{self._VALID_ID} THEN 1 END) FROM queries WHERE token = ?) AS asked, (SELECT "
            "COUNT(*), MAX(a.query_id), COUNT(*) - COUNT(q.query_id) FROM answers a LEFT JOIN "
            "queries q ON q.token = a.token AND q.query_id = a.query_id WHERE a.token = ?) AS "
            "given", (token, token)
        ).fetchone()  # one statement for both tables  # fmt: skip
        if odd:
            raise self.record_error(token, "a query id is not a non-negative integer")
        if orphans:
            raise self.record_error(token, f"{orphans} answer(s) to queries that are missing")
        for table, count, last in (("queries", n_queries, last_query),
                                   ("answers", n_answers, last_answer)):  # fmt: skip
            if count and last != count - 1:
                rows = db.execute(
                    f"SELECT query_id FROM {table} WHERE token = ? ORDER BY query_id", (token,)
                )
                missing = next(i for i, (found,) in enumerate(rows) if found != i)
                what = (
                    f"query {missing}" if table == "queries" else f"the answer to query {missing}"
                )
                raise self.record_error(
                    token, f"{what} is missing, though later {table} exist", query_id=missing
                )
        return int(n_answers)

    def create_session(self, settings: Mapping | None = None) -> str:
        """A new session; returns its unguessable token (256 random bits, never a leading "-").

        Args:
            settings: JSON-serialisable description of the session, kept with it.
        """
        token = "-"
        while token.startswith("-"):  # one that no command line takes for an option
            token = secrets.token_urlsafe(32)
        record = json_text({} if settings is None else settings, "settings", mapping=True)
        with self._snapshot(unsaved="the new session") as db:
            db.execute("INSERT INTO sessions VALUES (?, ?, ?)", (token, time.time(), record))
        return token

    def settings(self, token: str) -> dict:
        """The settings the session was created with (a JSON object)."""
        with self._snapshot() as db:
            self._check_session(db, token)
            (text,) = db.execute(
                "SELECT settings FROM sessions WHERE token = ?", (token,)
            ).fetchone()
        return self._load(text, "settings", token, kind=dict)

    def add_query(
        self, token: str, query: Mapping, *, expected_id: int | None = None
    ) -> int | None:
        """Store an unanswered query (a JSON object) for the session; returns its id.

        Ids count up from 0 in the order queries are added.

        Args:
            token: The session.
            query: The query.
            expected_id: Add it only as this id and only if every earlier query is answered;
                otherwise add nothing and return None. Checked in the same transaction as
                the insert, so two processes that both pick a next query add one.
        """
        record = json_text(query, "query", mapping=True)
        if expected_id is not None and (
            isinstance(expected_id, bool) or not isinstance(expected_id, int) or expected_id < 0
        ):
            raise ValueError(f"expected_id: expected None or a query id >= 0, got {expected_id!r}")
        with self._snapshot(unsaved="the query") as db:
            self._check_session(db, token)
            answered = self._check_order(db, token)
            (count,) = db.execute(
                "SELECT COUNT(*) FROM queries WHERE token = ?", (token,)
            ).fetchone()
            if expected_id is not None and (count != expected_id or answered != count):
                return None
            db.execute("INSERT INTO queries VALUES (?, ?, ?)", (token, count, record))
        return int(count)

    def _check_id(self, db: sqlite3.Connection, token: str, query_id) -> str:
        """The query's record; raises for an unknown session or query."""
        self._check_session(db, token)
        if isinstance(query_id, bool) or not isinstance(query_id, int):
            raise UnknownQueryError(query_id)
        if not 0 <= query_id < 2**62:  # beyond SQLite's integers: no such query
            raise UnknownQueryError(query_id)
        row = db.execute(
            "SELECT record FROM queries WHERE token = ? AND query_id = ?", (token, query_id)
        ).fetchone()
        if row is None:
            raise UnknownQueryError(query_id)
        return row[0]

    def query(self, token: str, query_id: int) -> dict:
        """The stored query.

        Raises:
            UnknownSessionError, UnknownQueryError: For a token or id that does not exist.
        """
        with self._snapshot() as db:
            text = self._check_id(db, token, query_id)
        return self._load(text, "query record", token, query_id, kind=dict)

    def answer(self, token: str, query_id: int, answer) -> None:
        """Record an answer (any JSON value), durably, before returning.

        Checking that the answer fits the query is the caller's business; the store refuses
        what no caller may do.

        Raises:
            UnknownSessionError, UnknownQueryError: For a token or query id that does not exist.
            AlreadyAnsweredError: If this query was answered before (nothing changes).
            OutOfOrderAnswerError: If an earlier query is unanswered (nothing changes).
            StoreError: If the file cannot take it (nothing was stored; see ``retry``).
        """
        with self._snapshot(unsaved="the answer") as db:
            self._check_id(db, token, query_id)
            chosen = json_text(answer, "answer")
            answered = self._check_order(db, token)
            if query_id < answered:
                raise AlreadyAnsweredError(f"query {query_id} of this session is already answered")
            if query_id > answered:
                raise OutOfOrderAnswerError(query_id, answered)
            db.execute(
                "INSERT INTO answers VALUES (?, ?, ?, ?)", (token, query_id, chosen, time.time())
            )

    def next_query(self, token: str) -> int | None:
        """The id of the first unanswered query, or None."""
        with self._snapshot() as db:
            self._check_session(db, token)
            answered = self._check_order(db, token)
            row = db.execute(
                "SELECT 1 FROM queries WHERE token = ? AND query_id = ?", (token, answered)
            ).fetchone()
        return None if row is None else answered

    def answers(self, token: str, *, after: int = -1, times: bool = False) -> list[tuple]:
        """``(query id, query, answer)`` of every answered query, in the order asked.

        Args:
            token: The session.
            after: Only queries with a larger id (to read what is new since a given one).
            times: Add the time each answer was stored (seconds since the epoch) to each.

        Raises:
            StoreError: If a record is not valid JSON, or an answer is missing before later
                ones (the message names the query; no answer is skipped).
        """
        with self._snapshot() as db:
            self._check_session(db, token)
            self._check_order(db, token)
            rows = db.execute(
                "SELECT q.query_id, q.record, a.chosen, a.received FROM queries q JOIN answers a "
                "ON a.token = q.token AND a.query_id = q.query_id "
                "WHERE q.token = ? AND q.query_id > ? ORDER BY q.query_id",
                (token, int(after)),
            ).fetchall()
        return [
            (int(i), self._load(record, "query record", token, i, kind=dict),
             self._load(chosen, "answer", token, i), *((float(at),) if times else ()))
            for i, record, chosen, at in rows
        ]  # fmt: skip

    def queries(self, token: str, *, after: int = -1) -> list[tuple[int, dict]]:
        """``(query id, query)`` of the session's queries, answered or not, in order.

        Args:
            token: The session.
            after: Only queries with a larger id.
        """
        with self._snapshot() as db:
            self._check_session(db, token)
            self._check_order(db, token)
            rows = db.execute(
                "SELECT query_id, record FROM queries WHERE token = ? AND query_id > ? "
                "ORDER BY query_id",
                (token, int(after)),
            ).fetchall()
        return [
            (int(i), self._load(record, "query record", token, i, kind=dict)) for i, record in rows
        ]

    def n_answers(self, token: str) -> int:
        """How many of the session's queries are answered."""
        with self._snapshot() as db:
            self._check_session(db, token)
            return self._check_order(db, token)

    def sessions(self) -> list[str]:
        """Tokens of every session, oldest first."""
        with self._snapshot() as db:
            rows = db.execute("SELECT token FROM sessions ORDER BY created").fetchall()
        return [row[0] for row in rows]

    def check(self) -> list[str]:
        """Every problem of the file and its records, one message each (empty: all is well).

        Reads the whole file (SQLite's ``quick_check``) and every record of every session;
        each message names what is wrong and what to do.
        """
        found = self._file_problems()
        if found:
            return found
        for token in self.sessions():
            for read in (self.settings, self.queries, self.answers):
                try:
                    read(token)
                except (StoreError, UnknownSessionError) as error:
                    found.append(str(error))
        return list(dict.fromkeys(found))

    def _file_problems(self) -> list[str]:
        """What SQLite's ``quick_check`` finds wrong with the file, one message each."""
        try:
            with self._snapshot() as db:
                problems = [row[0] for row in db.execute("PRAGMA quick_check")]
        except StoreError as error:
            return [str(error)]
        if problems != ["ok"]:
            return [f"session store {self.path} is corrupted ({problem}): restore it from a "
                    "backup" for problem in problems]  # fmt: skip
        return []

"""Durable sessions of a person answering queries, in SQLite.

Every answer is committed (WAL journal, synchronous writes) before :meth:`SessionStore.answer`
returns, so nothing a person typed is lost to a crash after it is acknowledged. Each session
has an unguessable token; a query can be answered once (a replayed answer is refused and
changes nothing); a session survives restarts and resumes at its next unanswered query.

Queries and answers are JSON documents: the store keeps them and enforces the order and the
one-answer rule, and :class:`rewardlearn.humans.InteractiveSession` gives them meaning.
"""

from __future__ import annotations

import json
import os
import secrets
import sqlite3
import threading
import time
from collections.abc import Mapping
from pathlib import Path

__all__ = ["AlreadyAnsweredError", "SessionStore", "UnknownQueryError", "UnknownSessionError"]

_SCHEMA = """
CREATE TABLE IF NOT EXISTS sessions (
    token TEXT PRIMARY KEY, created REAL NOT NULL, settings TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS queries (
    token TEXT NOT NULL REFERENCES sessions(token), query_id INTEGER NOT NULL,
    record TEXT NOT NULL, PRIMARY KEY (token, query_id));
CREATE TABLE IF NOT EXISTS answers (
    token TEXT NOT NULL, query_id INTEGER NOT NULL, chosen TEXT NOT NULL, received REAL NOT NULL,
    PRIMARY KEY (token, query_id), FOREIGN KEY (token, query_id) REFERENCES queries);
"""


class UnknownSessionError(KeyError):
    """No session has this token."""


class UnknownQueryError(KeyError):
    """The session has no query with this id."""


class AlreadyAnsweredError(ValueError):
    """The query was answered before; a second answer is refused."""


class SessionStore:
    """Sessions, their queries and their answers in one SQLite file.

    Safe to share between threads: every operation takes a lock and runs in its own
    transaction.

    Args:
        path: The database file (created if missing).
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        self._lock = threading.Lock()
        self._db = sqlite3.connect(self.path, check_same_thread=False, isolation_level=None)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=FULL")
        self._db.execute("PRAGMA foreign_keys=ON")
        self._db.executescript(_SCHEMA)

    def close(self) -> None:
        """Close the database."""
        with self._lock:
            self._db.close()

    def _write(self, statement: str, parameters: tuple) -> sqlite3.Cursor:
        with self._lock:
            self._db.execute("BEGIN IMMEDIATE")
            try:
                cursor = self._db.execute(statement, parameters)
                self._db.execute("COMMIT")
            except BaseException:
                self._db.execute("ROLLBACK")
                raise
            return cursor

    def _read(self, statement: str, parameters: tuple) -> list:
        with self._lock:
            return self._db.execute(statement, parameters).fetchall()

    def create_session(self, settings: Mapping | None = None) -> str:
        """A new session; returns its unguessable token (256 random bits).

        Args:
            settings: JSON-serialisable description of the session, kept with it.
        """
        token = secrets.token_urlsafe(32)
        self._write(
            "INSERT INTO sessions VALUES (?, ?, ?)",
            (token, time.time(), json.dumps(dict(settings or {}), allow_nan=False)),
        )
        return token

    def _check_session(self, token: str) -> None:
        if not isinstance(token, str) or not self._read(
            "SELECT 1 FROM sessions WHERE token = ?", (token,)
        ):
            raise UnknownSessionError(token)

    def settings(self, token: str) -> dict:
        """The settings the session was created with."""
        rows = self._read("SELECT settings FROM sessions WHERE token = ?", (token,))
        if not rows:
            raise UnknownSessionError(token)
        return json.loads(rows[0][0])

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
        self._check_session(token)
        record = json.dumps(dict(query), allow_nan=False)
        with self._lock:
            self._db.execute("BEGIN IMMEDIATE")
            try:
                (count,) = self._db.execute(
                    "SELECT COUNT(*) FROM queries WHERE token = ?", (token,)
                ).fetchone()
                if expected_id is not None:
                    (answered,) = self._db.execute(
                        "SELECT COUNT(*) FROM answers WHERE token = ?", (token,)
                    ).fetchone()
                    if count != expected_id or answered != count:
                        self._db.execute("ROLLBACK")
                        return None
                self._db.execute("INSERT INTO queries VALUES (?, ?, ?)", (token, count, record))
                self._db.execute("COMMIT")
            except BaseException:
                if self._db.in_transaction:
                    self._db.execute("ROLLBACK")
                raise
        return int(count)

    def query(self, token: str, query_id: int) -> dict:
        """The stored query.

        Raises:
            UnknownSessionError, UnknownQueryError: For a token or id that does not exist.
        """
        self._check_session(token)
        if isinstance(query_id, bool) or not isinstance(query_id, int):
            raise UnknownQueryError(query_id)
        if not 0 <= query_id < 2**62:  # beyond SQLite's integers: no such query
            raise UnknownQueryError(query_id)
        rows = self._read(
            "SELECT record FROM queries WHERE token = ? AND query_id = ?", (token, query_id)
        )
        if not rows:
            raise UnknownQueryError(query_id)
        return json.loads(rows[0][0])

    def answer(self, token: str, query_id: int, answer) -> None:
        """Record an answer (any JSON value), durably, before returning.

        Checking that the answer fits the query is the caller's business; the store refuses
        what no caller may do.

        Raises:
            UnknownSessionError, UnknownQueryError: For a token or query id that does not exist.
            AlreadyAnsweredError: If this query was answered before (nothing changes).
        """
        self.query(token, query_id)
        try:
            self._write(
                "INSERT INTO answers VALUES (?, ?, ?, ?)",
                (token, query_id, json.dumps(answer, allow_nan=False), time.time()),
            )
        except sqlite3.IntegrityError:
            raise AlreadyAnsweredError(
                f"query {query_id} of this session is already answered"
            ) from None

    def next_query(self, token: str) -> int | None:
        """The id of the first unanswered query, or None."""
        self._check_session(token)
        rows = self._read(
            "SELECT q.query_id FROM queries q LEFT JOIN answers a "
            "ON a.token = q.token AND a.query_id = q.query_id "
            "WHERE q.token = ? AND a.query_id IS NULL ORDER BY q.query_id LIMIT 1",
            (token,),
        )
        return int(rows[0][0]) if rows else None

    def answers(self, token: str, *, after: int = -1) -> list[tuple[int, dict, object]]:
        """``(query id, query, answer)`` of every answered query, in the order asked.

        Args:
            token: The session.
            after: Only queries with a larger id (to read what is new since a given one).
        """
        self._check_session(token)
        rows = self._read(
            "SELECT q.query_id, q.record, a.chosen FROM queries q JOIN answers a "
            "ON a.token = q.token AND a.query_id = q.query_id "
            "WHERE q.token = ? AND q.query_id > ? ORDER BY q.query_id",
            (token, int(after)),
        )
        return [(int(i), json.loads(record), json.loads(chosen)) for i, record, chosen in rows]

    def queries(self, token: str, *, after: int = -1) -> list[tuple[int, dict]]:
        """``(query id, query)`` of the session's queries, answered or not, in order.

        Args:
            token: The session.
            after: Only queries with a larger id.
        """
        self._check_session(token)
        rows = self._read(
            "SELECT query_id, record FROM queries WHERE token = ? AND query_id > ? "
            "ORDER BY query_id",
            (token, int(after)),
        )
        return [(int(i), json.loads(record)) for i, record in rows]

    def n_answers(self, token: str) -> int:
        """How many of the session's queries are answered."""
        self._check_session(token)
        (count,) = self._read("SELECT COUNT(*) FROM answers WHERE token = ?", (token,))[0]
        return int(count)

    def sessions(self) -> list[str]:
        """Tokens of every session, oldest first."""
        return [row[0] for row in self._read("SELECT token FROM sessions ORDER BY created", ())]

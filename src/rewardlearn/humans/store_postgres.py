"""Durable sessions in PostgreSQL, for many server processes on one store; and :func:`open_store`.

:class:`PostgresSessionStore` keeps the promises of the SQLite :class:`SessionStore`, and
runs the very same statements on the same three tables (only the connection, the
transactions and the locks differ), so what one store refuses the other refuses too:

* An answer is committed before :meth:`~SessionStore.answer` returns: every connection
  sets ``synchronous_commit = on``, so COMMIT returns once the server has flushed its
  write-ahead log (a server run with ``fsync = off`` breaks that promise; don't).
* One next query and one answer per query, across any number of processes and machines:
  every write (adding a query, answering one) runs in a READ COMMITTED transaction that
  first locks its session's row (``SELECT ... FROM sessions ... FOR UPDATE``), then counts
  the queries and answers and checks ``expected_id`` and the order. Two processes that add
  the next query, or answer the same query, at once take turns on that lock, and the second
  sees the first's committed row and adds nothing (``add_query`` returns None) or is refused
  (:class:`AlreadyAnsweredError`). The lock is per session, so writes to different sessions
  run in parallel (SQLite has one writer for the whole file). The primary keys on
  ``(token, query_id)`` stay as a second line: a duplicate that slipped past would be refused
  by the server, and mapped to the same errors.
* Reads run in REPEATABLE READ, READ ONLY transactions: one snapshot per call, as SQLite's
  read transactions, so a read never sees half of another process's write.

Each store holds a few connections (``pool_size``), taken by one operation at a time, so the
threads of one server process share them; closing the store closes them.
"""

from __future__ import annotations

import contextlib
import os
import threading
import time
from collections.abc import Iterator

from rewardlearn.humans.store import SessionStore
from rewardlearn.humans.store_file import (
    AlreadyAnsweredError,
    StoreError,
    UnknownSessionError,
    check_flag,
    check_timeout,
)
from rewardlearn.humans.store_postgres_db import (
    connect,
    describe,
    import_psycopg,
    is_url,
    prepare_layout,
    translate,
    url,
)

__all__ = ["PostgresSessionStore", "is_url", "open_store"]


def open_store(
    location: str | os.PathLike, *, read_only: bool = False, timeout: float = 5.0
) -> SessionStore:
    """The session store at ``location``: PostgreSQL for a URL, else an SQLite file.

    Args:
        location: ``postgresql://user[:password]@host[:port]/dbname[?options]`` (or
            ``postgres://``), or the path of an SQLite file.
        read_only: Open it for reading only.
        timeout: Seconds to wait for another process's lock (and, for PostgreSQL, to connect).

    Raises:
        StoreError: For a store that cannot be opened or is not a whole session store.
        ImportError: For a URL without the psycopg driver installed.
    """
    if isinstance(location, (str, os.PathLike)) and is_url(os.fspath(location)):
        return PostgresSessionStore(url(os.fspath(location)), read_only=read_only, timeout=timeout)
    return SessionStore(location, read_only=read_only, timeout=timeout)


class _Transaction:
    """A connection inside one transaction, taking the SQLite store's ``?`` placeholders."""

    def __init__(self, db, writing: bool) -> None:
        self._db, self.writing = db, writing

    def execute(self, statement: str, parameters=None):
        return self._db.execute(statement.replace("?", "%s"), parameters)


class PostgresSessionStore(SessionStore):
    """Sessions, their queries and their answers in a PostgreSQL database.

    The same methods, return values and errors as :class:`SessionStore` (of which it is a
    kind, so a :class:`SessionManager` and the web app take either). Safe to share between
    threads, and between processes and machines on one database.

    Args:
        location: ``postgresql://user[:password]@host[:port]/dbname``; libpq's query
            parameters work (``?options=-csearch_path%3Dname`` puts the tables in a schema).
            The tables are created on the first connection if missing.
        read_only: Refuse writes (to export from a store that must not change). A server
            that takes no writes (a standby) is opened read-only without asking.
        timeout: Seconds to wait for another connection's lock on a session, for a free
            connection, and to connect; then the call raises a :class:`StoreError` with
            ``retry`` set.
        pool_size: How many connections the store holds at most.

    Attributes:
        path: The URL with its password left out (what messages name).
        read_only: Whether writes are refused; ``read_only_reason`` says why (None if not).

    Raises:
        StoreError: For a server that cannot be reached or a database whose tables are not
            a session store's.
        ImportError: Without the psycopg driver (``pip install 'rewardlearn[postgres]'``).
    """

    _VALID_ID = "query_id >= 0"

    def __init__(
        self,
        location: str,
        *,
        read_only: bool = False,
        timeout: float = 5.0,
        pool_size: int = 5,
    ) -> None:
        if not isinstance(location, str) or not is_url(location):
            raise ValueError(f"location: expected a postgresql:// URL, got {location!r}")
        if isinstance(pool_size, bool) or not isinstance(pool_size, int) or pool_size < 1:
            raise ValueError(f"pool_size: expected an integer >= 1, got {pool_size!r}")
        self._psycopg = import_psycopg()
        self._url = url(location)
        self.path = describe(self._url)
        read_only = check_flag(read_only, "read_only")
        self._timeout = check_timeout(timeout)
        self._pool_size, self._idle, self._opened = pool_size, [], 0
        self._closed = False
        self._changed = threading.Condition()
        db = connect(self._url, self.path, timeout=self._timeout)
        try:
            reason = prepare_layout(db, self.path, writable=not read_only)
        except BaseException:
            db.close()
            raise
        self.read_only_reason = "opened with read_only=True" if read_only else reason
        self.read_only = self.read_only_reason is not None
        self._idle.append(db)
        self._opened = 1

    def close(self) -> None:
        """Close the store's connections (one in use closes when its operation ends)."""
        with self._changed:
            self._closed = True
            idle, self._idle = self._idle, []
            self._opened -= len(idle)
            self._changed.notify_all()
        for db in idle:
            db.close()

    def record_error(self, token: str, problem: str, *, query_id: int | None = None) -> StoreError:
        """The error for a stored record that cannot be used, naming the store and the record.

        Args:
            token: The session.
            problem: What is wrong with the record.
            query_id: The query whose record (or answer) it is, if any.
        """
        short = f"{token[:8]}..." if isinstance(token, str) else repr(token)
        where = f"session {short}" + ("" if query_id is None else f", query {query_id}")
        return StoreError(
            f"session store {self.path}: {problem} ({where}): the record was damaged or "
            "edited; restore it from a backup, or repair that record (the others are intact)"
        )

    def _closed_error(self, unsaved: str | None) -> StoreError:
        lost = f"; {unsaved} was not stored" if unsaved else ""
        return StoreError(f"session store {self.path} is closed: open it again{lost}")

    def _acquire(self, unsaved: str | None):
        """A connection of the pool (one opened if none is free and the pool has room)."""
        deadline = time.monotonic() + max(self._timeout, 1.0)
        with self._changed:
            while True:
                if self._closed:
                    raise self._closed_error(unsaved)
                if self._idle:
                    return self._idle.pop()
                if self._opened < self._pool_size:
                    self._opened += 1
                    break
                left = deadline - time.monotonic()
                if left <= 0:
                    lost = f"; {unsaved} was not stored" if unsaved else ""
                    raise StoreError(
                        f"session store {self.path}: all {self._pool_size} connections stayed "
                        f"busy for {self._timeout:g} s: retry{lost}", retry=True,
                    )  # fmt: skip
                self._changed.wait(left)
        try:
            return connect(self._url, self.path, timeout=self._timeout)
        except BaseException:
            with self._changed:
                self._opened -= 1
                self._changed.notify()
            raise

    def _release(self, db) -> None:
        idle = self._psycopg.pq.TransactionStatus.IDLE
        usable = not db.closed and not db.broken and db.info.transaction_status == idle
        with self._changed:
            if usable and not self._closed:
                self._idle.append(db)
                db = None
            else:
                self._opened -= 1
            self._changed.notify()
        if db is not None:
            db.close()

    def _fail(self, error, unsaved: str | None) -> StoreError:
        if getattr(error, "sqlstate", None) == "23505" and unsaved == "the answer":
            return AlreadyAnsweredError("this query of the session is already answered")
        if isinstance(error, self._psycopg.InterfaceError) and self._closed:
            return self._closed_error(unsaved)
        return translate(error, self.path, unsaved=unsaved, timeout=self._timeout)

    @contextlib.contextmanager
    def _snapshot(self, *, unsaved: str | None = None) -> Iterator[_Transaction]:
        """A transaction: a write (row locks, committed) only with ``unsaved``, what it stores."""
        if unsaved is not None and self.read_only:
            raise StoreError(
                f"session store {self.path} is read-only ({self.read_only_reason}): open it "
                f"for writing to change it (reading and exporting work); {unsaved} was not "
                "stored"
            )  # fmt: skip
        psycopg, writing = self._psycopg, unsaved is not None
        idle = psycopg.pq.TransactionStatus.IDLE
        db = self._acquire(unsaved)
        try:
            db.execute("BEGIN" if writing else "BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY")
            try:
                yield _Transaction(db, writing=writing)
                db.execute("COMMIT")
            except BaseException:
                if not db.closed and db.info.transaction_status != idle:
                    with contextlib.suppress(psycopg.Error):
                        db.execute("ROLLBACK")
                raise
        except psycopg.Error as error:
            raise self._fail(error, unsaved) from error
        finally:
            self._release(db)

    def _check_session(self, db: _Transaction, token: str) -> None:
        """Raise for an unknown token; in a write, lock the session's row until the commit."""
        if not isinstance(token, str) or "\x00" in token:
            raise UnknownSessionError(token)
        lock = " FOR UPDATE" if db.writing else ""
        if not db.execute(f"SELECT 1 FROM sessions WHERE token = ?{lock}", (token,)).fetchone():
            raise UnknownSessionError(token)

    def _file_problems(self) -> list[str]:
        """Whether the tables can be read (PostgreSQL checks its own pages)."""
        try:
            with self._snapshot() as db:
                db.execute("SELECT COUNT(*) FROM sessions").fetchone()
        except StoreError as error:
            return [str(error)]
        return []

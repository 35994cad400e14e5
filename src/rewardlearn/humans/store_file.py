"""Opening a session store's SQLite file, and the errors of a file that cannot do its job.

A store is refused, with a :class:`StoreError` that names the file and what to do, when the
file is not an SQLite database, is truncated or corrupted, belongs to another program, or has
lost some of its tables (a lost table is never recreated empty over the sessions that remain).
A file that this process cannot write, or whose folder it cannot write (a WAL journal needs
its ``-wal`` and ``-shm`` files there), is opened read-only: everything can be read and
exported, and every write raises a :class:`StoreError` saying why.
"""

from __future__ import annotations

import json
import math
import numbers
import os
import sqlite3
import urllib.parse
from collections.abc import Mapping
from pathlib import Path

__all__ = [
    "AlreadyAnsweredError",
    "OutOfOrderAnswerError",
    "StoreError",
    "UnknownQueryError",
    "UnknownSessionError",
    "check_flag",
    "check_path",
    "check_timeout",
    "json_text",
]

APPLICATION_ID = 0x524C5353  # "RLSS" in the header of every store this package creates
USER_VERSION = 1  # the layout below

TABLES = {
    "sessions": ("token", "created", "settings"),
    "queries": ("token", "query_id", "record"),
    "answers": ("token", "query_id", "chosen", "received"),
}

SCHEMA = (
    "CREATE TABLE sessions (token TEXT PRIMARY KEY, created REAL NOT NULL, settings TEXT NOT NULL)",
    "CREATE TABLE queries (token TEXT NOT NULL REFERENCES sessions(token), "
    "query_id INTEGER NOT NULL, record TEXT NOT NULL, PRIMARY KEY (token, query_id))",
    "CREATE TABLE answers (token TEXT NOT NULL, query_id INTEGER NOT NULL, chosen TEXT NOT NULL, "
    "received REAL NOT NULL, PRIMARY KEY (token, query_id), "
    "FOREIGN KEY (token, query_id) REFERENCES queries)",
)

_RESTORE = "restore it from a backup"


class UnknownSessionError(KeyError, ValueError):
    """No session has this token (a ``KeyError`` for lookups, a ``ValueError`` for callers)."""

    def __str__(self) -> str:
        return "token: no session has this token"


class UnknownQueryError(KeyError, ValueError):
    """The session has no query with this id (a ``KeyError`` and a ``ValueError``)."""

    def __str__(self) -> str:
        return f"query_id: the session has no query {self.args[0]!r}"


class AlreadyAnsweredError(ValueError):
    """The query was answered before; a second answer is refused."""


class OutOfOrderAnswerError(ValueError):
    """An earlier query of the session is unanswered; answers are taken in the order asked.

    Attributes:
        query_id: The query whose answer was refused.
        pending: The first unanswered query, the one to answer now.
    """

    def __init__(self, query_id: int, pending: int) -> None:
        super().__init__(
            f"query {query_id} of this session cannot be answered before query {pending}, "
            "which is unanswered: answer the queries in the order asked"
        )
        self.query_id, self.pending = query_id, pending


class StoreError(ValueError):
    """The session store's file cannot do what was asked.

    The message names the file, what is wrong and what to do; a write that raises it stored
    nothing.

    Attributes:
        path: The database file.
        retry: Whether the same call may succeed later as it is (the file was locked by
            another process, or the disk was full), rather than after the file is repaired,
            restored or made writable.
    """

    def __init__(self, message: str, *, path: str | os.PathLike | None = None, retry=False):
        super().__init__(message)
        self.path = None if path is None else Path(path)
        self.retry = bool(retry)


# SQLite's primary result codes, and how older Pythons (no sqlite_errorcode) spell them
_BUSY, _LOCKED, _READONLY, _IOERR, _CORRUPT, _FULL, _CANTOPEN, _NOTADB = 5, 6, 8, 10, 11, 13, 14, 26
_WORDS = (("locked", _BUSY), ("readonly", _READONLY), ("disk I/O", _IOERR),
          ("malformed", _CORRUPT), ("full", _FULL), ("unable to open", _CANTOPEN),
          ("not a database", _NOTADB))  # fmt: skip


def translate(
    error: sqlite3.Error, path: Path, *, unsaved: str | None = None, timeout: float = 0.0
) -> StoreError:
    """The :class:`StoreError` for an error of SQLite on the store at ``path``.

    Args:
        error: What SQLite raised.
        path: The database file.
        unsaved: What the failed call would have stored ("the answer"), or None for a read.
        timeout: How long the call waited for another process's lock.
    """
    text = str(error)
    code = getattr(error, "sqlite_errorcode", None)
    if code is None:
        code = next((value for word, value in _WORDS if word in text), 0)
    code &= 0xFF
    lost = f"; {unsaved} was not stored" if unsaved else ""
    if isinstance(error, sqlite3.ProgrammingError) and "closed" in text:
        return StoreError(f"session store {path} is closed: open it again{lost}", path=path)
    if code in (_BUSY, _LOCKED):
        return StoreError(
            f"session store {path} is locked by another process (waited {timeout:g} s): retry, "
            f"or stop the program that holds it{lost}", path=path, retry=True,
        )  # fmt: skip
    if code == _READONLY:
        return StoreError(
            f"session store {path} is read-only ({text}): make the file and its folder "
            f"writable, or open it with read_only=True to read and export it{lost}", path=path,
        )  # fmt: skip
    if code in (_FULL, _IOERR):
        return StoreError(
            f"session store {path} could not be {'written' if unsaved else 'read'} ({text}): "
            f"free disk space (or check the disk) and retry{lost}", path=path, retry=True,
        )  # fmt: skip
    if code in (_CORRUPT, _NOTADB):
        return StoreError(
            f"session store {path} is corrupted or not a rewardlearn session store ({text}): "
            f"{_RESTORE}{lost}", path=path,
        )  # fmt: skip
    if code == _CANTOPEN:
        return StoreError(
            f"session store {path} cannot be opened ({text}): check that the file and its "
            f"folder exist and can be read (and written, to change it){lost}", path=path,
        )  # fmt: skip
    if "no such table" in text or "no such column" in text:
        return StoreError(
            f"session store {path} lacks part of its layout ({text}): it was damaged or "
            f"edited; {_RESTORE}{lost}", path=path,
        )  # fmt: skip
    return StoreError(f"session store {path}: {text}{lost}", path=path)


def _sniff(path: Path) -> None:
    """Refuses, before SQLite sees it, a file that is not SQLite or is visibly truncated."""
    try:
        with open(path, "rb") as file:
            header = file.read(100)
        size = path.stat().st_size
    except FileNotFoundError:
        return
    except OSError as error:
        raise StoreError(
            f"session store {path} cannot be read ({error.strerror}): make it readable",
            path=path,
        ) from None
    if not header:
        return  # an empty file is a new store
    if len(header) < 100 or not header.startswith(b"SQLite format 3\x00"):
        raise StoreError(
            f"session store {path} is not an SQLite database, so not a rewardlearn session "
            f"store: check the path, or {_RESTORE}", path=path,
        )  # fmt: skip
    page_size = int.from_bytes(header[16:18], "big")
    page_size = 65536 if page_size == 1 else page_size
    pages = int.from_bytes(header[28:32], "big")
    valid = header[24:28] == header[92:96]  # the header's page count is current
    wal = Path(f"{path}-wal")
    if valid and pages and not (wal.exists() and wal.stat().st_size) and size < pages * page_size:
        raise StoreError(
            f"session store {path} is truncated ({size} of {pages * page_size} bytes): "
            f"{_RESTORE}", path=path,
        )  # fmt: skip


def _writable(path: Path) -> str | None:
    """Why the existing store at ``path`` cannot be written here, or None."""
    if not os.access(path, os.W_OK):
        return "the file is not writable"
    folder = path.parent
    if not os.access(folder, os.W_OK | os.X_OK):
        journal = [Path(f"{path}-{end}") for end in ("wal", "shm")]
        if not all(file.exists() and os.access(file, os.W_OK) for file in journal):
            return f"its folder {folder} is not writable"
    return None


def connect(
    path: Path, *, read_only: bool, timeout: float
) -> tuple[sqlite3.Connection, str | None]:
    """An open, checked connection to the store, and why it is read-only (None: writable).

    Args:
        path: The database file; created if missing (unless ``read_only``).
        read_only: Open it for reading only.
        timeout: Seconds to wait for another process's lock.

    Raises:
        StoreError: For a file that cannot be opened or is not a whole session store.
    """
    _sniff(path)
    exists = path.exists()
    if read_only and not exists:
        raise StoreError(f"session store {path} does not exist: check the path", path=path)
    reason = "opened with read_only=True" if read_only else (_writable(path) if exists else None)
    wal = Path(f"{path}-wal")
    options = {"check_same_thread": False, "isolation_level": None, "timeout": timeout}
    db = None
    try:
        if reason is None:
            db = sqlite3.connect(path, **options)
            db.execute("PRAGMA journal_mode=WAL")
            db.execute("PRAGMA synchronous=FULL")
        else:
            uri = f"file:{urllib.parse.quote(str(path.absolute()))}?mode=ro"
            db = sqlite3.connect(uri, uri=True, **options)
            try:
                db.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()
            except sqlite3.OperationalError:
                if wal.exists() and wal.stat().st_size:  # it would go unread: refuse
                    raise StoreError(
                        f"session store {path} cannot be read: its write-ahead log {wal} "
                        f"needs an index file ({path}-shm) that cannot be made here "
                        f"({reason}): make the folder writable to read it", path=path,
                    ) from None  # fmt: skip
                db.close()  # a read-only folder: no -shm can be made, and none is needed
                db = sqlite3.connect(uri + "&immutable=1", uri=True, **options)
        db.execute("PRAGMA foreign_keys=ON")
        _check_layout(db, path, writable=reason is None)
    except sqlite3.Error as error:
        if db is not None:
            db.close()
        failure = translate(error, path, timeout=timeout)
        if reason is not None:
            failure = StoreError(
                f"{failure} (it is read-only: {reason})", path=path, retry=failure.retry
            )
        raise failure from None
    except BaseException:
        if db is not None:
            db.close()
        raise
    return db, reason


def _tables(db: sqlite3.Connection) -> set[str]:
    rows = db.execute("SELECT name FROM sqlite_master WHERE type = 'table'").fetchall()
    return {name for (name,) in rows}


def _check_layout(db: sqlite3.Connection, path: Path, *, writable: bool) -> None:
    """Creates the tables of a new store; refuses a file with other tables or lost ones."""
    (application,) = db.execute("PRAGMA application_id").fetchone()
    (version,) = db.execute("PRAGMA user_version").fetchone()
    if application not in (0, APPLICATION_ID):
        raise StoreError(
            f"session store {path} belongs to another program (application id "
            f"{application:#x}): pass the path of a rewardlearn session store", path=path,
        )  # fmt: skip
    if application == APPLICATION_ID and version > USER_VERSION:
        raise StoreError(
            f"session store {path} was written by a newer rewardlearn (layout {version}): "
            "upgrade rewardlearn to open it", path=path,
        )  # fmt: skip
    tables = _tables(db)
    if not tables and application == 0:  # a new (or empty) file
        if not writable:
            for statement in SCHEMA:  # an empty store: reads find nothing
                db.execute(statement.replace("CREATE TABLE", "CREATE TEMP TABLE", 1))
            return
        db.execute("BEGIN IMMEDIATE")
        try:
            if not _tables(db):  # another process may have created them meanwhile
                for statement in SCHEMA:
                    db.execute(statement)
                db.execute(f"PRAGMA application_id = {APPLICATION_ID}")
                db.execute(f"PRAGMA user_version = {USER_VERSION}")
            db.execute("COMMIT")
        except BaseException:
            if db.in_transaction:
                db.execute("ROLLBACK")
            raise
        tables = _tables(db)
    missing = sorted(set(TABLES) - tables)
    if missing and application == 0 and not tables & set(TABLES):
        raise StoreError(
            f"session store {path} is an SQLite database of something else (tables "
            f"{', '.join(sorted(tables))}): pass the path of a rewardlearn session store",
            path=path,
        )  # fmt: skip
    if missing:
        raise StoreError(
            f"session store {path} has lost its {' and '.join(missing)} "
            f"table{'s' * (len(missing) > 1)}: it was damaged or edited; {_RESTORE} (nothing "
            "was changed)", path=path,
        )  # fmt: skip
    for table, columns in TABLES.items():
        found = {row[1] for row in db.execute(f"PRAGMA table_info({table})")}
        if not found >= set(columns):
            raise StoreError(
                f"session store {path}: its {table} table lacks the column(s) "
                f"{', '.join(sorted(set(columns) - found))}: it was damaged or edited; "
                f"{_RESTORE}", path=path,
            )  # fmt: skip
    if writable and application == 0:  # a store of an earlier release: mark it as one
        db.execute(f"PRAGMA application_id = {APPLICATION_ID}")
        db.execute(f"PRAGMA user_version = {USER_VERSION}")


def check_path(path) -> Path:
    """``path`` (a str or ``os.PathLike``) as a ``Path``, else ``TypeError`` naming it."""
    if isinstance(path, bytes) or not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path: expected a file path (str or os.PathLike), got {path!r}")
    text = os.fspath(path)
    if isinstance(text, bytes) or not text or "\x00" in text:
        raise ValueError(f"path: expected the path of a file, got {text!r}")
    if os.path.isdir(text):
        raise ValueError(f"path: {text} is a folder; expected the path of the store's file")
    return Path(text)


def json_text(value, name: str, *, mapping: bool = False) -> str:
    """``value`` as JSON text (finite numbers, string keys), else an error naming ``name``.

    Args:
        value: The value to store.
        name: The argument it came from.
        mapping: Whether it must be a JSON object (a ``Mapping``).
    """
    if mapping and not isinstance(value, Mapping):
        raise TypeError(f"{name}: expected a JSON object (a dict), got {type(value).__name__}")
    try:
        return json.dumps(dict(value) if mapping else value, allow_nan=False)
    except (TypeError, ValueError, RecursionError) as error:
        raise ValueError(
            f"{name}: expected JSON data (finite numbers, strings, lists and objects with "
            f"string keys): {error}"
        ) from None


def check_flag(value, name: str) -> bool:
    """``value`` if it is a bool (numpy's too), else ``TypeError`` naming ``name``."""
    if type(value).__name__ not in ("bool", "bool_"):
        raise TypeError(f"{name}: expected True or False, got {value!r}")
    return bool(value)


def check_timeout(timeout) -> float:
    """``timeout`` in seconds, a finite non-negative number."""
    if isinstance(timeout, bool) or not isinstance(timeout, numbers.Real):
        raise TypeError(f"timeout: expected seconds as a number, got {timeout!r}")
    if not (math.isfinite(timeout) and timeout >= 0):
        raise ValueError(f"timeout: expected a finite number of seconds >= 0, got {timeout}")
    return float(timeout)

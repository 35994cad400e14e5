"""Connecting to a PostgreSQL session store, its tables, and the errors of a server.

The layout is the SQLite store's (:data:`rewardlearn.humans.store_file.SCHEMA`): the tables
``sessions``, ``queries`` and ``answers`` in the connection's current schema (the URL's
``options=-csearch_path=NAME`` picks another). They are created on the first connection to
a database that lacks them, under a transaction-level advisory lock, so that many server
processes starting at once create them once. Records are kept as JSON text, as in SQLite,
so that a record edited by hand into something that is not JSON is named, not hidden.

What goes wrong with the server raises :class:`StoreError` naming the store (its URL, the
password left out) and what to do, never a raw ``psycopg`` error: a server that cannot be
reached, a lock held too long, a full disk or too many connections (``retry`` set), a
login refused, a database that does not exist, a role without the rights it needs, a read
only server (a standby), and tables that belong to something else or lost a column.
"""

from __future__ import annotations

import urllib.parse

from rewardlearn.humans.store_file import TABLES, StoreError

__all__ = ["SCHEMA", "connect", "describe", "import_psycopg", "is_url", "translate"]

SCHEMES = ("postgresql", "postgres")

SCHEMA = (
    "CREATE TABLE IF NOT EXISTS sessions (token TEXT PRIMARY KEY, "
    "created DOUBLE PRECISION NOT NULL, settings TEXT NOT NULL)",
    "CREATE TABLE IF NOT EXISTS queries (token TEXT NOT NULL REFERENCES sessions(token), "
    "query_id BIGINT NOT NULL, record TEXT NOT NULL, PRIMARY KEY (token, query_id))",
    "CREATE TABLE IF NOT EXISTS answers (token TEXT NOT NULL, query_id BIGINT NOT NULL, "
    "chosen TEXT NOT NULL, received DOUBLE PRECISION NOT NULL, PRIMARY KEY (token, query_id), "
    "FOREIGN KEY (token, query_id) REFERENCES queries)",
)

LAYOUT_LOCK = 0x524C5353  # the advisory lock that serialises creating the tables ("RLSS")

_RESTORE = "restore it from a backup"


def is_url(location) -> bool:
    """Whether ``location`` (a str or path) is a ``postgresql://`` or ``postgres://`` URL.

    A URL that went through ``pathlib.Path`` (``postgresql:/user@host/db``, one slash lost)
    counts too; :func:`url` puts the slash back.
    """
    text = str(location)
    return any(text.startswith(f"{scheme}:/") for scheme in SCHEMES)


def url(location) -> str:
    """``location`` as a URL, with the ``//`` that ``pathlib.Path`` folds to ``/`` restored."""
    text = str(location)
    scheme, rest = text.split(":", 1)
    return f"{scheme}://{rest.lstrip('/')}" if not rest.startswith("//") else text


def describe(location: str) -> str:
    """The URL without its password (what messages and ``store.path`` show)."""
    parts = urllib.parse.urlsplit(location)
    if parts.password is None:
        netloc = parts.netloc
    else:
        netloc = parts.netloc.rsplit("@", 1)[1]
        user = parts.username or ""
        netloc = f"{user}:***@{netloc}" if user else f":***@{netloc}"
    query = urllib.parse.parse_qsl(parts.query, keep_blank_values=True)
    query = [(key, "***" if key == "password" else value) for key, value in query]
    return urllib.parse.urlunsplit(
        (parts.scheme, netloc, parts.path, urllib.parse.urlencode(query), "")
    )


def import_psycopg():
    """The ``psycopg`` module (version 3), or an ``ImportError`` saying how to install it."""
    try:
        import psycopg
    except ImportError as error:
        raise ImportError(
            "a PostgreSQL session store needs the psycopg driver: "
            f"pip install 'rewardlearn[postgres]' ({error})"
        ) from None
    return psycopg


_RETRY_CLASSES = ("08", "53", "57", "40")  # connection, resources, shutdown, serialisation


def translate(error, where: str, *, unsaved: str | None = None, timeout: float = 0.0):
    """The :class:`StoreError` for an error of ``psycopg`` on the store at ``where``.

    Args:
        error: What psycopg raised.
        where: The store's URL, password left out.
        unsaved: What the failed call would have stored ("the answer"), or None for a read.
        timeout: How long the call waited for a lock.
    """
    psycopg = import_psycopg()
    state = getattr(error, "sqlstate", None) or ""
    text = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
    lost = f"; {unsaved} was not stored" if unsaved else ""
    store = f"session store {where}"
    if isinstance(error, psycopg.InterfaceError) and "closed" in text:
        return StoreError(f"{store} is closed: open it again{lost}", retry=False)
    if state in ("55P03", "57014"):  # lock_not_available, query_canceled (by lock_timeout)
        return StoreError(
            f"{store} is locked by another connection (waited {timeout:g} s): retry, or end "
            f"the transaction that holds it{lost}", retry=True,
        )  # fmt: skip
    if not state and isinstance(error, psycopg.OperationalError):  # a refused connection
        if "database" in text and "does not exist" in text:
            state = "3D000"
        elif "authentication failed" in text or "pg_hba.conf" in text or "role" in text:
            state = "28000"
    if state in ("28000", "28P01"):
        return StoreError(f"{store} refused the login ({text}): check the user and password")
    if state == "3D000":
        return StoreError(
            f"{store}: the database does not exist ({text}): create it (createdb NAME) or "
            "check the URL"
        )  # fmt: skip
    if state == "25006":
        return StoreError(
            f"{store} is read-only ({text}): connect to the primary server to change it, or "
            f"open it with read_only=True to read and export it{lost}"
        )  # fmt: skip
    if state == "42501":
        return StoreError(
            f"{store}: the role may not do this ({text}): grant it SELECT, INSERT (and "
            f"CREATE on the schema, for a new store){lost}"
        )  # fmt: skip
    if state in ("42P01", "42703", "3F000"):
        return StoreError(
            f"{store} lacks part of its layout ({text}): it was damaged or edited; "
            f"{_RESTORE}{lost}"
        )  # fmt: skip
    if state[:2] in _RETRY_CLASSES or isinstance(error, psycopg.OperationalError):
        lost = (
            f"; {unsaved} may not have been stored: retry (an answer stored already is "
            "refused as a replay, so retrying is safe)" if unsaved and state[:2] == "08"
            else lost
        )  # fmt: skip
        return StoreError(
            f"{store} could not {'be written' if unsaved else 'be read'} ({text}): check that "
            f"the server runs and can be reached, and retry{lost}", retry=True,
        )  # fmt: skip
    return StoreError(f"{store}: {text}{lost}")


def _configure(db, timeout: float) -> None:
    """Per-connection settings: commits wait for the disk, lock waits end after ``timeout``."""
    waited = max(1, round(timeout * 1000))  # lock_timeout 0 would mean "wait for ever"
    db.execute(f"SET synchronous_commit = on; SET lock_timeout = {waited}")


def connect(location: str, where: str, *, timeout: float):
    """An open connection to the store (autocommit: the store writes BEGIN and COMMIT).

    Args:
        location: The URL, as given.
        where: The URL without its password, for messages.
        timeout: Seconds to wait to connect, and for another connection's lock.

    Raises:
        StoreError: For a server that cannot be reached or refuses the login.
    """
    psycopg = import_psycopg()
    try:
        db = psycopg.connect(
            location, autocommit=True, connect_timeout=max(2, round(timeout))
        )  # fmt: skip
    except psycopg.Error as error:
        raise translate(error, where, timeout=timeout) from None
    except Exception as error:  # a malformed URL (psycopg.ProgrammingError is a psycopg.Error)
        raise StoreError(f"session store {where}: not a usable URL ({error})") from None
    try:
        _configure(db, timeout)
    except psycopg.Error as error:
        db.close()
        raise translate(error, where, timeout=timeout) from None
    return db


def prepare_layout(db, where: str, *, writable: bool) -> str | None:
    """Create the tables if missing (once, under an advisory lock); check the ones found.

    Returns:
        Why the store is read-only on this server (a standby, say), or None.

    Raises:
        StoreError: For tables of another program, lost tables or columns, or a read-only
            server without the tables.
    """
    psycopg = import_psycopg()
    try:
        (read_only,) = db.execute("SHOW transaction_read_only").fetchone()
        reason = None if read_only == "off" else "the server takes no writes (a standby?)"
        found = _columns(db)
        if not found and writable and reason is None:
            db.execute("BEGIN")
            try:
                db.execute("SELECT pg_advisory_xact_lock(%s)", (LAYOUT_LOCK,))
                for statement in SCHEMA:
                    db.execute(statement)
                db.execute("COMMIT")
            except BaseException:
                db.execute("ROLLBACK")
                raise
            found = _columns(db)
    except psycopg.Error as error:
        raise translate(error, where) from None
    if not found:
        raise StoreError(
            f"session store {where} holds no session store (no sessions, queries or answers "
            "tables) and is read-only: check the URL (and search_path)"
        )  # fmt: skip
    for table in found:
        if not found[table] >= set(TABLES[table]):
            raise StoreError(
                f"session store {where}: its {table} table lacks the column(s) "
                f"{', '.join(sorted(set(TABLES[table]) - found[table]))}: it belongs to "
                f"something else, or was damaged or edited; use another schema or database, "
                f"or {_RESTORE}"
            )  # fmt: skip
    missing = sorted(set(TABLES) - set(found))
    if missing:
        raise StoreError(
            f"session store {where} has lost its {' and '.join(missing)} "
            f"table{'s' * (len(missing) > 1)}: it was damaged or edited; {_RESTORE} (nothing "
            "was changed)"
        )  # fmt: skip
    return reason


def _columns(db) -> dict[str, set[str]]:
    """The columns of the store's tables found in the current schema, by table."""
    rows = db.execute(
        "SELECT table_name, column_name FROM information_schema.columns "
        "WHERE table_schema = current_schema() AND table_name = ANY(%s)",
        (list(TABLES),),
    ).fetchall()
    found: dict[str, set[str]] = {}
    for table, column in rows:
        found.setdefault(table, set()).add(column)
    return found

"""Session stores for the tests: an SQLite file, and a schema on a real PostgreSQL server.

``store_location`` runs a test on both (a path, then a ``postgresql://`` URL);
``postgres_url`` on PostgreSQL only. Each test gets a fresh SQLite file or schema, so no test
sees another's sessions. The server is the one REWARDLEARN_POSTGRES_URL names, else a
throwaway cluster made for the test session (see ``tests/postgres_server.py``), else the
PostgreSQL tests skip (fail with REWARDLEARN_POSTGRES_TESTS=required).
"""

import os

import pytest

from postgres_server import Cluster, drop_schema, find_initdb, required, with_schema


def _unavailable(reason: str):
    if required():
        pytest.fail(f"REWARDLEARN_POSTGRES_TESTS=required, but {reason}")
    pytest.skip(reason)


@pytest.fixture(scope="session")
def postgres_server():
    """The URL of a PostgreSQL server the tests may make schemas on."""
    try:
        import psycopg  # noqa: F401
    except ImportError:
        _unavailable("psycopg is not installed (pip install 'rewardlearn[postgres]')")
    url = os.environ.get("REWARDLEARN_POSTGRES_URL")
    if url:
        yield url
        return
    initdb = find_initdb()
    if initdb is None:
        _unavailable("no PostgreSQL: set REWARDLEARN_POSTGRES_URL or install postgresql")
    cluster = Cluster(initdb)
    try:
        url = cluster.start()
    except (OSError, RuntimeError, ValueError) as error:
        cluster.stop()
        _unavailable(f"a throwaway PostgreSQL cluster did not start: {error}")
    try:
        yield url
    finally:
        cluster.stop()


@pytest.fixture
def postgres_url(postgres_server):
    """A URL whose tables go to a new, empty schema (dropped after the test)."""
    name, url = with_schema(postgres_server)
    yield url
    drop_schema(postgres_server, name)


@pytest.fixture(params=["sqlite", "postgresql"])
def store_location(request, tmp_path):
    """Where a test's store lives: an SQLite file's path, then a PostgreSQL URL."""
    if request.param == "sqlite":
        return str(tmp_path / "sessions.db")
    return request.getfixturevalue("postgres_url")

"""A PostgreSQL server for the tests: the one REWARDLEARN_POSTGRES_URL names, or a throwaway one.

Without the variable, a cluster is made with the ``initdb`` of Debian's packages
(``/usr/lib/postgresql/*/bin``) in a temporary folder, listening on 127.0.0.1 only, and
stopped and deleted at the end of the test session; as root its programs run as the
``postgres`` user. Without either, the PostgreSQL tests skip, unless
REWARDLEARN_POSTGRES_TESTS=required, where they fail.
"""

from __future__ import annotations

import glob
import os
import shutil
import socket
import subprocess
import tempfile
import urllib.parse
import uuid

__all__ = ["Cluster", "drop_schema", "find_initdb", "required", "with_schema"]


def required() -> bool:
    """Whether a missing server must fail the tests rather than skip them."""
    return os.environ.get("REWARDLEARN_POSTGRES_TESTS", "").lower() == "required"


def find_initdb() -> str | None:
    """Debian's newest ``initdb`` (or one on PATH), or None."""
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"), key=_version)
    return found[-1] if found else shutil.which("initdb")


def _version(path: str) -> tuple:
    part = path.split("/")[-3]
    return tuple(int(x) for x in part.split(".") if x.isdigit())


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class Cluster:
    """A throwaway cluster: ``start()`` returns its URL, ``stop()`` removes every trace."""

    def __init__(self, initdb: str) -> None:
        self.bin = os.path.dirname(initdb)
        self.folder = tempfile.mkdtemp(prefix="rewardlearn-pg-")
        self.data = os.path.join(self.folder, "data")
        self.port = _free_port()
        self.as_root = os.geteuid() == 0

    def _run(self, *command: str, timeout: float = 60) -> None:
        prefix = ["runuser", "-u", "postgres", "--"] if self.as_root else []
        done = subprocess.run(
            [*prefix, *command], capture_output=True, text=True, timeout=timeout, cwd=self.folder
        )
        if done.returncode:
            raise RuntimeError(f"{' '.join(command)} failed:\n{done.stdout}\n{done.stderr}")

    def start(self) -> str:
        if self.as_root:
            shutil.chown(self.folder, "postgres", "postgres")
        self._run(
            os.path.join(self.bin, "initdb"), "-D", self.data, "-U", "postgres",
            "--auth=trust", "-E", "UTF8", "--no-sync",
        )  # fmt: skip
        options = (
            f"-p {self.port} -k {self.folder} -c listen_addresses=127.0.0.1 "
            "-c max_connections=200 -c shared_buffers=32MB"
        )
        self._run(
            os.path.join(self.bin, "pg_ctl"), "start", "-w", "-t", "60", "-D", self.data,
            "-l", os.path.join(self.folder, "server.log"), "-o", options,
        )  # fmt: skip
        return f"postgresql://postgres@127.0.0.1:{self.port}/postgres"

    def stop(self) -> None:
        try:
            if os.path.exists(os.path.join(self.data, "postmaster.pid")):
                self._run(
                    os.path.join(self.bin, "pg_ctl"), "stop", "-D", self.data, "-m", "fast"
                )  # fmt: skip
        finally:
            shutil.rmtree(self.folder, ignore_errors=True)


def with_schema(url: str) -> tuple[str, str]:
    """A new empty schema on the server at ``url``: its name, and a URL whose tables go there."""
    import psycopg

    name = f"t_{uuid.uuid4().hex[:16]}"
    with psycopg.connect(url, autocommit=True) as db:
        db.execute(f"CREATE SCHEMA {name}")
    parts = urllib.parse.urlsplit(url)
    query = urllib.parse.parse_qsl(parts.query)
    query = [(k, v) for k, v in query if k != "options"] + [("options", f"-csearch_path={name}")]
    return name, urllib.parse.urlunsplit(parts._replace(query=urllib.parse.urlencode(query)))


def drop_schema(url: str, name: str) -> None:
    """Drop a schema made by :func:`with_schema` (the sessions of one test)."""
    import psycopg

    with psycopg.connect(url, autocommit=True) as db:
        db.execute(f"DROP SCHEMA IF EXISTS {name} CASCADE")

"""``rewardlearn serve``, ``ask`` and ``export``: sessions with a person."""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import errno
import json
import os
import socket
import urllib.parse
from collections.abc import Iterator
from pathlib import Path

from rewardlearn.cli.common import DEFAULT_DB, UsageError, existing_file, flag_message
from rewardlearn.cli.envnames import env_help, resolve_env

__all__ = [
    "ask",
    "checked_settings",
    "export",
    "serve",
    "session_arguments",
    "session_settings",
    "store_location",
    "worker_app",
]

LOOPBACK = ("127.0.0.1", "localhost", "::1")
WORKER_CONFIG = "REWARDLEARN_SERVE_WORKER"  # how ``serve --workers N`` tells its processes
_BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def store_location(value: str | os.PathLike) -> Path | str:
    """A ``--db`` value: a ``postgresql://`` URL (as a str), else the path of an SQLite file.

    A URL that argparse already made a ``Path`` (one of its slashes folded) is restored.
    """
    from rewardlearn.humans.store_postgres import is_url, url

    return url(os.fspath(value)) if is_url(os.fspath(value)) else Path(value)


def _shown(db: Path | str) -> str:
    """The ``--db`` value for messages: a URL without its password."""
    from rewardlearn.humans.store_postgres_db import describe

    return str(db) if isinstance(db, Path) else describe(db)


def session_arguments(parser: argparse.ArgumentParser, command: str) -> None:
    """The options of a new session (``serve`` and ``ask``)."""
    from rewardlearn.active import ACQUISITIONS
    from rewardlearn.humans.kinds import kind_names

    parser.add_argument("--env", default="driver", metavar="NAME", help=env_help(command))
    parser.add_argument(
        "--query", default="comparison", choices=kind_names(), metavar="KIND",
        help="kind of question; critique, estop and demonstration need a grid --env, "
        "language the driver --env and the language extra",
    )  # fmt: skip
    parser.add_argument(
        "--acquisition", default="mutual_information", choices=sorted(ACQUISITIONS), metavar="NAME",
        help="how the next question is chosen",
    )  # fmt: skip
    parser.add_argument("--queries", type=int, default=20, help="questions per session")
    parser.add_argument(
        "--beta",
        type=float,
        default=None,
        help="rationality of the person (default: the domain's own)",
    )
    parser.add_argument(
        "--critique-path", default=None, metavar="HOW",
        help="how a critique query's path is chosen: information_gain (the path whose marks "
        "are expected to tell most about the reward) or posterior_sample (one posterior "
        "sample's greedy path); default: information_gain",
    )  # fmt: skip
    parser.add_argument(
        "--db", type=store_location, default=Path(DEFAULT_DB), metavar="FILE|URL",
        help="the session store: an SQLite file, or postgresql://user@host:port/dbname "
        "(pip install 'rewardlearn[postgres]') for many server processes",
    )  # fmt: skip
    if command == "serve":
        parser.add_argument(
            "--workers", type=int, default=1, metavar="N",
            help="server processes sharing the port and the store (default 1)",
        )  # fmt: skip


def session_settings(arguments: argparse.Namespace) -> dict:
    """The session settings the options ask for."""
    settings = {"env": arguments.env, "query": arguments.query,
                "acquisition": arguments.acquisition, "queries": arguments.queries}  # fmt: skip
    if arguments.beta is not None:
        settings["beta"] = arguments.beta
    if getattr(arguments, "critique_path", None) is not None:
        settings["critique_path"] = arguments.critique_path
    return settings


def checked_settings(arguments: argparse.Namespace, command: str) -> dict:
    """The session settings, checked before any file is made; errors name the flag."""
    from rewardlearn.humans.settings import SessionSettings

    resolve_env(arguments.env, command)
    settings = session_settings(arguments)
    try:
        SessionSettings.from_dict(dict(settings), draw_seed=False)
    except (ValueError, TypeError) as error:
        message = flag_message(error)
        if message.startswith("critique_path:"):
            message = "--critique-path" + message.removeprefix("critique_path")
        raise UsageError(message) from None
    return settings


@contextlib.contextmanager
def new_store_removed_on_failure(path: Path | str) -> Iterator[None]:
    """Delete the store at ``path`` if this block made it, failed, and left it empty.

    A PostgreSQL store (a URL) is left as it is: its tables may serve other processes.
    """
    if not isinstance(path, Path):
        yield
        return
    made = not path.exists()
    try:
        yield
    except BaseException:
        if made and path.exists() and _holds_no_sessions(path):
            for name in (path, *(path.with_name(path.name + end) for end in
                                 ("-wal", "-shm", "-journal"))):  # fmt: skip
                name.unlink(missing_ok=True)
        raise


def _holds_no_sessions(path: Path) -> bool:
    from rewardlearn.humans import SessionStore

    try:
        store = SessionStore(path, read_only=True)
    except (ValueError, OSError):
        return False  # not ours to judge: leave it
    try:
        return not store.sessions()
    finally:
        store.close()


def listening_port(host: str, port: int) -> int:
    """``port`` if ``host`` can listen on it (a free one for 0), else a one-line error."""
    if not 0 <= port <= 65535:
        raise UsageError(f"--port: expected 0 to 65535, got {port}")
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as uvicorn does
        try:
            probe.bind((host, port))
        except socket.gaierror:
            raise UsageError(f"--host: unknown address {host!r}") from None
        except OSError as error:
            if error.errno == errno.EADDRINUSE:
                raise UsageError(
                    f"--port: {host}:{port} is already in use; choose another with --port "
                    "(--port 0 picks a free one)"
                ) from None
            raise UsageError(f"--host: cannot listen on {host}:{port} ({error.strerror})") from None
        return probe.getsockname()[1]


def _load_study(path: Path):
    from rewardlearn.humans.study import load_study

    existing_file(path, "--study")
    try:
        return load_study(path)
    except (ValueError, TypeError) as error:
        message = flag_message(error)
        raise UsageError(
            message if message.startswith("--study") else f"--study: {message}"
        ) from None


def serve(arguments: argparse.Namespace) -> int:
    """``rewardlearn serve``: the web page where people answer queries."""
    from rewardlearn.humans import SessionManager
    from rewardlearn.web import serve as serve_page

    study = None
    if arguments.study is not None:  # the study's own settings replace the options
        study = _load_study(arguments.study)
        settings = dict(study.settings)
    else:
        settings = checked_settings(arguments, "serve")
    workers = getattr(arguments, "workers", 1)
    if workers < 1:
        raise UsageError(f"--workers: expected 1 or more server processes, got {workers}")
    port = listening_port(arguments.host, arguments.port)
    host = f"[{arguments.host}]" if ":" in arguments.host else arguments.host
    where = f"http://{host}:{port}/"
    with new_store_removed_on_failure(arguments.db):
        SessionManager(arguments.db, settings).store.close()
        if arguments.host not in LOOPBACK:
            print(f"warning: listening on {arguments.host}, reachable from other machines")
        processes = f", {workers} processes" if workers > 1 else ""
        print(f"rewardlearn serve: {where} (sessions in {_shown(arguments.db)}{processes}); "
              "Ctrl-C stops", flush=True)  # fmt: skip
        if study is not None:
            key = urllib.parse.quote(study.experimenter_key, safe="")
            print(f"experimenter page: {where}experimenter?key={key}", flush=True)
        try:
            if workers > 1:
                _serve_workers(arguments, settings, port, study, workers)
            else:
                serve_page(arguments.db, settings, host=arguments.host, port=port, study=study)
        except SystemExit as stop:  # uvicorn exits when it cannot listen after all
            if stop.code not in (0, None):
                raise UsageError(f"--port: could not listen on {arguments.host}:{port}") from None
            raise
    return 0


def _serve_workers(arguments, settings: dict, port: int, study, workers: int) -> None:
    """Run ``workers`` server processes under uvicorn's supervisor, on one listening socket.

    uvicorn binds the socket once, hands it to each process it spawns, restarts a process
    that dies, and stops them all on Ctrl-C. Each process builds its own app (and its own
    connections to the store) with :func:`worker_app`, from what this one leaves in the
    environment: the store, the settings and the study, its experimenter key included.
    Each process gets one BLAS thread, unless the environment sets their number.
    """
    try:
        import uvicorn
    except ImportError as error:
        raise ImportError(
            f"serving needs the 'web' extra: pip install 'rewardlearn[web]' ({error})"
        ) from None
    config = {"db": str(arguments.db), "settings": settings, "host": arguments.host,
              "study": None if study is None else dataclasses.asdict(study)}  # fmt: skip
    # N processes already fill the cores: a BLAS thread pool in each would only oversubscribe them
    threads = {name: "1" for name in _BLAS_THREADS if name not in os.environ}
    previous = os.environ.get(WORKER_CONFIG)
    os.environ.update({WORKER_CONFIG: json.dumps(config), **threads})
    try:
        uvicorn.run(
            "rewardlearn.cli.sessions:worker_app", factory=True, workers=workers,
            host=arguments.host, port=port, log_level="warning", timeout_keep_alive=60,
        )  # fmt: skip
    finally:
        for name in threads:
            os.environ.pop(name, None)
        if previous is None:
            os.environ.pop(WORKER_CONFIG, None)
        else:
            os.environ[WORKER_CONFIG] = previous


def worker_app():
    """The app of one of ``serve --workers N``'s processes (uvicorn calls it in each)."""
    from rewardlearn.humans.study import Study
    from rewardlearn.web import create_app

    config = json.loads(os.environ[WORKER_CONFIG])
    study = None if config["study"] is None else Study(**config["study"])
    loopback = ["127.0.0.1", "localhost", "[::1]", "::1"]  # as serve() allows on loopback
    return create_app(
        store_location(config["db"]), config["settings"], study=study,
        allowed_hosts=loopback if config["host"] in LOOPBACK else None,
    )  # fmt: skip


def ask(arguments: argparse.Namespace) -> int:
    """``rewardlearn ask``: answer a session's queries in the terminal."""
    settings = checked_settings(arguments, "ask")
    if (arguments.session is not None and isinstance(arguments.db, Path)
            and not arguments.db.exists()):  # fmt: skip
        raise UsageError(f"--db: no session store at {arguments.db} to resume --session from")
    with new_store_removed_on_failure(arguments.db):
        return _ask(arguments, settings)


def _ask(arguments: argparse.Namespace, settings: dict) -> int:
    from rewardlearn.humans import SessionManager
    from rewardlearn.humans.interactive import InvalidAnswerError, NothingToUndoError
    from rewardlearn.humans.store import AlreadyAnsweredError
    from rewardlearn.humans.terminal import parse, render, render_estimate

    manager = SessionManager(arguments.db, settings)
    if arguments.session is not None:
        try:
            manager.store.settings(arguments.session)
        except KeyError:
            raise UsageError(
                f"--session: {_shown(arguments.db)} has no session with this token"
            ) from None
    token = arguments.session or manager.create()
    resume = f"rewardlearn ask --db {_shown(arguments.db)} --session {token}"
    print(f"session {token}\n(resume later with: {resume})\n")
    state = manager.state(token)
    domain = manager.domain(token)
    while state["query"] is not None:
        print(render(state, domain))
        try:
            text = input("> ")
        except (EOFError, KeyboardInterrupt):
            print(f"\nStopped; every answer given is saved. Resume with: {resume}")
            return 0
        if text.strip().lower() == "u":  # undo the last answer; that question comes again
            try:
                state = manager.undo(token, state["query"]["id"])
                print("  undone: here is that question again\n")
            except (NothingToUndoError, AlreadyAnsweredError) as error:
                print(f"  nothing to undo: {error}")
            continue
        try:
            answer = parse(text, state["query"], domain)
        except ValueError as error:
            print(f"  not an answer: {error}")
            continue
        try:
            state = manager.answer(token, state["query"]["id"], answer)
        except AlreadyAnsweredError:
            print("  this question was answered elsewhere (the web page, say); moving on")
            state = manager.state(token)
            continue
        except InvalidAnswerError as error:
            print(f"  not an answer: {error}")
            continue
        print("saved. Current estimate (mean [95% interval]):")
        print(render_estimate(state) + "\n")
    print(render(state, domain))
    if arguments.export is not None:
        arguments.export.parent.mkdir(parents=True, exist_ok=True)
        from rewardlearn.data.io import atomic_write_text

        atomic_write_text(arguments.export, manager.export(token))
        print(f"wrote {arguments.export}")
    return 0


def export(arguments: argparse.Namespace) -> int:
    """``rewardlearn export``: a stored session as a feedback dataset."""
    from rewardlearn.data.io import atomic_write_text
    from rewardlearn.humans import SessionManager, open_store

    db = store_location(arguments.db)  # a URL, though the option's type made it a Path
    if isinstance(db, Path) and not db.exists():
        raise ValueError(f"--db: no session store at {db}")
    store = open_store(db, read_only=True)  # exporting never writes
    try:
        settings = store.settings(arguments.session)
    except KeyError:
        raise ValueError(f"--session: {_shown(db)} has no session with this token") from None
    manager = SessionManager(store, {k: settings[k] for k in ("env", "query") if k in settings})
    arguments.out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(arguments.out, manager.export(arguments.session))
    print(f"wrote {arguments.out} ({len(manager.feedback(arguments.session))} feedback items)")
    return 0

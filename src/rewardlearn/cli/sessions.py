"""``rewardlearn serve``, ``ask`` and ``export``: sessions with a person."""

from __future__ import annotations

import argparse
from pathlib import Path

from rewardlearn.cli.common import DEFAULT_DB

__all__ = ["ask", "export", "serve", "session_arguments", "session_settings"]


def session_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of a new session (``serve`` and ``ask``)."""
    from rewardlearn.active import ACQUISITIONS
    from rewardlearn.humans.domains import DOMAINS
    from rewardlearn.humans.kinds import kind_names

    parser.add_argument(
        "--env", default="driver", help=f"query domain: {', '.join(DOMAINS)} or a registered grid"
    )
    parser.add_argument("--query", default="comparison", choices=kind_names())
    parser.add_argument("--acquisition", default="mutual_information", choices=sorted(ACQUISITIONS))
    parser.add_argument("--queries", type=int, default=20, help="questions per session")
    parser.add_argument("--beta", type=float, default=None, help="rationality of the person")
    parser.add_argument("--db", type=Path, default=Path(DEFAULT_DB), help="the session store")


def session_settings(arguments: argparse.Namespace) -> dict:
    """The session settings the options ask for."""
    settings = {"env": arguments.env, "query": arguments.query,
                "acquisition": arguments.acquisition, "queries": arguments.queries}  # fmt: skip
    if arguments.beta is not None:
        settings["beta"] = arguments.beta
    return settings


def serve(arguments: argparse.Namespace) -> int:
    """``rewardlearn serve``: the web page where people answer queries."""
    from rewardlearn.humans import SessionManager
    from rewardlearn.web import serve as serve_page

    settings = session_settings(arguments)
    SessionManager(arguments.db, settings)  # bad settings fail here, before listening
    where = f"http://{arguments.host}:{arguments.port}/"
    if arguments.host not in ("127.0.0.1", "localhost", "::1"):
        print(f"warning: listening on {arguments.host}, reachable from other machines")
    print(f"rewardlearn serve: {where} (sessions in {arguments.db}); Ctrl-C stops", flush=True)
    serve_page(arguments.db, settings, host=arguments.host, port=arguments.port)
    return 0


def ask(arguments: argparse.Namespace) -> int:
    """``rewardlearn ask``: answer a session's queries in the terminal."""
    from rewardlearn.humans import SessionManager
    from rewardlearn.humans.interactive import InvalidAnswerError
    from rewardlearn.humans.store import AlreadyAnsweredError
    from rewardlearn.humans.terminal import parse, render, render_estimate

    manager = SessionManager(arguments.db, session_settings(arguments))
    if arguments.session is not None:
        manager.store.settings(arguments.session)  # an unknown token stops here
    token = arguments.session or manager.create()
    resume = f"rewardlearn ask --db {arguments.db} --session {token}"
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
    from rewardlearn.humans import SessionManager, SessionStore

    if not arguments.db.exists():
        raise ValueError(f"--db: no session store at {arguments.db}")
    store = SessionStore(arguments.db, read_only=True)  # exporting never writes
    try:
        settings = store.settings(arguments.session)
    except KeyError:
        raise ValueError(f"--session: {arguments.db} has no session with this token") from None
    manager = SessionManager(store, {k: settings[k] for k in ("env", "query") if k in settings})
    arguments.out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(arguments.out, manager.export(arguments.session))
    print(f"wrote {arguments.out} ({len(manager.feedback(arguments.session))} feedback items)")
    return 0

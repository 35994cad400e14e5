"""The ``rewardlearn`` command line, one module per group of commands."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import rewardlearn as rl
from rewardlearn.cli.common import DEFAULT_DB
from rewardlearn.cli.learning import experiment_active, learn_posterior
from rewardlearn.cli.sessions import ask, export, serve, session_arguments
from rewardlearn.cli.worlds import ALGORITHMS, demo, irl, list_envs, world_arguments

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="rewardlearn", description="Learn reward functions from human feedback."
    )
    parser.add_argument("--version", action="version", version=f"rewardlearn {rl.__version__}")
    commands = parser.add_subparsers(dest="command", required=True)

    demo = commands.add_parser(
        "demo",
        help="plan an expert, roll out demonstrations, learn the reward back, print and plot",
    )
    world_arguments(demo)
    demo.add_argument(
        "--out", type=Path, default=Path("demo-output"), help="folder for the PNGs and demos.json"
    )

    irl = commands.add_parser(
        "irl", help="learn a reward from demonstrations and compare it with the true one"
    )
    irl.add_argument("--algo", choices=sorted(ALGORITHMS), default="maxent", help="the method")
    world_arguments(irl)
    irl.add_argument(
        "--out", type=Path, default=Path("irl-output"), help="folder for the reward heatmaps"
    )

    learn = commands.add_parser(
        "learn", help="fit a posterior over reward weights from a saved feedback file"
    )
    learn.add_argument("--feedback", type=Path, required=True, help="a JSON-lines feedback file")
    learn.add_argument(
        "--env", default=None, help="registered environment (needed for demonstrations)"
    )
    learn.add_argument("--prior", choices=("sphere", "gaussian"), default="sphere")
    learn.add_argument("--samples", type=int, default=4000, help="posterior samples to keep")
    learn.add_argument("--seed", type=int, default=0)
    learn.add_argument(
        "--out", type=Path, default=Path("learn-output"), help="folder for the marginals plot"
    )

    experiment = commands.add_parser("experiment", help="run a reproducible experiment")
    kinds = experiment.add_subparsers(dest="experiment", required=True)
    active = kinds.add_parser("active", help="alignment against queries for acquisition functions")
    active.add_argument("--env", default="driver", choices=("driver",))
    active.add_argument(
        "--acquisition", default="mutual_information,volume_removal,volume_removal_rss17,random",
        help="comma-separated acquisition functions",
    )  # fmt: skip
    active.add_argument("--queries", type=int, default=30)
    active.add_argument("--seeds", type=int, default=10)
    active.add_argument("--out", type=Path, default=Path("experiment-output"))

    commands.add_parser("envs", help="list the registered environments")

    serve = commands.add_parser(
        "serve", help="run the web page where a person answers queries (needs the 'web' extra)"
    )
    session_arguments(serve)
    serve.add_argument("--host", default="127.0.0.1", help="address to listen on (loopback)")
    serve.add_argument("--port", type=int, default=8000)

    ask = commands.add_parser("ask", help="answer a session's queries in the terminal")
    session_arguments(ask)
    ask.add_argument("--session", default=None, help="token of a session to resume")
    ask.add_argument("--export", type=Path, default=None, help="write the feedback here at the end")

    export = commands.add_parser("export", help="write a stored session's feedback dataset")
    export.add_argument("--db", type=Path, default=Path(DEFAULT_DB), help="the session store")
    export.add_argument("--session", required=True, help="token of the session")
    export.add_argument("--out", type=Path, required=True, help="the JSON-lines file to write")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``rewardlearn`` script; returns the exit status."""
    arguments = _parser().parse_args(argv)
    try:
        if arguments.command == "envs":
            return list_envs()
        if arguments.command == "irl":
            return irl(arguments)
        if arguments.command == "learn":
            return learn_posterior(arguments)
        if arguments.command == "experiment":
            return experiment_active(arguments)
        if arguments.command == "serve":
            return serve(arguments)
        if arguments.command == "ask":
            return ask(arguments)
        if arguments.command == "export":
            return export(arguments)
        return demo(arguments)
    except (ValueError, ImportError, OSError) as error:  # unknown tokens and store faults too
        print(f"rewardlearn {arguments.command}: {error}", file=sys.stderr)
        return 2

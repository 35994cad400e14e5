"""The ``rewardlearn`` command line, one module per group of commands.

Every command exits with 0 on success, 2 for a command line it cannot run (a one-line
message on standard error that names the flag at fault, no traceback) and 130 when
interrupted.
"""

from __future__ import annotations

from collections.abc import Sequence

from rewardlearn.cli.common import flag_message, print_error

__all__ = ["main"]

USAGE_ERROR = 2
INTERRUPTED = 130


def _run(arguments) -> int:
    from rewardlearn.cli.deep import imitate
    from rewardlearn.cli.learning import experiment_active, learn_posterior
    from rewardlearn.cli.rewards import evaluate
    from rewardlearn.cli.rlhf import rlhf
    from rewardlearn.cli.sessions import ask, export, serve
    from rewardlearn.cli.sweep import sweep
    from rewardlearn.cli.teach import teach
    from rewardlearn.cli.worlds import demo, irl, list_envs

    commands = {
        "envs": lambda _: list_envs(), "demo": demo, "irl": irl, "evaluate": evaluate,
        "learn": learn_posterior, "experiment": experiment_active, "serve": serve,
        "ask": ask, "export": export, "imitate": imitate, "rlhf": rlhf, "teach": teach,
        "sweep": sweep,
    }  # fmt: skip
    return commands[arguments.command](arguments)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``rewardlearn`` script; returns the exit status."""
    from rewardlearn.cli.parser import build_parser

    arguments = build_parser().parse_args(argv)
    try:
        return _run(arguments)
    except (ValueError, ImportError, OSError) as error:  # unknown tokens and store faults too
        print_error(arguments.command, flag_message(error, arguments))
        return USAGE_ERROR
    except KeyboardInterrupt:
        print_error(arguments.command, "interrupted")
        return INTERRUPTED

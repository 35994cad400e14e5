"""What every command shares: the optional 'cli' extra, tables, progress bars and errors."""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

__all__ = [
    "DEFAULT_DB",
    "UsageError",
    "existing_file",
    "flag_message",
    "print_error",
    "print_table",
    "progress_bar",
    "require_cli_extra",
    "stderr_console",
]

DEFAULT_DB = "rewardlearn-sessions.db"
"""The session store that ``serve``, ``ask`` and ``export`` use unless told otherwise."""

_EXTRA_HINT = "this command needs the 'cli' extra: pip install 'rewardlearn[cli]'"


class UsageError(ValueError):
    """A command line the command cannot run; the message starts with the flag at fault."""


def require_cli_extra() -> None:
    """Exit with the install hint when the 'cli' extra (rich, matplotlib) is missing."""
    try:
        import matplotlib  # noqa: F401
        import rich  # noqa: F401
    except ImportError as error:
        raise SystemExit(f"rewardlearn: {_EXTRA_HINT} ({error})") from None


def stderr_console():
    """A rich console on standard error, for progress and warnings."""
    from rich.console import Console

    return Console(stderr=True)


def print_table(console, title: str, rows: list[tuple[str, str]]) -> None:
    """Print ``(quantity, value)`` rows as a two-column table."""
    from rich.table import Table

    table = Table(title=title)
    table.add_column("quantity")
    table.add_column("value", justify="right")
    for name, value in rows:
        table.add_row(name, value)
    console.print(table)


def progress_bar(console=None):
    """A transient progress bar with counts, elapsed time and time left, on standard error.

    Args:
        console: The rich console to draw on; standard error if None. The bar is drawn
            only when that console is a terminal, so piped output and logs stay clean.
    """
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    console = console if console is not None and console.stderr else stderr_console()
    return Progress(
        TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
        TimeElapsedColumn(), TextColumn("left"), TimeRemainingColumn(),
        console=console, transient=True, disable=not console.is_terminal,
    )  # fmt: skip


def existing_file(path: Path, flag: str) -> Path:
    """``path`` if it is a readable file, else a :class:`UsageError` naming ``flag``."""
    if not path.exists():
        raise UsageError(f"{flag}: no such file: {path}")
    if path.is_dir():
        raise UsageError(f"{flag}: {path} is a folder, expected a file")
    return path


# internal argument names that some messages start with, and the flag a user typed instead
_FLAGS = {
    "id": "--env", "env": "--env", "mdp": "--env", "n_samples": "--samples", "n_chains": "--chains",
    "burn_in": "--burn-in", "thin": "--thin", "query": "--query",
    "acquisition": "--acquisition", "queries": "--queries", "beta": "--beta",
    "seed": "--seed", "seeds": "--seeds", "horizon": "--horizon", "study": "--study",
}  # fmt: skip
_WRAPPERS = ("defaults", "settings")
_PREFIX = re.compile(r"^([A-Za-z_][\w]*): ")


def flag_message(error: BaseException, arguments: argparse.Namespace | None = None) -> str:
    """One line for ``error`` that names the flag the user typed, not an internal name.

    ``n_samples: ...`` becomes ``--samples: ...``; a missing file becomes ``--FLAG: no such
    file: PATH`` when the path is the value of one of ``arguments``.
    """
    if isinstance(error, OSError) and getattr(error, "filename", None) is not None:
        path = os.fsdecode(error.filename)
        flag = _flag_of_value(arguments, path)
        what = "no such file" if isinstance(error, FileNotFoundError) else error.strerror
        text = f"{what}: {path}"
        return f"{flag}: {text}" if flag else text
    text = " ".join(str(error).split())  # one line
    while True:
        match = _PREFIX.match(text)
        if match is None:
            break
        name = match.group(1)
        if name in _WRAPPERS:
            text = text[match.end() :]
            continue
        if name in _FLAGS:
            text = f"{_FLAGS[name]}: {text[match.end() :]}"
        break
    return text


def _flag_of_value(arguments: argparse.Namespace | None, path: str) -> str | None:
    if arguments is None:
        return None
    for name, value in vars(arguments).items():
        if isinstance(value, (str, os.PathLike)) and os.fspath(value) == path:
            return "--" + name.replace("_", "-")
    return None


def print_error(command: str, message: str) -> None:
    """Write ``rewardlearn COMMAND: MESSAGE`` on standard error."""
    print(f"rewardlearn {command}: {message}", file=sys.stderr)

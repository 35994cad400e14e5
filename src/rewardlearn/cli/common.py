"""What every command shares: the optional 'cli' extra, tables and progress bars."""

from __future__ import annotations

__all__ = ["DEFAULT_DB", "print_table", "progress_bar", "require_cli_extra"]

DEFAULT_DB = "rewardlearn-sessions.db"
"""The session store that ``serve``, ``ask`` and ``export`` use unless told otherwise."""

_EXTRA_HINT = "this command needs the 'cli' extra: pip install 'rewardlearn[cli]'"


def require_cli_extra() -> None:
    """Exit with the install hint when the 'cli' extra (rich, matplotlib) is missing."""
    try:
        import matplotlib  # noqa: F401
        import rich  # noqa: F401
    except ImportError as error:
        raise SystemExit(f"rewardlearn: {_EXTRA_HINT} ({error})") from None


def print_table(console, title: str, rows: list[tuple[str, str]]) -> None:
    """Print ``(quantity, value)`` rows as a two-column table."""
    from rich.table import Table

    table = Table(title=title)
    table.add_column("quantity")
    table.add_column("value", justify="right")
    for name, value in rows:
        table.add_row(name, value)
    console.print(table)


def progress_bar(console):
    """A transient progress bar with the elapsed time, on ``console``."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    return Progress(
        TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn(),
        console=console, transient=True,
    )  # fmt: skip

"""``rewardlearn sweep``: run a TOML sweep of experiment cells, serially or on Ray, and summarise.

The cells' rows go to ``OUT/cells/<cell id>.parquet`` as they finish (rerunning the same
command skips them and finishes the rest); then ``OUT/summary.csv`` holds the mean, 95% t
interval and interquartile mean over seeds per setting and step, ``OUT/<metric>.png`` plots
each metric against step, and a table shows every setting's last step.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from rewardlearn.cli.common import UsageError, existing_file, progress_bar, require_cli_extra

__all__ = ["add_sweep_parser", "sweep"]

FAILED = 1


def add_sweep_parser(commands) -> argparse.ArgumentParser:
    """Add the ``sweep`` subcommand to ``commands`` (an ``add_subparsers`` result)."""
    from rewardlearn.cli.parser import HelpFormatter

    description = ("run a TOML sweep of experiment cells (serially or as Ray tasks), "
                   "resumably, and summarise it over seeds")  # fmt: skip
    parser = commands.add_parser(
        "sweep", help=description, description=description, formatter_class=HelpFormatter
    )
    parser.add_argument("config", type=Path, metavar="CONFIG.toml",
                        help="the sweep file: [sweep], [parameters], [grid], [[runs]]")  # fmt: skip
    parser.add_argument("--address", default=None, metavar="ADDR",
                        help="join this Ray cluster ('auto', ray://HOST:10001) instead of "
                             "starting a local Ray instance")  # fmt: skip
    parser.add_argument("--num-cpus", type=int, default=None, metavar="N",
                        help="CPUs of the local Ray instance (default: all)")  # fmt: skip
    parser.add_argument(
        "--serial",
        action="store_true",
        help="run the cells one after another in this process, without Ray",
    )
    parser.add_argument("--limit", type=int, default=None, metavar="K",
                        help="run at most K cells now; a rerun finishes the rest")  # fmt: skip
    parser.add_argument("--out", type=Path, default=None,
                        help="results folder (default: the file's sweep.out)")  # fmt: skip
    return parser


def _label(row: dict, varying: list[str]) -> str:
    return ", ".join(f"{key}={row[key]}" for key in varying) or "all cells"


def _number(value: float) -> str:
    return "-" if value != value else f"{value:.4g}"  # NaN for one seed


def _cell(row: dict) -> str:
    half = (row["ci_high"] - row["ci_low"]) / 2
    return f"{_number(row['mean'])} ±{_number(half)} (IQM {_number(row['iqm'])})"


def _print_summary(console, rows: list[dict], title: str) -> None:
    """One line per setting at its last step: each metric's mean ±95% half-width and IQM."""
    from rich.table import Table

    from rewardlearn.sweep.summary import SUMMARY_COLUMNS

    parameters = [key for key in rows[0] if key not in SUMMARY_COLUMNS]
    varying = [k for k in parameters if len({json.dumps(r.get(k)) for r in rows}) > 1]
    metrics = sorted({row["metric"] for row in rows})
    last: dict[str, dict] = {}
    for row in rows:
        line = last.setdefault(_label(row, varying), {})
        if row["metric"] not in line or row["step"] > line[row["metric"]]["step"]:
            line[row["metric"]] = row
    table = Table(title=title)
    table.add_column("setting")
    table.add_column("step", justify="right")
    table.add_column("seeds", justify="right")
    for metric in metrics:
        table.add_column(metric, justify="right")
    for label, line in sorted(last.items()):
        step, seeds = max(r["step"] for r in line.values()), max(r["n"] for r in line.values())
        cells = [_cell(line[m]) if m in line else "-" for m in metrics]
        table.add_row(label, str(step), str(seeds), *cells)
    console.print(table)
    console.print("mean ±95% t half-width over seeds (IQM: interquartile mean); all steps "
                  "in summary.csv")  # fmt: skip


def sweep(arguments: argparse.Namespace) -> int:
    """Run ``rewardlearn sweep``; returns the exit status."""
    require_cli_extra()
    from rich.console import Console

    from rewardlearn.cli.progress import advancing
    from rewardlearn.sweep.config import load_config
    from rewardlearn.sweep.runner import require_ray, run_sweep
    from rewardlearn.sweep.store import load_results
    from rewardlearn.sweep.summary import plot_metric, summarise, write_summary_csv

    if arguments.num_cpus is not None and arguments.num_cpus < 1:
        raise UsageError(f"--num-cpus: expected at least 1, got {arguments.num_cpus}")
    if arguments.limit is not None and arguments.limit < 0:
        raise UsageError(f"--limit: expected at least 0, got {arguments.limit}")
    if arguments.serial and (arguments.address or arguments.num_cpus):
        raise UsageError("--serial: runs without Ray, so --address and --num-cpus do not apply")
    if arguments.address is not None and arguments.num_cpus is not None:
        raise UsageError("--num-cpus: a cluster joined with --address has its own CPUs")
    config = load_config(existing_file(arguments.config, "CONFIG.toml"), out=arguments.out)
    engine = "serial" if arguments.serial else "ray"
    if engine == "ray":
        require_ray()  # says how to install it, before anything runs
    console = Console()
    with progress_bar() as progress:
        task = progress.add_task(f"{config.name}: cells", total=None)
        report = run_sweep(config, engine=engine, address=arguments.address,
                           num_cpus=arguments.num_cpus, limit=arguments.limit,
                           progress=advancing(progress, task))  # fmt: skip
    console.print(f"{report.ran} cells run, {report.skipped} already done, "
                  f"{len(report.failed)} failed, {report.left} left of {report.total} "
                  f"({report.seconds:.1f} s, {engine})")  # fmt: skip
    for cell, message in report.failed.items():
        console.print(f"cell {cell} failed: {message}")
    if report.skipped + report.ran == 0:
        return FAILED if report.failed else 0
    rows = summarise(load_results(config.out))
    if rows:
        _print_summary(console, rows, f"rewardlearn sweep: {config.name} ({config.experiment})")
    written = [write_summary_csv(rows, config.out / "summary.csv")]
    for metric in sorted({row["metric"] for row in rows}):
        written.append(plot_metric(rows, metric, config.out / f"{metric}.png",
                                   title=f"{config.name}: {metric}"))  # fmt: skip
    console.print("wrote " + ", ".join(str(path) for path in written))
    if report.failed or report.left:
        console.print("rerun the same command to finish the remaining cells")
    return FAILED if report.failed else 0

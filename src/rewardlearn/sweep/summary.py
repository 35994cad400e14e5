"""Summaries of a sweep over seeds: mean, 95% t interval and interquartile mean per step.

For every parameter setting, step and metric the seeds' values give the mean with its
two-sided 95% Student t confidence interval, ``mean +- t_{0.975, n-1} * s / sqrt(n)``
(:func:`scipy.stats.t.interval`), and the interquartile mean, the mean of the middle 50%
(:func:`scipy.stats.trim_mean` with 0.25 cut from each end), which Agarwal et al. (NeurIPS
2021) recommend for few runs. NaN values (an undefined metric) are left out and ``n``
counts what is left. Plots draw one line per setting with its interval as a band, on a
matplotlib :class:`~matplotlib.figure.Figure` rendered by the Agg canvas (no pyplot state).
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from rewardlearn.sweep.store import RESERVED_COLUMNS

__all__ = ["metric_columns", "plot_metric", "summarise", "write_summary_csv"]

SUMMARY_COLUMNS = ("step", "metric", "n", "mean", "ci_low", "ci_high", "iqm")
"""The columns of a summary row after the parameters."""


def _columns(table) -> dict[str, list]:
    if not hasattr(table, "to_pydict") or not hasattr(table, "column_names"):
        raise TypeError(f"table: expected a pyarrow.Table (load_results), got "
                        f"{type(table).__name__}")  # fmt: skip
    missing = [name for name in ("setting", "step") if name not in table.column_names]
    if missing:
        raise ValueError(f"table: missing the sweep columns {missing}")
    return table.to_pydict()


def _parameter_names(columns: dict) -> list[str]:
    names: set[str] = set()
    for text in set(columns["setting"]):
        names |= set(json.loads(text))
    return sorted(names)


def metric_columns(table) -> list[str]:
    """The numeric columns of a results table that are neither sweep nor parameter columns."""
    columns = _columns(table)
    skip = set(RESERVED_COLUMNS) | set(_parameter_names(columns))
    numeric = []
    for name in table.column_names:
        if name in skip:
            continue
        values = [v for v in columns[name] if v is not None]
        if values and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
            numeric.append(name)
    return numeric


def _interval(values: np.ndarray) -> tuple[float, float, float, float]:
    from scipy import stats

    n = len(values)
    mean = float(np.mean(values))
    iqm = float(stats.trim_mean(values, 0.25))
    if n < 2:
        return mean, math.nan, math.nan, iqm
    sem = float(stats.sem(values))
    if sem == 0.0:
        return mean, mean, mean, iqm
    low, high = stats.t.interval(0.95, n - 1, loc=mean, scale=sem)
    return mean, float(low), float(high), iqm


def summarise(table, metrics: list[str] | None = None) -> list[dict]:
    """Mean, 95% t interval and interquartile mean over seeds per (setting, step, metric).

    Args:
        table: A results table (:func:`rewardlearn.sweep.store.load_results`).
        metrics: The metric columns to summarise (default: :func:`metric_columns`).

    Returns:
        Rows ``{<parameters>..., step, metric, n, mean, ci_low, ci_high, iqm}`` sorted by
        setting, metric and step; ``ci_low`` and ``ci_high`` are NaN for one seed.

    Raises:
        TypeError: If ``table`` is not a pyarrow Table or ``metrics`` not a list of names.
        ValueError: If a metric is not a column of the table.
    """
    columns = _columns(table)
    if metrics is None:
        metrics = metric_columns(table)
    if not isinstance(metrics, (list, tuple)) or not all(isinstance(m, str) for m in metrics):
        raise TypeError("metrics: expected a list of column names")
    for name in metrics:
        if name not in columns:
            raise ValueError(f"metrics: {name!r} is not a column; columns: "
                             f"{', '.join(table.column_names)}")  # fmt: skip
    groups: dict[tuple, list[int]] = {}
    for i, (setting, step) in enumerate(zip(columns["setting"], columns["step"], strict=True)):
        groups.setdefault((setting, step), []).append(i)
    rows = []
    for metric in metrics:
        values = columns[metric]
        for (setting, step), where in groups.items():
            picked = np.array([values[i] for i in where if values[i] is not None], dtype=float)
            picked = picked[np.isfinite(picked)]
            if not len(picked):
                continue
            mean, low, high, iqm = _interval(picked)
            rows.append({**json.loads(setting), "step": step, "metric": metric,
                         "n": len(picked), "mean": mean, "ci_low": low, "ci_high": high,
                         "iqm": iqm, "_setting": setting})  # fmt: skip
    rows.sort(key=lambda row: (row["_setting"], row["metric"], row["step"]))
    for row in rows:
        del row["_setting"]
    return rows


def _parameters_of(rows: list[dict]) -> list[str]:
    names = []
    for row in rows:
        names += [key for key in row if key not in SUMMARY_COLUMNS and key not in names]
    return names


def write_summary_csv(rows: list[dict], path: str | Path) -> Path:
    """Write :func:`summarise` rows as CSV (parameters first); returns the path."""
    if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
        raise TypeError("rows: expected the list of dicts summarise returns")
    if not isinstance(path, (str, Path)):
        raise TypeError(f"path: expected a file path, got {type(path).__name__}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fields = [*_parameters_of(rows), *SUMMARY_COLUMNS]
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
    return path


def _label(row: dict, varying: list[str]) -> str:
    return ", ".join(f"{key}={row[key]}" for key in varying) or "all cells"


def plot_metric(rows: list[dict], metric: str, path: str | Path, *, title: str = "") -> Path:
    """Plot ``metric`` (mean and 95% band) against step, one line per parameter setting.

    Only the parameters that vary across the settings name the lines. Returns the PNG's path.

    Raises:
        TypeError: If ``rows`` is not a list of dicts or ``metric`` not a string.
        ValueError: If no row has ``metric``.
    """
    if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
        raise TypeError("rows: expected the list of dicts summarise returns")
    if not isinstance(metric, str):
        raise TypeError(f"metric: expected a column name, got {type(metric).__name__}")
    if not isinstance(path, (str, Path)):
        raise TypeError(f"path: expected a file path, got {type(path).__name__}")
    chosen = [row for row in rows if row.get("metric") == metric]
    if not chosen:
        raise ValueError(f"metric: no summary rows for {metric!r}")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    parameters = _parameters_of(chosen)
    varying = [k for k in parameters if len({json.dumps(r.get(k)) for r in chosen}) > 1]
    lines: dict[str, list[dict]] = {}
    for row in chosen:
        lines.setdefault(_label(row, varying), []).append(row)
    figure = Figure(figsize=(6.4, 4.4), layout="constrained")
    FigureCanvasAgg(figure)
    ax = figure.add_subplot()
    for label, points in sorted(lines.items()):
        points.sort(key=lambda row: row["step"])
        steps = [p["step"] for p in points]
        ax.plot(steps, [p["mean"] for p in points], marker="o", markersize=3, label=label)
        ax.fill_between(steps, [p["ci_low"] for p in points], [p["ci_high"] for p in points],
                        alpha=0.2)  # fmt: skip
    ax.set_xlabel("step")
    ax.set_ylabel(f"{metric} (mean, 95% CI over seeds)")
    ax.set_title(title or metric)
    ax.legend(fontsize="small")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=120)
    return path

"""Results as an open columnar store: one Parquet file per finished cell, written atomically.

A cell's rows go to ``OUT/cells/<cell id>.parquet`` (Apache Parquet through pyarrow), one
row per (cell, step), with the columns ``cell_id``, ``experiment``, ``setting`` (the
parameters as canonical JSON), ``seed``, ``step``, one column per parameter, the
experiment's metrics and ``versions`` (JSON: rewardlearn, numpy, scipy, python, ray). The
file's schema metadata holds the cell, the versions and the sweep's settings too, so each
file describes itself.

The file is written to a temporary name in the same folder and moved into place with
:func:`os.replace`, atomic on POSIX and Windows: a file under its final name is always a
whole cell, a crash leaves at most a stray ``.tmp`` file (ignored and overwritten), and as
the name is the cell's stable hash a cell can never be stored twice.
"""

from __future__ import annotations

import functools
import json
import os
import platform
import tempfile
from pathlib import Path

from rewardlearn.sweep.config import Cell
from rewardlearn.sweep.experiments import RESERVED_COLUMNS

__all__ = [
    "RESERVED_COLUMNS",
    "cell_path",
    "finished_cells",
    "load_results",
    "package_versions",
    "read_cell",
    "require_pyarrow",
    "write_cell",
]

_METADATA_KEY = b"rewardlearn.sweep"


def require_pyarrow():
    """The ``pyarrow`` module, or an ImportError saying how to install it."""
    try:
        import pyarrow
        import pyarrow.parquet
    except ImportError:
        raise ImportError(
            "sweep results are Parquet files: pip install 'rewardlearn[ray]' (or pyarrow)"
        ) from None
    return pyarrow


@functools.cache
def _versions() -> tuple:
    return tuple(package_versions_now().items())


def package_versions() -> dict[str, str | None]:
    """The versions of rewardlearn, numpy, scipy, Python, Ray and pyarrow, read once."""
    return dict(_versions())


def package_versions_now() -> dict[str, str | None]:
    """The versions of rewardlearn, numpy, scipy, Python and Ray (None where not installed)."""
    from importlib import metadata

    versions: dict[str, str | None] = {"python": platform.python_version()}
    for name in ("rewardlearn", "numpy", "scipy", "ray", "pyarrow"):
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def _check_out(out) -> Path:
    if not isinstance(out, (str, os.PathLike)):
        raise TypeError(f"out: expected a folder path, got {type(out).__name__}")
    return Path(out)


def cell_path(out: str | Path, cell: Cell) -> Path:
    """Where ``cell``'s results file lives under the results folder ``out``."""
    if not isinstance(cell, Cell):
        raise TypeError(f"cell: expected a Cell, got {type(cell).__name__}")
    return _check_out(out) / "cells" / f"{cell.id}.parquet"


def finished_cells(out: str | Path) -> set[str]:
    """The ids of the cells whose results file is in ``out`` (none if it does not exist)."""
    folder = _check_out(out) / "cells"
    if not folder.is_dir():
        return set()
    return {path.stem for path in folder.glob("*.parquet")}


def _check_rows(rows, cell: Cell) -> list[dict]:
    if not isinstance(rows, list) or not rows or not all(isinstance(r, dict) for r in rows):
        raise TypeError(f"rows: expected a non-empty list of dicts from {cell.experiment}")
    keys = set(rows[0])
    for row in rows:
        if set(row) != keys:
            raise ValueError(f"rows: every row needs the same keys, got {sorted(keys)} and "
                             f"{sorted(row)}")  # fmt: skip
        step = row.get("step")
        if isinstance(step, bool) or not isinstance(step, int):
            raise ValueError(f"rows: every row needs an int 'step', got {step!r}")
    clash = (keys - {"step"}) & (set(RESERVED_COLUMNS) | set(cell.parameters))
    if clash:
        raise ValueError(f"rows: metric names {sorted(clash)} clash with reserved or "
                         "parameter columns")  # fmt: skip
    return rows


def write_cell(out: str | Path, cell: Cell, rows: list[dict], settings: dict | None = None):
    """Write one finished cell's rows atomically; returns the file's path.

    Args:
        out: The results folder (created if missing).
        cell: The :class:`~rewardlearn.sweep.config.Cell`.
        rows: What its experiment returned: dicts with the same keys and an int ``step``.
        settings: The sweep's settings (its TOML document), kept in the file's metadata.

    Raises:
        TypeError: If ``cell`` is not a Cell or ``rows`` not a non-empty list of dicts.
        ValueError: If the rows disagree in their keys, lack a ``step`` or use a
            reserved or parameter name.
    """
    path = cell_path(out, cell)
    rows = _check_rows(rows, cell)
    if settings is not None and not isinstance(settings, dict):
        raise TypeError(f"settings: expected a dict or None, got {type(settings).__name__}")
    pa = require_pyarrow()
    import pyarrow.parquet as pq

    versions = package_versions()
    fixed = {"cell_id": cell.id, "experiment": cell.experiment, "setting": cell.setting,
             "seed": cell.seed, **cell.parameters,
             "versions": json.dumps(versions, sort_keys=True)}  # fmt: skip
    table = pa.Table.from_pylist([{**fixed, **row} for row in rows])
    about = {"cell": {"id": cell.id, "experiment": cell.experiment,
                      "parameters": cell.parameters, "seed": cell.seed},
             "versions": versions, "settings": settings or {}}  # fmt: skip
    table = table.replace_schema_metadata({_METADATA_KEY: json.dumps(about, default=str)})
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{cell.id}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as stream:
            pq.write_table(table, stream)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return path


def read_cell(path: str | Path):
    """One results file as ``(pyarrow.Table, metadata dict)``."""
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path: expected a file path, got {type(path).__name__}")
    require_pyarrow()
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    raw = (table.schema.metadata or {}).get(_METADATA_KEY, b"{}")
    return table.replace_schema_metadata(None), json.loads(raw)


def load_results(out: str | Path):
    """Every finished cell under ``out`` as one ``pyarrow.Table``, sorted by cell and step.

    Cells of different experiments may have different columns; missing ones are null.

    Raises:
        TypeError: If ``out`` is not a path.
        FileNotFoundError: If ``out`` holds no results.
    """
    out = _check_out(out)
    pa = require_pyarrow()
    paths = sorted((out / "cells").glob("*.parquet")) if (out / "cells").is_dir() else []
    if not paths:
        raise FileNotFoundError(f"out: no sweep results in {out}")
    tables = [read_cell(path)[0] for path in paths]
    table = pa.concat_tables(tables, promote_options="permissive")
    order = [("cell_id", "ascending"), ("step", "ascending")]
    return table.sort_by(order)

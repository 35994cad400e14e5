"""A sweep described in TOML: one registered experiment, its parameters, seeds and a folder.

A sweep file (read with :mod:`tomllib`, or ``tomli`` on Python 3.10) looks like this::

    [sweep]
    experiment = "irl"          # a name of rewardlearn.sweep.experiments()
    seeds = 3                   # 0, 1, 2; or an explicit list such as [0, 7, 11]
    out = "sweep-output"        # the results folder (relative to the working folder)

    [parameters]                # fixed for every cell
    demos = 4

    [grid]                      # the cartesian product of these lists
    method = ["mmp", "lp", "birl"]
    env = ["FeatureGrid-5x5-v0", "LavaWorld-v0"]

    [[runs]]                    # and/or explicit settings, each one more parameter setting
    method = "maxent"
    env = "FeatureGrid-8x8-v0"

Each cell is ``(experiment, parameters, seed)``: the experiment's defaults, overridden by
``[parameters]``, then by one grid combination or one ``[[runs]]`` entry, run once per seed.
Every fault raises a ValueError that names the TOML key (``grid.method``, ``runs[1].env``,
``sweep.seeds``).
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path

from rewardlearn.sweep.experiments import check_parameters, get_experiment

__all__ = ["Cell", "SweepConfig", "cell_id", "load_config", "parse_config"]

_TABLES = ("sweep", "parameters", "grid", "runs")
_SWEEP_KEYS = ("experiment", "seeds", "out", "name")
MAX_CELLS = 1_000_000
"""The most cells one sweep file may describe."""


def cell_id(experiment: str, parameters: dict, seed: int) -> str:
    """A stable 16-hex-digit hash of a cell: the same cell has the same id on every machine.

    Args:
        experiment: The experiment's name.
        parameters: Its parameters (JSON values; key order does not matter).
        seed: The seed.

    Raises:
        TypeError: If ``experiment`` is not a string, ``parameters`` not a dict or ``seed``
            not an int.
    """
    if not isinstance(experiment, str):
        raise TypeError(f"experiment: expected a string, got {type(experiment).__name__}")
    if not isinstance(parameters, dict):
        raise TypeError(f"parameters: expected a dict, got {type(parameters).__name__}")
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise TypeError(f"seed: expected an int, got {type(seed).__name__}")
    text = json.dumps([experiment, parameters, seed], sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


@dataclass(frozen=True)
class Cell:
    """One unit of work: an experiment run once with one parameter setting and one seed.

    Attributes:
        experiment: The registered experiment's name.
        parameters: Every parameter of the run, defaults included.
        seed: The seed the run is deterministic in.
    """

    experiment: str
    parameters: dict
    seed: int

    @property
    def id(self) -> str:
        """The stable hash of :func:`cell_id`, which names the cell's results file."""
        return cell_id(self.experiment, self.parameters, self.seed)

    @property
    def setting(self) -> str:
        """The parameters as canonical JSON, the key cells are grouped by over seeds."""
        return json.dumps(self.parameters, sort_keys=True, separators=(",", ":"))


@dataclass(frozen=True)
class SweepConfig:
    """A parsed, checked sweep.

    Attributes:
        experiment: The registered experiment's name.
        settings: The parameter settings, one dict per grid combination or run.
        seeds: The seeds each setting runs with.
        out: The results folder.
        name: A label for tables and plots.
        source: The TOML document as parsed, stored with the results.
    """

    experiment: str
    settings: tuple
    seeds: tuple
    out: Path
    name: str = "sweep"
    source: dict = field(default_factory=dict, compare=False)

    def cells(self) -> list[Cell]:
        """Every cell, setting by setting and seed by seed."""
        return [Cell(self.experiment, dict(s), seed) for s in self.settings for seed in self.seeds]


def _seeds(value) -> tuple:
    if isinstance(value, int) and not isinstance(value, bool):
        if value < 1:
            raise ValueError(f"sweep.seeds: expected at least one seed, got {value}")
        return tuple(range(value))
    if not isinstance(value, list) or not value:
        raise ValueError(
            f"sweep.seeds: expected a count or a non-empty list of integers, got {value!r}"
        )
    for seed in value:
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ValueError(f"sweep.seeds: expected non-negative integers, got {seed!r}")
    if len(set(value)) != len(value):
        raise ValueError(f"sweep.seeds: a seed is listed twice in {value}")
    return tuple(value)


def _table(document: dict, key: str) -> dict:
    value = document.get(key, {})
    if not isinstance(value, dict):
        raise ValueError(f"{key}: expected a table, got {type(value).__name__}")
    return value


def _grid(document: dict) -> list[dict]:
    grid = _table(document, "grid")
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise ValueError(f"grid.{key}: expected a non-empty list of values, got {values!r}")
    keys = sorted(grid)
    combos = itertools.product(*(grid[key] for key in keys))
    return [dict(zip(keys, combo, strict=True)) for combo in combos]


def _runs(document: dict) -> list[dict]:
    runs = document.get("runs", [])
    if not isinstance(runs, list) or not all(isinstance(run, dict) for run in runs):
        raise ValueError("runs: expected an array of tables ([[runs]] entries)")
    return runs


def parse_config(document: dict, *, out: str | Path | None = None) -> SweepConfig:
    """Check a parsed sweep document and resolve every cell's parameters.

    Args:
        document: The TOML document as a dict (see the module's docstring).
        out: A results folder that replaces ``sweep.out``, or None.

    Returns:
        The :class:`SweepConfig`.

    Raises:
        TypeError: If ``document`` is not a dict.
        ValueError: Naming the TOML key at fault: an unknown table or key, an unknown
            experiment or parameter, a value of the wrong type or out of range, a grid
            that is not lists, duplicate cells, or no seeds.
    """
    if not isinstance(document, dict):
        raise TypeError(f"document: expected a dict, got {type(document).__name__}")
    for key in document:
        if key not in _TABLES:
            raise ValueError(f"{key}: unknown table; expected {', '.join(_TABLES)}")
    sweep = _table(document, "sweep")
    for key in sweep:
        if key not in _SWEEP_KEYS:
            raise ValueError(f"sweep.{key}: unknown key; expected {', '.join(_SWEEP_KEYS)}")
    if "experiment" not in sweep:
        raise ValueError("sweep.experiment: missing; name a registered experiment")
    try:
        experiment = get_experiment(sweep["experiment"])
    except (TypeError, ValueError) as error:
        raise ValueError(f"sweep.experiment: {error}") from None
    seeds = _seeds(sweep.get("seeds", 1))
    name = sweep.get("name", experiment.name)
    if not isinstance(name, str) or not name:
        raise ValueError(f"sweep.name: expected a non-empty string, got {name!r}")
    if out is None:
        out = sweep.get("out", "sweep-output")
        if not isinstance(out, str) or not out:
            raise ValueError(f"sweep.out: expected a folder name, got {out!r}")
    elif not isinstance(out, (str, Path)):
        raise TypeError(f"out: expected a path, got {type(out).__name__}")
    fixed = _table(document, "parameters")
    combos, runs = _grid(document), _runs(document)
    labelled = [("grid", combo) for combo in combos] if document.get("grid") else []
    labelled += [(f"runs[{i}]", run) for i, run in enumerate(runs)]
    if not labelled:
        labelled = [("parameters", {})]
    settings, seen = [], {}
    for where, override in labelled:
        chosen = {**fixed, **override}
        places = {key: where if key in override else "parameters" for key in chosen}
        resolved = check_parameters(experiment.name, chosen, where=places)
        text = json.dumps(resolved, sort_keys=True)
        if text in seen:
            raise ValueError(f"{where}: the same parameters as {seen[text]}: {text}")
        seen[text] = where
        settings.append(resolved)
    if len(settings) * len(seeds) > MAX_CELLS:
        raise ValueError(f"grid: {len(settings) * len(seeds)} cells, more than {MAX_CELLS}")
    return SweepConfig(experiment.name, tuple(settings), seeds, Path(out), name, document)


def load_config(path: str | Path, *, out: str | Path | None = None) -> SweepConfig:
    """Read and check a sweep file (:func:`parse_config`).

    Args:
        path: The TOML file.
        out: A results folder that replaces the file's ``sweep.out``, or None.

    Raises:
        TypeError: If ``path`` is not a path.
        OSError: If the file cannot be read.
        ValueError: If it is not TOML or :func:`parse_config` finds a fault.
    """
    if not isinstance(path, (str, Path)):
        raise TypeError(f"path: expected a path to a TOML file, got {type(path).__name__}")
    try:
        import tomllib
    except ImportError:  # Python 3.10
        try:
            import tomli as tomllib
        except ImportError:
            raise ImportError("sweep files need Python 3.11 or: pip install tomli") from None
    with Path(path).open("rb") as handle:
        try:
            document = tomllib.load(handle)
        except tomllib.TOMLDecodeError as error:
            raise ValueError(f"{path}: not valid TOML ({error})") from None
    return parse_config(document, out=out)

"""Saving and loading demonstrations: versioned JSON, validated on load, written atomically."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from rewardlearn.data.trajectory import Trajectory
from rewardlearn.envs.mdp import TabularMDP, check_tabular_mdp

__all__ = ["SCHEMA_VERSION", "atomic_write_text", "load_trajectories", "save_trajectories"]

FORMAT_NAME = "rewardlearn.trajectories"
SCHEMA_VERSION = 1
"""Version of the demonstration file format, written in every file."""


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` so that a crash leaves either the old file or the new one.

    The text goes to a temporary file in the same folder, is flushed and fsynced, and then
    replaces ``path`` in one ``os.replace``; the folder is fsynced so the rename survives
    a power cut.
    """
    target = _as_path(path)
    if not isinstance(text, str):
        raise TypeError(f"text: expected a str, got {type(text).__name__}")
    folder = target.parent if str(target.parent) else Path(".")
    descriptor, temporary = tempfile.mkstemp(dir=folder, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(descriptor, "w", encoding="utf-8") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temporary, target)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    if hasattr(os, "O_DIRECTORY"):
        folder_descriptor = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
        try:
            os.fsync(folder_descriptor)
        finally:
            os.close(folder_descriptor)


def save_trajectories(
    path: str | os.PathLike,
    trajectories: Sequence[Trajectory],
    *,
    metadata: dict | None = None,
) -> None:
    """Save trajectories as JSON with a format name and schema version, atomically.

    The file holds numbers only: boolean states or actions are written as 0 and 1 (and
    JSON ``true``/``false`` among states or actions is refused on loading).

    Args:
        path: Destination file.
        trajectories: The trajectories.
        metadata: Optional JSON-serialisable notes (environment name, seed, ...).
    """
    _as_path(path)
    if isinstance(trajectories, Trajectory) or not hasattr(trajectories, "__iter__"):
        raise TypeError(
            "trajectories: expected a sequence of Trajectory objects, got "
            f"{type(trajectories).__name__}"
        )
    if metadata is not None and not isinstance(metadata, dict):
        raise TypeError(f"metadata: expected a dict or None, got {type(metadata).__name__}")
    records = []
    for i, traj in enumerate(trajectories):
        if not isinstance(traj, Trajectory):
            raise TypeError(f"trajectories[{i}]: expected a Trajectory, got {type(traj).__name__}")
        records.append(
            {
                "states": _as_numbers(traj.states).tolist(),
                "actions": _as_numbers(traj.actions).tolist(),
                "rewards": None if traj.rewards is None else traj.rewards.tolist(),
                "terminated": traj.terminated,
            }
        )
    document = {
        "format": FORMAT_NAME,
        "version": SCHEMA_VERSION,
        "metadata": metadata or {},
        "trajectories": records,
    }
    try:
        text = json.dumps(document, allow_nan=False)
    except (TypeError, ValueError) as error:
        raise TypeError(f"metadata: expected JSON-serialisable values ({error})") from None
    atomic_write_text(path, text)


def load_trajectories(path: str | os.PathLike, mdp: TabularMDP | None = None) -> list[Trajectory]:
    """Load trajectories written by :func:`save_trajectories`.

    Args:
        path: The file.
        mdp: If given, every state and action index is checked against it.

    Raises:
        ValueError: If the file is not a rewardlearn trajectory file, has an unsupported
            version, or a record is malformed; the message names the record.
    """
    source = _as_path(path)
    if mdp is not None:
        check_tabular_mdp(mdp)
    try:
        document = json.loads(source.read_text(encoding="utf-8"))
    except json.JSONDecodeError as error:
        raise ValueError(f"{path}: not valid JSON ({error})") from None
    except UnicodeDecodeError as error:
        raise ValueError(f"{path}: not UTF-8 text ({error.reason} at byte {error.start})") from None
    except RecursionError:
        raise ValueError(f"{path}: JSON nested too deeply to be a trajectory file") from None
    if not isinstance(document, dict) or document.get("format") != FORMAT_NAME:
        raise ValueError(f"{path}: not a rewardlearn trajectory file (format {FORMAT_NAME!r})")
    version = document.get("version")
    if type(version) is not int or version != SCHEMA_VERSION:
        raise ValueError(
            f"{path}: schema version {version!r} is not supported (expected {SCHEMA_VERSION})"
        )
    records = document.get("trajectories")
    if not isinstance(records, list):
        raise ValueError(f"{path}: field 'trajectories' must be a list")
    trajectories = []
    for i, record in enumerate(records):
        where = f"{path}: trajectory {i}"
        if not isinstance(record, dict):
            raise ValueError(f"{where}: expected an object")
        missing = {"states", "actions"} - set(record)
        if missing:
            raise ValueError(f"{where}: missing field(s) {sorted(missing)}")
        try:
            traj = Trajectory(
                _as_list(record["states"], "states"),
                _as_list(record["actions"], "actions"),
                record.get("rewards"),
                terminated=record.get("terminated", False),
            )
        except (TypeError, ValueError) as error:
            raise ValueError(f"{where}: {error}") from None
        if mdp is not None:
            _check_indices(traj, mdp, where)
        trajectories.append(traj)
    return trajectories


def _check_indices(traj: Trajectory, mdp: TabularMDP, where: str) -> None:
    for name, values, bound in (
        ("states", traj.states, mdp.n_states),
        ("actions", traj.actions, mdp.n_actions),
    ):
        if values.ndim != 1 or not np.issubdtype(values.dtype, np.integer):
            raise ValueError(f"{where}: {name} must be integer indices for a tabular MDP")
        if values.size == 0:
            continue
        if values.min() < 0 or values.max() >= bound:
            raise ValueError(
                f"{where}: {name} must lie in [0, {bound}), found {values.min()}..{values.max()}"
            )


def _as_path(path) -> Path:
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path: expected a str or os.PathLike, got {type(path).__name__}")
    return Path(path)


def _as_numbers(values: np.ndarray) -> np.ndarray:
    """Boolean states or actions as 0 and 1: the file holds numbers only."""
    return values.astype(np.int64) if values.dtype.kind == "b" else values


def _as_list(value, name: str) -> np.ndarray:
    if not isinstance(value, list):
        raise TypeError(f"{name}: expected a list, got {type(value).__name__}")
    if _holds_bool(value):
        raise TypeError(f"{name}: expected numbers, got JSON true or false")
    return np.asarray(value) if value else np.zeros(0, dtype=np.int64)


def _holds_bool(value) -> bool:
    """Whether a JSON list (nested lists of observations included) holds a boolean."""
    stack = [value]
    while stack:
        items = stack.pop()
        for item in items:
            if isinstance(item, bool):
                return True
            if isinstance(item, list):
                stack.append(item)
    return False

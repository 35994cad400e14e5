"""Feedback datasets as JSON lines: a header line, then one record per feedback item.

Each record names its ``type`` and holds the fields that type is built from; loading checks
every record and names the one at fault. Demonstration records store their trajectories
and need the MDP they were given in. Files are written atomically.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from rewardlearn.data.io import atomic_write_text
from rewardlearn.data.trajectory import Trajectory
from rewardlearn.envs.mdp import TabularMDP
from rewardlearn.feedback.base import Feedback
from rewardlearn.feedback.choices import Choice, Comparison, Ranking, WeakComparison
from rewardlearn.feedback.demonstrations import Demonstration, StateActionDemonstration
from rewardlearn.feedback.grounded import Critique, EStop

__all__ = [
    "FEEDBACK_SCHEMA_VERSION",
    "feedback_metadata",
    "feedback_to_text",
    "load_feedback",
    "save_feedback",
]

FORMAT_NAME = "rewardlearn.feedback"
FEEDBACK_SCHEMA_VERSION = 1

_CHOICES = {cls.__name__: cls for cls in (Choice, Comparison, WeakComparison, Ranking)}
_DEMONSTRATIONS = {cls.__name__: cls for cls in (Demonstration, StateActionDemonstration)}
_EXTRA_FIELDS = {"Comparison": ("model",), "WeakComparison": ("tie",)}


def _record(item: Feedback) -> dict:
    name = type(item).__name__
    if name in _CHOICES:
        record = {"type": name, "options": item.options.tolist(), "beta": item.beta}
        record["chosen"] = None if item.chosen is None else item.chosen.tolist()
        for extra in _EXTRA_FIELDS.get(name, ()):
            record[extra] = getattr(item, extra)
        return record
    if name in _DEMONSTRATIONS:
        trajectories = [
            {"states": t.states.tolist(), "actions": t.actions.tolist()} for t in item.trajectories
        ]
        record = {"type": name, "trajectories": trajectories, "beta": item.beta}
        if name == "Demonstration":
            record["horizon"] = item.horizon
        else:
            record["tol"] = item.tol
        return record
    if name == "EStop":
        return {"type": name, "step_features": item.step_features.tolist(), "stop": item.stop,
                "beta": item.beta}  # fmt: skip
    if name == "Critique":
        return {"type": name, "states": item.states.tolist(), "actions": item.actions.tolist(),
                "good": item.good.tolist(), "beta": item.beta}  # fmt: skip
    raise TypeError(f"feedback: saving {name} is not supported")


def feedback_to_text(feedback: Sequence[Feedback], *, metadata=None) -> str:
    """The JSON-lines text :func:`save_feedback` writes (for sending over a network, say)."""
    header = {"format": FORMAT_NAME, "version": FEEDBACK_SCHEMA_VERSION, "metadata": metadata or {}}
    lines = [json.dumps(header)] + [json.dumps(_record(item), allow_nan=False) for item in feedback]
    return "\n".join(lines) + "\n"


def save_feedback(path: str | os.PathLike, feedback: Sequence[Feedback], *, metadata=None) -> None:
    """Write feedback items as JSON lines, atomically.

    Args:
        path: Destination file.
        feedback: Choices, comparisons, weak comparisons, rankings, demonstrations,
            E-stops and critiques.
        metadata: Optional JSON-serialisable notes (environment name, who answered, ...).
    """
    atomic_write_text(path, feedback_to_text(feedback, metadata=metadata))


def feedback_metadata(path: str | os.PathLike) -> dict:
    """The metadata in the header of a feedback file (the environment it was given in, ...)."""
    with open(path, encoding="utf-8") as file:
        first = file.readline()
    try:
        header = json.loads(first)
    except json.JSONDecodeError as error:
        raise ValueError(f"{path}: line 1 is not JSON ({error})") from None
    if not isinstance(header, dict) or header.get("format") != FORMAT_NAME:
        raise ValueError(f"{path}: not a rewardlearn feedback file (format {FORMAT_NAME!r})")
    metadata = header.get("metadata") or {}
    return metadata if isinstance(metadata, dict) else {}


def _require(record: dict, fields: Sequence[str], where: str) -> None:
    missing = [name for name in fields if name not in record]
    if missing:
        raise ValueError(f"{where}: missing field(s) {missing}")


def _build(record, mdp: TabularMDP | None, where: str) -> Feedback:
    if not isinstance(record, dict) or "type" not in record:
        raise ValueError(f"{where}: expected an object with a 'type'")
    name = record["type"]
    if name in _CHOICES:
        _require(record, ("options", "chosen"), where)
        extras = {key: record[key] for key in _EXTRA_FIELDS.get(name, ()) if key in record}
        return _CHOICES[name](
            np.asarray(record["options"], dtype=float), record["chosen"],
            beta=record.get("beta", 1.0), **extras,
        )  # fmt: skip
    if name in _DEMONSTRATIONS:
        _require(record, ("trajectories",), where)
        if mdp is None:
            raise ValueError(f"{where}: a {name} record needs the mdp it was given in")
        trajectories = [
            Trajectory(np.asarray(t["states"]), np.asarray(t["actions"]))
            for t in record["trajectories"]
        ]
        options = {"beta": record.get("beta", 1.0)}
        if name == "Demonstration" and record.get("horizon") is not None:
            options["horizon"] = record["horizon"]
        if name == "StateActionDemonstration" and "tol" in record:
            options["tol"] = record["tol"]
        return _DEMONSTRATIONS[name](mdp, trajectories, **options)
    if name == "EStop":
        _require(record, ("step_features", "stop"), where)
        return EStop(
            np.asarray(record["step_features"], dtype=float), record["stop"],
            beta=record.get("beta", 1.0),
        )  # fmt: skip
    if name == "Critique":
        _require(record, ("states", "actions", "good"), where)
        if mdp is None:
            raise ValueError(f"{where}: a Critique record needs the mdp it was given in")
        return Critique(
            mdp, record["states"], record["actions"], record["good"], beta=record.get("beta", 1.0)
        )
    known = sorted({*_CHOICES, *_DEMONSTRATIONS, "Critique", "EStop"})
    raise ValueError(f"{where}: unknown feedback type {name!r} (known: {', '.join(known)})")


def load_feedback(path: str | os.PathLike, mdp: TabularMDP | None = None) -> list[Feedback]:
    """Read a file written by :func:`save_feedback`, validating every record.

    Raises:
        ValueError: For a file that is not a rewardlearn feedback file, an unsupported
            version, or a record with a missing field, an unknown type or an out-of-range
            option index; the message names the line.
    """
    lines = Path(path).read_text(encoding="utf-8").splitlines()
    if not lines:
        raise ValueError(f"{path}: empty file")
    try:
        header = json.loads(lines[0])
    except json.JSONDecodeError as error:
        raise ValueError(f"{path}: line 1 is not JSON ({error})") from None
    if not isinstance(header, dict) or header.get("format") != FORMAT_NAME:
        raise ValueError(f"{path}: not a rewardlearn feedback file (format {FORMAT_NAME!r})")
    if header.get("version") != FEEDBACK_SCHEMA_VERSION:
        raise ValueError(
            f"{path}: schema version {header.get('version')!r} is not supported "
            f"(expected {FEEDBACK_SCHEMA_VERSION})"
        )
    items = []
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        where = f"{path}: line {number}"
        try:
            record = json.loads(line)
        except json.JSONDecodeError as error:
            raise ValueError(f"{where}: not JSON ({error})") from None
        try:
            items.append(_build(record, mdp, where))
        except KeyError as error:
            raise ValueError(f"{where}: missing field {error}") from None
        except (TypeError, ValueError) as error:
            message = str(error)
            raise ValueError(
                message if message.startswith(where) else f"{where}: {message}"
            ) from None
    return items

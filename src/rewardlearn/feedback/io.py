"""Feedback datasets as JSON lines: a header line, then one record per feedback item.

Each record names its ``type`` and holds the fields that type declares
(:attr:`~rewardlearn.feedback.Feedback.record_fields`); every registered type is saved
and loaded through its own ``to_record`` and ``from_record``. Loading checks every record
and names the one at fault. Types built in an MDP (demonstrations, critiques, ...) store
what was done in it and need that MDP to load. Files are written atomically.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path

import rewardlearn.feedback.grounded  # noqa: F401  (every built-in type registered)
from rewardlearn.data.io import atomic_write_text
from rewardlearn.envs.mdp import TabularMDP
from rewardlearn.feedback.base import Feedback, feedback_types
from rewardlearn.feedback.checks import check_mdp

__all__ = [
    "FEEDBACK_SCHEMA_VERSION",
    "feedback_metadata",
    "feedback_to_text",
    "load_feedback",
    "save_feedback",
]

FORMAT_NAME = "rewardlearn.feedback"
FEEDBACK_SCHEMA_VERSION = 1
"""Version of the JSON-lines feedback dataset format, written in every file's header."""


def feedback_to_text(feedback: Sequence[Feedback], *, metadata=None) -> str:
    """The JSON-lines text :func:`save_feedback` writes (for sending over a network, say).

    Raises:
        TypeError: If ``feedback`` is not a sequence of supported feedback items or
            ``metadata`` is not a JSON-serialisable dict.
        ValueError: If ``metadata`` holds NaN or infinite numbers.
    """
    if isinstance(feedback, (Feedback, str, bytes, dict)) or not hasattr(feedback, "__iter__"):
        raise TypeError(
            f"feedback: expected a sequence of feedback items, got {type(feedback).__name__}"
        )
    if metadata is not None and not isinstance(metadata, dict):
        raise TypeError(f"metadata: expected a dict or None, got {type(metadata).__name__}")
    header = {"format": FORMAT_NAME, "version": FEEDBACK_SCHEMA_VERSION, "metadata": metadata or {}}
    try:
        lines = [json.dumps(header, allow_nan=False)]
    except TypeError as error:
        raise TypeError(f"metadata: expected JSON-serialisable values ({error})") from None
    except ValueError as error:
        raise ValueError(f"metadata: expected finite numbers ({error})") from None
    for i, item in enumerate(feedback):
        if not isinstance(item, Feedback):
            raise TypeError(f"feedback[{i}]: expected a feedback item, got {type(item).__name__}")
        try:
            lines.append(json.dumps(item.to_record(), allow_nan=False))
        except TypeError as error:
            raise TypeError(f"feedback[{i}]: {error}") from None
    return "\n".join(lines) + "\n"


def save_feedback(path: str | os.PathLike, feedback: Sequence[Feedback], *, metadata=None) -> None:
    """Write feedback items as JSON lines, atomically.

    Args:
        path: Destination file.
        feedback: Items of any registered feedback type
            (:func:`~rewardlearn.feedback.feedback_types`).
        metadata: Optional JSON-serialisable notes (environment name, who answered, ...).
    """
    _check_path(path)
    atomic_write_text(path, feedback_to_text(feedback, metadata=metadata))


def _check_path(path) -> None:
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path: expected a file path, got {type(path).__name__}")


def _decode(data: bytes, path) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ValueError(
            f"{path}: expected UTF-8 text, found byte {data[error.start]:#04x} at offset "
            f"{error.start} ({error.reason})"
        ) from None


def _lines(text: str) -> list[str]:
    """Lines split on line feeds only: JSON strings may hold U+2028, U+0085 and the like."""
    lines = text.split("\n")
    if lines[-1] == "":
        lines.pop()
    return [line[:-1] if line.endswith("\r") else line for line in lines]


def _parse(line: str, where: str, what: str = "not JSON"):
    try:
        return json.loads(line)
    except json.JSONDecodeError as error:
        raise ValueError(f"{where}: {what} ({error})") from None
    except RecursionError:
        raise ValueError(f"{where}: {what} (nested too deeply to read)") from None


def _header(line: str, path) -> dict:
    header = _parse(line, str(path), "line 1 is not JSON")
    if not isinstance(header, dict) or header.get("format") != FORMAT_NAME:
        raise ValueError(f"{path}: not a rewardlearn feedback file (format {FORMAT_NAME!r})")
    return header


def feedback_metadata(path: str | os.PathLike) -> dict:
    """The metadata in the header of a feedback file (the environment it was given in, ...).

    Raises:
        TypeError: If ``path`` is not a path.
        ValueError: If the file is not UTF-8 or does not start with a feedback header.
    """
    _check_path(path)
    with open(path, "rb") as file:
        first = _lines(_decode(file.readline(), path) or "\n")
    metadata = _header(first[0] if first else "", path).get("metadata") or {}
    return metadata if isinstance(metadata, dict) else {}


def _build(record, mdp: TabularMDP | None, where: str) -> Feedback:
    if not isinstance(record, dict) or not isinstance(record.get("type"), str):
        raise ValueError(f"{where}: expected an object with a 'type'")
    types = feedback_types()
    name = record["type"]
    cls = types.get(name)
    if cls is None or cls.record_fields is None:
        known = sorted(key for key, value in types.items() if value.record_fields is not None)
        raise ValueError(f"{where}: unknown feedback type {name!r} (known: {', '.join(known)})")
    return cls.from_record(record, mdp)


def load_feedback(path: str | os.PathLike, mdp: TabularMDP | None = None) -> list[Feedback]:
    """Read a file written by :func:`save_feedback`, validating every record.

    Lines end at line feeds only (a trailing carriage return is dropped), so JSON strings
    may hold any other character.

    Args:
        path: The file.
        mdp: The MDP that demonstration, critique and other MDP-bound records were given
            in.

    Raises:
        TypeError: If ``path`` is not a path or ``mdp`` is neither None nor a TabularMDP.
        ValueError: For a file that is not UTF-8 text or not a rewardlearn feedback file,
            an unsupported version, or a record with a missing field, an unknown type, a
            value of the wrong kind or an out-of-range index; the message names the file
            and the line.
    """
    _check_path(path)
    if mdp is not None:
        check_mdp(mdp)
    lines = _lines(_decode(Path(path).read_bytes(), path))
    if not lines:
        raise ValueError(f"{path}: empty file")
    header = _header(lines[0], path)
    version = header.get("version")
    if type(version) is not int or version != FEEDBACK_SCHEMA_VERSION:
        raise ValueError(
            f"{path}: schema version {header.get('version')!r} is not supported "
            f"(expected {FEEDBACK_SCHEMA_VERSION})"
        )
    items = []
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        where = f"{path}: line {number}"
        record = _parse(line, where)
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

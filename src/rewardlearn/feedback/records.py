"""The record schema of a feedback type: its fields, and how JSON values become arguments.

Every feedback type lists its record fields (:class:`Field`); saving writes each field's
value as JSON and loading reads each one back by its kind before calling the constructor,
which checks it as it checks any argument.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rewardlearn.data.trajectory import Trajectory

__all__ = ["FIELD_KINDS", "Field", "from_json", "to_json"]

FIELD_KINDS = ("value", "numbers", "trajectories")


class Field(NamedTuple):
    """One field of a feedback record.

    Attributes:
        name: The record key, and the constructor argument it is passed as.
        kind: How the JSON value is read: ``"value"`` as it is (the constructor checks
            it), ``"numbers"`` as an array of numbers (booleans refused),
            ``"trajectories"`` as a list of ``{"states", "actions"}`` objects.
        optional: Whether a record may leave it out (the constructor's default applies).
        attribute: The attribute holding the value, where it is not ``name``.
    """

    name: str
    kind: str = "value"
    optional: bool = False
    attribute: str | None = None


def to_json(value):
    """``value`` as JSON-ready lists, numbers, strings, booleans and None."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Trajectory):
        return {"states": to_json(value.states), "actions": to_json(value.actions)}
    if isinstance(value, (list, tuple)):
        return [to_json(item) for item in value]
    return value


def from_json(value, name: str, kind: str):
    """A record's JSON ``value`` for the field ``name``, read as ``kind`` (see :class:`Field`).

    Raises:
        ValueError: If the value is not of that kind, naming the field.
    """
    if kind == "numbers":
        return array(value, name, "iuf", "numbers")
    if kind == "trajectories":
        if not isinstance(value, list):
            raise ValueError(f"{name}: expected a list of trajectories")
        return [trajectory(item, f"{name}[{i}]") for i, item in enumerate(value)]
    if kind == "value":
        return value
    raise ValueError(f"kind: expected one of {FIELD_KINDS} for field {name!r}, got {kind!r}")


def array(value, name: str, kinds: str, expected: str) -> np.ndarray:
    """``value`` (a JSON list) as an array whose dtype kind is one of ``kinds``.

    Booleans are not read as numbers, nor floats as indices.
    """
    try:
        result = np.asarray(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected an array of {expected}, got ragged lists") from None
    if result.dtype.kind not in kinds and not (result.size == 0 and result.dtype.kind == "f"):
        raise ValueError(f"{name}: expected an array of {expected}, got {result.dtype.name} data")
    if _holds_bool(value):  # numpy reads [true, 0] as integers
        raise ValueError(f"{name}: expected an array of {expected}, got booleans")
    return result.astype(np.int64) if kinds == "iu" else result


def _holds_bool(value) -> bool:
    stack = [value]
    while stack:
        item = stack.pop()
        if isinstance(item, bool):
            return True
        if isinstance(item, list):
            stack.extend(item)
    return False


def trajectory(value, name: str) -> Trajectory:
    """A ``{"states": [...], "actions": [...]}`` object as a tabular :class:`Trajectory`."""
    if not isinstance(value, dict):
        raise ValueError(f"{name}: expected an object with states and actions")
    for key in ("states", "actions"):
        if key not in value:
            raise ValueError(f"missing field {key!r} in {name}")
    states = array(value["states"], f"{name}.states", "iu", "integer state indices")
    actions = array(value["actions"], f"{name}.actions", "iu", "integer action indices")
    return Trajectory(states, actions)

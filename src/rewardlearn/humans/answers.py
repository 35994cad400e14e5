"""People's answers to stored queries: how a query is shown and how an answer is checked.

An answer arrives as a JSON value from a browser or a terminal; :func:`normalise` checks it
against its query and returns the form the store keeps, or raises
:class:`InvalidAnswerError` naming the field at fault. Nothing here touches the store.
"""

from __future__ import annotations

import itertools

import numpy as np

from rewardlearn.humans.domains import CHOICE_KINDS

__all__ = ["InvalidAnswerError", "display", "is_integer", "normalise"]


class InvalidAnswerError(ValueError):
    """An answer that does not fit its query; the message names the field at fault."""


def is_integer(value) -> bool:
    """Whether ``value`` is a Python or numpy integer (bools are not)."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def display(domain, record: dict) -> dict:
    """What a front end shows of a stored query record (no answers, no features)."""
    kind = record["kind"]
    if kind in CHOICE_KINDS:
        members = record["trajectories"]
        return {
            "kind": kind, "options": [domain.display(i) for i in members],
            "texts": [domain.text(i) for i in members],
        }  # fmt: skip
    if kind == "demonstration":
        return {"kind": kind, "start": record["start"], "horizon": record["horizon"]}
    states = record["trajectory"]["states"]
    return {"kind": kind, "trajectory": {"cells": states}, "steps": len(states)}


def _fields(answer, allowed: set[str]) -> None:
    if not isinstance(answer, dict):
        raise InvalidAnswerError(f"answer: expected a JSON object, got {type(answer).__name__}")
    unknown = sorted(set(answer) - allowed)
    if unknown:
        raise InvalidAnswerError(
            f"answer: unexpected field(s) {unknown}; expected {sorted(allowed)}"
        )
    missing = sorted(allowed - set(answer))
    if missing:
        raise InvalidAnswerError(f"answer: missing field(s) {missing}")


def _index(value, n: int, name: str) -> int:
    if not is_integer(value) or not 0 <= value < n:
        raise InvalidAnswerError(f"{name}: expected an integer in [0, {n}), got {value!r}")
    return int(value)


def normalise(domain, record: dict, answer):
    """The answer in its stored form, or :class:`InvalidAnswerError` naming what is wrong."""
    if isinstance(answer, dict) and "skip" in answer:
        _fields(answer, {"skip"})
        if answer["skip"] is not True:
            raise InvalidAnswerError(f"answer.skip: expected true, got {answer['skip']!r}")
        return {"skip": True}
    kind = record["kind"]
    if kind == "comparison":
        _fields(answer, {"choice"})
        choice = answer["choice"]
        if choice == "equal" and isinstance(choice, str):
            return {"choice": 2}
        if not (is_integer(choice) and choice in (0, 1)):
            raise InvalidAnswerError(
                f'answer.choice: expected 0 (first), 1 (second) or "equal", got {choice!r}'
            )
        return {"choice": int(choice)}
    if kind == "choice":
        _fields(answer, {"choice"})
        return {"choice": _index(answer["choice"], len(record["trajectories"]), "answer.choice")}
    if kind == "ranking":
        _fields(answer, {"order"})
        order, K = answer["order"], len(record["trajectories"])
        if not isinstance(order, list) or not 1 <= len(order) <= K:
            raise InvalidAnswerError(f"answer.order: expected a list of 1 to {K} option indices")
        order = [_index(value, K, "answer.order") for value in order]
        if len(set(order)) != len(order):
            raise InvalidAnswerError("answer.order: each option may be ranked once")
        return {"order": order}
    if kind == "critique":
        _fields(answer, {"bad"})
        bad, T = answer["bad"], len(record["trajectory"]["states"])
        if not isinstance(bad, list):
            raise InvalidAnswerError("answer.bad: expected a list of step indices")
        return {"bad": sorted({_index(step, T, "answer.bad") for step in bad})}
    if kind == "estop":
        _fields(answer, {"stop"})
        stop, T = answer["stop"], len(record["trajectory"]["states"])
        return {"stop": None if stop is None else _index(stop, T, "answer.stop")}
    _fields(answer, {"path"})
    path, horizon = answer["path"], record["horizon"]
    n_states = domain.mdp.n_states
    if not isinstance(path, list) or not 2 <= len(path) <= horizon + 1:
        raise InvalidAnswerError(
            f"answer.path: expected a list of 2 to {horizon + 1} cells, starting at the start"
        )
    cells = [_index(cell, n_states, "answer.path") for cell in path]
    if cells[0] != record["start"]:
        raise InvalidAnswerError(f"answer.path: must start at cell {record['start']}")
    for step, (here, there) in enumerate(itertools.pairwise(cells)):
        if there not in domain.neighbours(here):
            raise InvalidAnswerError(
                f"answer.path: step {step} jumps from cell {here} to {there}, which is not a "
                "neighbour"
            )
    return {"path": cells}

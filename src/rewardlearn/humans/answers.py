"""People's answers to stored queries: how a query is shown and how an answer is checked.

An answer arrives as a JSON value from a browser or a terminal; :func:`normalise` checks it
against its query and returns the form the store keeps, or raises
:class:`InvalidAnswerError` naming the field at fault. Each query kind
(:mod:`rewardlearn.humans.kinds`) holds its own display and checks; nothing here touches
the store.
"""

from __future__ import annotations

from rewardlearn.humans.kinds import InvalidAnswerError, check_fields, get_kind, is_integer

__all__ = ["InvalidAnswerError", "display", "is_integer", "normalise"]


def display(domain, record: dict) -> dict:
    """What a front end shows of a stored query record (no answers, no features)."""
    return get_kind(record["kind"]).display(domain, record)


def normalise(domain, record: dict, answer):
    """The answer in its stored form, or :class:`InvalidAnswerError` naming what is wrong."""
    if isinstance(answer, dict) and "skip" in answer:
        check_fields(answer, {"skip"})
        if answer["skip"] is not True:
            raise InvalidAnswerError(f"answer.skip: expected true, got {answer['skip']!r}")
        return {"skip": True}
    return get_kind(record["kind"]).normalise(domain, record, answer)

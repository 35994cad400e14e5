"""The base of query kinds for people, their registry and the checks answers share.

A query kind is everything the session manager, the terminal and the page need to ask one
kind of question: the domains it is offered in, the record it stores for the next query,
what a front end shows of that record, how an answer is checked and stored, the feedback
item the answer becomes, and the terminal's text for it. A kind registers itself where it
is defined (:func:`register`), and everything else finds it by name (:func:`get_kind`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

__all__ = [
    "KINDS",
    "InvalidAnswerError",
    "QueryKind",
    "check_fields",
    "check_index",
    "get_kind",
    "is_integer",
    "register",
]


class InvalidAnswerError(ValueError):
    """An answer that does not fit its query; the message names the field at fault."""


def is_integer(value) -> bool:
    """Whether ``value`` is a Python or numpy integer (bools are not)."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def check_fields(answer, allowed: set[str]) -> None:
    """Raise :class:`InvalidAnswerError` unless ``answer`` is an object with these fields."""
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


def check_index(value, n: int, name: str) -> int:
    """``value`` as an int in ``[0, n)``, else :class:`InvalidAnswerError` naming ``name``."""
    if not is_integer(value) or not 0 <= value < n:
        raise InvalidAnswerError(f"{name}: expected an integer in [0, {n}), got {value!r}")
    return int(value)


class QueryKind(ABC):
    """One kind of query a person answers; subclasses register one instance each.

    Attributes:
        name: The kind's name in settings, stored records and the page's module
            (``web/static/kinds/{name}.js``).
        needs: Attributes a domain must have to offer this kind.
        many_options: Whether the query shows more than two options (acquisition functions
            defined for pairs cannot score it).
        field: The answer's one field (``{"choice": ...}``, ``{"bad": [...]}``, ...).
        question: The terminal's question.
        help: What to type in the terminal.
        keeps_case: Whether :meth:`parse` gets the text as typed (stripped) rather than in
            lower case (free text, such as a sentence).
    """

    name: str = ""
    needs: tuple[str, ...] = ()
    many_options: bool = False
    field: str = ""
    question: str = ""
    help: str = ""
    keeps_case: bool = False

    def offered_in(self, domain) -> bool:
        """Whether ``domain`` can show this kind of query."""
        return all(hasattr(domain, name) for name in self.needs)

    def check_settings(self, settings, domain) -> None:
        """Refuse settings this kind cannot serve (ValueError naming the setting)."""
        return None  # every setting serves a kind that does not say otherwise

    def capacity(self, settings) -> int | None:
        """How many distinct queries a session can ask (None: no limit, e.g. planned ones)."""
        return None

    def acquisition_refusal(self, domain, acquisition: str, options: int) -> str | None:
        """Why ``acquisition`` cannot choose this kind's queries in ``domain``, or None.

        A kind whose queries an acquisition function scores asks that function to score a
        small pool of them; the function's own ValueError is the reason. Kinds that choose
        their queries otherwise (a planner, a random cell) return None.
        """
        return None

    @abstractmethod
    def next_record(self, settings, belief, domain, rng, used: set) -> dict:
        """The stored record of the next query.

        Args:
            settings: The session's :class:`rewardlearn.humans.settings.SessionSettings`.
            belief: The belief after the answers so far.
            domain: The session's query domain.
            rng: The generator seeded for this query (session seed, query id).
            used: Pool indices of the queries asked so far.
        """

    @abstractmethod
    def display(self, domain, record: dict) -> dict:
        """What a front end shows of a stored record (no answers, no features)."""

    @abstractmethod
    def normalise(self, domain, record: dict, answer) -> dict:
        """The answer (not a skip) in its stored form; :class:`InvalidAnswerError` if unfit."""

    @abstractmethod
    def feedback(self, settings, domain, record: dict, answer: dict):
        """The feedback item of a stored answer (not a skip)."""

    @abstractmethod
    def render(self, query: dict, domain) -> list[str]:
        """The terminal's lines for a displayed query: the question, then the query drawn."""

    @abstractmethod
    def parse(self, text: str, query: dict, domain) -> dict:
        """The answer typed as ``text`` (stripped; lower case unless :attr:`keeps_case`; no skip).

        Raises:
            ValueError: With what to type instead.
        """

    def answered(self, answer):
        """The value of the answer's one field, after checking it has only that field."""
        check_fields(answer, {self.field})
        return answer[self.field]

    def refuse(self) -> ValueError:
        """The error for text that is not an answer to this kind."""
        return ValueError(f"type {self.help}")


KINDS: dict[str, QueryKind] = {}
"""Every registered kind by name, in the order registered."""


def register(kind: QueryKind) -> QueryKind:
    """Add ``kind`` to :data:`KINDS` (once per name); returns it."""
    if not isinstance(kind, QueryKind):
        raise TypeError(f"kind: expected a QueryKind, got {type(kind).__name__}")
    if not kind.name or kind.name in KINDS:
        raise ValueError(f"kind: name {kind.name!r} is empty or registered already")
    KINDS[kind.name] = kind
    return kind


def get_kind(name) -> QueryKind:
    """The registered kind called ``name``.

    Raises:
        ValueError: For a name no kind has.
    """
    kind = KINDS.get(name) if isinstance(name, str) else None
    if kind is None:
        raise ValueError(f"kind: expected one of {', '.join(KINDS)}, got {name!r}")
    return kind

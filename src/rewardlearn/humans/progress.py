"""Where a session with a person stands: its belief, its counts and what it asks next.

:class:`SessionProgress` is what :class:`rewardlearn.humans.SessionManager` keeps in memory
for a session, brought up to date with the store one stored answer at a time: an answer
(the belief updated), a skip, or an undo (:data:`UNDO`, stored as the answer of the query
that was pending), which returns the belief to what it was before the answer it undoes and
asks that query again.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from rewardlearn.humans.kinds import get_kind
from rewardlearn.humans.settings import SessionSettings
from rewardlearn.inference.particles import ParticleBelief

__all__ = ["UNDO", "NothingToUndoError", "SessionProgress"]

UNDO = {"undo": True}
"""The stored answer of a query that was pending when the answer before it was undone."""


class NothingToUndoError(ValueError):
    """An undo with no answer before the pending query to undo (nothing changes)."""


@dataclass
class SessionProgress:
    """What a session holds in memory, kept in step with the store.

    Attributes:
        settings: The session's settings.
        belief: The belief after the answers seen so far.
        last_answered: Id of the last answered query seen (-1: none).
        n_answered: Answers that count (not skips, not undone).
        n_skipped: Skips that count (not undone).
        n_undone: Undos.
        n_queries: Queries seen, the pending one included.
        pending: Id of the unanswered query, or None.
        used: Pool indices of every query seen (not asked again).
        last_entry: ``"answer"``, ``"skip"`` or ``"undo"``: what the last stored answer was.
        last_record: The record of the last query answered or skipped.
        before_last: The belief before the last answer (what an undo returns to).
        redo: The record to ask again next (after an undo), or None.
    """

    settings: SessionSettings
    belief: ParticleBelief
    last_answered: int = -1
    n_answered: int = 0
    n_skipped: int = 0
    n_undone: int = 0
    n_queries: int = 0
    pending: int | None = None
    used: set = field(default_factory=set)
    last_entry: str | None = None
    last_record: dict | None = None
    before_last: ParticleBelief | None = None
    redo: dict | None = None

    @property
    def can_undo(self) -> bool:
        """Whether the last stored answer is an answer or a skip (an undo cannot be undone)."""
        return self.last_entry in ("answer", "skip")

    def answered(self, record: dict, belief: ParticleBelief, *, skipped: bool) -> None:
        """Take a stored answer (or skip) of ``record``; ``belief`` is the belief after it."""
        self.before_last, self.belief = self.belief, belief
        if skipped:
            self.n_skipped += 1
        else:
            self.n_answered += 1
        self.last_entry = "skip" if skipped else "answer"
        self.last_record = record

    def undo(self, record: dict) -> None:
        """Take an undo stored as the answer of ``record``, the query pending at the time."""
        self.belief, self.before_last = self.before_last, None
        if self.last_entry == "skip":
            self.n_skipped -= 1
        else:
            self.n_answered -= 1
        self.n_undone += 1
        self.used.discard(record.get("pool_index"))  # chosen after the undone answer: free again
        self.redo, self.last_entry = self.last_record, "undo"

    def wants_more(self) -> bool:
        """Whether the session asks another query after the answers it holds.

        It asks until ``queries`` answers count (skips too, if ``skips_count``); if skips do
        not count, at most twice ``queries`` queries in all (undone ones aside) and no more
        than the pool holds. The query an undo gives back is always asked again.
        """
        settings = self.settings
        if self.redo is not None:
            return True
        counted = self.n_answered + (self.n_skipped if settings.skips_count else 0)
        if counted >= settings.queries:
            return False
        if settings.skips_count:
            return True
        asked = self.n_queries - 2 * self.n_undone  # an undo takes a query and asks one again
        capacity = get_kind(settings.query).capacity(settings)
        full = capacity is not None and len(self.used) >= capacity
        return asked < 2 * settings.queries and not full

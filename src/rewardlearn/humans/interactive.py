"""Active-learning sessions with a person, over a :class:`SessionStore`.

:class:`SessionManager` is what the web page and the terminal front end both talk to. A
session asks one query at a time, checks every answer against its query, stores it
durably, updates a :class:`rewardlearn.inference.ParticleBelief` and picks the next query:

- comparisons (first / second / about equal, Davidson's tie model), choices among K and
  rankings are chosen from a pool of the domain's trajectories by an acquisition function
  of :mod:`rewardlearn.active`;
- critiques (mark the bad steps) show, of 30 optimal paths of posterior samples, the one
  whose marks are expected to tell most about the reward (Cui & Niekum 2018; the setting
  ``critique_path="information_gain"``), or one sample's path (``"posterior_sample"``);
- E-stops (stop the playback where it goes wrong) show what the robot would do now: the
  optimal path of one posterior sample (Thompson sampling), from a random start;
- demonstrations start where the belief's value-at-risk is highest (ActiveVaR, Brown et al.
  2018), or at random with ``acquisition="random"``.

Any query may be skipped, and the last answer undone while the query after it is pending
(:meth:`SessionManager.undo`): the undo is stored as that query's answer (``{"undo": true}``),
the belief returns to what it was before the undone answer, and the undone query is asked
again. Nothing is deleted: the participant's feedback export leaves skips, undone answers
and the undos out, and the experimenter's download keeps every stored answer, the undone
ones and the undos marked.

The belief is a pure function of the session's settings and its stored answers (every
random draw is seeded by the session seed and the query id), so after a restart replaying
the answers rebuilds the same belief and the same next query.
"""

from __future__ import annotations

import os
import threading
import time

import numpy as np

from rewardlearn.feedback.io import feedback_to_text
from rewardlearn.humans.answers import InvalidAnswerError, display, is_integer, normalise
from rewardlearn.humans.domains import make_domain
from rewardlearn.humans.kinds import get_kind
from rewardlearn.humans.progress import UNDO, NothingToUndoError, SessionProgress
from rewardlearn.humans.settings import DEFAULT_SETTINGS, SessionSettings, query_kinds
from rewardlearn.humans.store import (
    AlreadyAnsweredError,
    OutOfOrderAnswerError,
    SessionStore,
    UnknownSessionError,
)
from rewardlearn.humans.store_postgres import open_store
from rewardlearn.inference.particles import ParticleBelief, particle_belief

__all__ = [
    "DEFAULT_SETTINGS",
    "UNDO",
    "InvalidAnswerError",
    "NothingToUndoError",
    "SessionManager",
    "query_kinds",
]


class SessionManager:
    """Runs active-learning sessions whose every query and answer lives in a store.

    Safe to share between threads; operations on one session are serialised.

    Args:
        store: The session store (or a path to its SQLite file, or a ``postgresql://`` URL).
        defaults: Settings for sessions created without their own (see
            :data:`DEFAULT_SETTINGS`).
    """

    def __init__(self, store: SessionStore | str, defaults: dict | None = None) -> None:
        if not isinstance(store, (SessionStore, str, os.PathLike)):
            raise TypeError(
                f"store: expected a SessionStore or a path to its file, got {type(store).__name__}"
            )
        self.store = store if isinstance(store, SessionStore) else open_store(store)
        if defaults is not None and not isinstance(defaults, dict):
            raise TypeError(f"defaults: expected a dict of settings, got {type(defaults).__name__}")
        try:
            checked = SessionSettings.from_dict(dict(defaults or {}), draw_seed=False)
            self.defaults = checked.to_dict()
        except (ValueError, TypeError) as error:
            raise type(error)(f"defaults: {error}") from None
        self._live: dict[str, SessionProgress] = {}
        self._locks: dict[str, threading.Lock] = {}
        self._guard = threading.Lock()

    # -- sessions ---------------------------------------------------------------------------

    def create(self, **settings) -> str:
        """Start a session; returns its token. Keyword arguments override the defaults."""
        merged = SessionSettings.from_dict({**self.defaults, **settings})
        token = self.store.create_session(merged.to_dict())
        with self._lock(token):
            self._ensure_query(token, self._session(token))
        return token

    def _lock(self, token: str) -> threading.Lock:
        if not isinstance(token, str):
            raise UnknownSessionError(token)
        with self._guard:
            return self._locks.setdefault(token, threading.Lock())

    def _domain(self, settings: SessionSettings):
        return make_domain(settings.env, settings.pool_seed)

    def domain(self, token: str):
        """The session's query domain: its trajectories and how they are shown."""
        return self._domain(self._settings(token))

    def _settings(self, token: str) -> SessionSettings:
        """The session's stored settings, checked: a hand-edited record fails here, by name."""
        settings = self.store.settings(token)
        try:
            if not is_integer(settings.get("seed")):
                raise ValueError("seed: missing or not an integer")
            return SessionSettings.from_dict(settings, draw_seed=False)
        except (ValueError, TypeError) as error:
            raise self.store.record_error(token, f"the settings are unusable ({error})") from None

    def _read(self, token: str, query_id: int, read, *arguments, **keywords):
        """``read(...)`` of a stored record; a record of the wrong shape names itself."""
        try:
            return read(*arguments, **keywords)
        except InvalidAnswerError:
            raise
        except (KeyError, IndexError, TypeError, ValueError, AttributeError) as error:
            raise self.store.record_error(
                token, f"the record cannot be used ({type(error).__name__}: {error})",
                query_id=query_id,
            ) from None  # fmt: skip

    def _session(self, token: str) -> SessionProgress:
        """The in-memory session, brought up to date with what the store holds.

        Reads only what is new since the last call, so an answer costs the same late in a
        session as early; answers given elsewhere (another process on the same store) are
        picked up the same way.
        """
        live = self._live.get(token)
        if live is None:
            settings = self._settings(token)
            belief = particle_belief(
                len(self._domain(settings).feature_names), n_particles=settings.particles,
                moves=settings.moves, rng=np.random.default_rng([settings.seed, 0]),
            )  # fmt: skip
            live = SessionProgress(settings, belief)
        self._read_queries(token, live)
        answers = self.store.answers(token, after=live.last_answered)
        if answers and answers[-1][0] >= live.n_queries:  # added and answered meanwhile
            self._read_queries(token, live)
        for query_id, record, answer in answers:
            if answer == UNDO:
                if not live.can_undo:
                    raise self.store.record_error(
                        token, "an undo follows no answer", query_id=query_id
                    )
                live.undo(record)
            else:
                item = self._read(token, query_id, self._feedback, live.settings, record, answer)
                belief = live.belief
                if item is not None:
                    generator = np.random.default_rng([live.settings.seed, query_id + 1, 1])
                    belief = self._read(token, query_id, belief.update, item, rng=generator)
                live.answered(record, belief, skipped=item is None)
            live.last_answered = query_id
        if live.redo is not None and live.n_queries > live.last_answered + 1:
            live.redo = None  # the undone query was asked again already
        # the pending query of what was read, not of a later read: a query answered in
        # between must not look like a session with nothing pending and answers to come
        following = live.last_answered + 1
        live.pending = following if following < live.n_queries else None
        self._live[token] = live
        return live

    def _read_queries(self, token: str, live: SessionProgress) -> None:
        for query_id, record in self.store.queries(token, after=live.n_queries - 1):
            live.n_queries = query_id + 1
            if "pool_index" in record:
                live.used.add(record["pool_index"])

    # -- queries ----------------------------------------------------------------------------

    def _ensure_query(self, token: str, live: SessionProgress) -> int | None:
        """The pending query's id, adding the next one if none is pending (None when done).

        Another process on the same store (``rewardlearn ask`` beside ``serve``, say) may add
        or answer queries meanwhile; the store then refuses this process's query, and the
        session is read again and the next query chosen again from what the store holds. So
        None means the store holds an answer to every query the session asks.
        """
        while live.pending is None and live.wants_more():
            if live.redo is not None:
                record = dict(live.redo)
            else:
                record = self._next_record(live.settings, live.belief, live.n_queries, live.used)
            record["asked_at"] = time.time()  # for response times; no part of the belief
            added = self.store.add_query(token, record, expected_id=live.n_queries)
            if added is None:  # another process added the next query first
                live = self._session(token)
                continue
            live.pending, live.n_queries, live.redo = added, added + 1, None
            if "pool_index" in record:
                live.used.add(record["pool_index"])
        return live.pending

    def _next_record(self, settings: SessionSettings, belief, n_asked: int, used: set) -> dict:
        rng = np.random.default_rng([settings.seed, n_asked, 2])
        kind = get_kind(settings.query)
        return kind.next_record(settings, belief, self._domain(settings), rng, used)

    # -- answers ----------------------------------------------------------------------------

    def answer(self, token: str, query_id, answer) -> dict:
        """Check, store (durably) and learn from an answer; returns the new :meth:`state`.

        Args:
            token: The session.
            query_id: The id of the session's pending query.
            answer: A JSON object: ``{"choice": 0 | 1 | "equal"}`` for comparisons,
                ``{"choice": k}`` for choices, ``{"order": [...]}`` (best first) for rankings,
                ``{"bad": [steps]}`` for critiques, ``{"stop": step or None}`` for E-stops,
                ``{"path": [cells]}`` for demonstrations, ``{"sentence": text}`` for
                language queries, or ``{"skip": True}`` for any.

        Raises:
            UnknownSessionError: For a token that does not exist.
            UnknownQueryError: For a query id the session does not have.
            AlreadyAnsweredError: For a query answered before (a replay; nothing changes).
            OutOfOrderAnswerError: For a query asked after the pending one.
            InvalidAnswerError: For an answer that does not fit the query.
            StoreError: When the store cannot take the answer (nothing was stored) or holds
                a record of this session that cannot be used.
        """
        with self._lock(token):
            live = self._session(token)
            record = self.store.query(token, query_id)  # unknown ids raise here
            if live.pending is not None and query_id > live.pending:
                raise OutOfOrderAnswerError(query_id, live.pending)
            if live.pending != query_id:
                raise AlreadyAnsweredError(f"query {query_id} of this session is already answered")
            normalised = self._read(
                token, query_id, normalise, self._domain(live.settings), record, answer
            )
            self.store.answer(token, query_id, normalised)  # durable; replays raise here
            live = self._session(token)
            self._ensure_query(token, live)
            return self._state(token, live)

    def undo(self, token: str, query_id) -> dict:
        """Undo the answer (or skip) before the pending query ``query_id``; the new :meth:`state`.

        Stored as ``{"undo": true}``, the pending query's answer, durably; the undone query is
        asked again next and the belief is what it was before the undone answer.

        Raises:
            UnknownSessionError, UnknownQueryError: For a token or id that does not exist.
            AlreadyAnsweredError, OutOfOrderAnswerError: If ``query_id`` is not pending.
            NothingToUndoError: If no answer precedes it (the first query, or an undo).
        """
        with self._lock(token):
            live = self._session(token)
            self.store.query(token, query_id)  # unknown ids raise here
            if live.pending is not None and query_id > live.pending:
                raise OutOfOrderAnswerError(query_id, live.pending)
            if live.pending != query_id:
                raise AlreadyAnsweredError(f"query {query_id} of this session is already answered")
            if not live.can_undo:
                raise NothingToUndoError(
                    f"query_id: no answer before query {query_id} can be undone (it is the "
                    "first query, or comes right after an undo)"
                )
            self.store.answer(token, query_id, UNDO)  # durable; a concurrent answer raises
            live = self._session(token)
            self._ensure_query(token, live)
            return self._state(token, live)

    def state(self, token: str) -> dict:
        """Everything a front end shows: progress, the estimate and the pending query."""
        with self._lock(token):
            live = self._session(token)
            self._ensure_query(token, live)
            return self._state(token, live)

    def belief(self, token: str) -> ParticleBelief:
        """The session's current belief."""
        with self._lock(token):
            return self._session(token).belief

    def _state(self, token: str, live: SessionProgress) -> dict:
        settings = live.settings
        domain = self._domain(settings)
        belief = live.belief
        low, high = belief.interval(0.95)
        pending, skipped = live.pending, live.n_skipped
        query = None
        if pending is not None:
            query = self._read(token, pending, display, domain, self.store.query(token, pending))
            query["id"] = pending
        return {
            "env": settings.env, "query_kind": settings.query,
            "acquisition": settings.acquisition, "answered": live.n_answered,
            "skipped": skipped, "undone": live.n_undone, "total": settings.queries,
            "skips_count": settings.skips_count,
            "can_undo": pending is not None and live.can_undo,
            "done": pending is None,
            "features": list(domain.feature_names),
            "estimate": {"mean": belief.mean().tolist(), "low": low.tolist(),
                         "high": high.tolist()},
            "query": query,
        }  # fmt: skip

    # -- feedback ---------------------------------------------------------------------------

    def _feedback(self, settings: SessionSettings, record: dict, answer):
        """The feedback item of a stored answer (None for a skip)."""
        if record.get("kind") != settings.query:
            raise ValueError(f"kind {record.get('kind')!r} in a {settings.query} session")
        if answer == {"skip": True}:
            return None
        domain = self._domain(settings)
        item = get_kind(settings.query).feedback(settings, domain, record, answer)
        d = len(domain.feature_names)
        if item.n_features != d:
            raise ValueError(f"{item.n_features} features, the domain has {d}")
        return item

    def feedback(self, token: str) -> list:
        """The session's answers as feedback items, in the order asked.

        Skips, undone answers and the undos themselves are left out.
        """
        settings = self._settings(token)
        items, last = [], None
        for query_id, record, answer in self.store.answers(token):
            if answer == UNDO:
                if last == "item":
                    items.pop()
                last = "undo"
                continue
            item = self._read(token, query_id, self._feedback, settings, record, answer)
            if item is not None:
                items.append(item)
            last = "skip" if item is None else "item"
        return items

    def export(self, token: str) -> str:
        """The session's feedback as a :mod:`rewardlearn.feedback` dataset (JSON lines)."""
        settings = self._settings(token)
        domain = self._domain(settings)
        metadata = {
            "source": "rewardlearn session", "env": getattr(domain, "env_id", None) or
            settings.env, "query": settings.query, "features": list(domain.feature_names),
        }  # fmt: skip
        if settings.participant is not None:
            metadata["participant"] = settings.participant
        return feedback_to_text(self.feedback(token), metadata=metadata)

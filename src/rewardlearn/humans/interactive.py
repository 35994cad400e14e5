"""Active-learning sessions with a person, over a :class:`SessionStore`.

:class:`SessionManager` is what the web page and the terminal front end both talk to. A
session asks one query at a time, checks every answer against its query, stores it
durably, updates a :class:`rewardlearn.inference.ParticleBelief` and picks the next query:

- comparisons (first / second / about equal, Davidson's tie model), choices among K and
  rankings are chosen from a pool of the domain's trajectories by an acquisition function
  of :mod:`rewardlearn.active`;
- critiques (mark the bad steps) and E-stops (stop the playback where it goes wrong) show
  what the robot would do now: the optimal path of one posterior sample (Thompson
  sampling), from a random start;
- demonstrations start where the belief's value-at-risk is highest (ActiveVaR, Brown et al.
  2018), or at random with ``acquisition="random"``.

Any query may be skipped. The belief is a pure function of the session's settings and its
stored answers (every random draw is seeded by the session seed and the query id), so after
a restart replaying the answers rebuilds the same belief and the same next query.
"""

from __future__ import annotations

import functools
import itertools
import threading
from dataclasses import dataclass, field

import numpy as np

from rewardlearn.active.selection import _acquisition, score
from rewardlearn.active.state_queries import active_var
from rewardlearn.data.trajectory import Trajectory
from rewardlearn.feedback.choices import Choice, Ranking, WeakComparison
from rewardlearn.feedback.demonstrations import Demonstration
from rewardlearn.feedback.grounded import Critique, EStop
from rewardlearn.feedback.io import feedback_to_text
from rewardlearn.humans.domains import CHOICE_KINDS, QUERY_KINDS, make_domain
from rewardlearn.humans.store import AlreadyAnsweredError, SessionStore
from rewardlearn.inference.particles import ParticleBelief, particle_belief
from rewardlearn.planning._arrays import unambiguous_batch
from rewardlearn.planning.value_iteration import greedy_policy, value_iteration

__all__ = ["DEFAULT_SETTINGS", "InvalidAnswerError", "SessionManager", "query_kinds"]

DEFAULT_SETTINGS = {
    "env": "driver",
    "query": "comparison",
    "acquisition": "mutual_information",
    "queries": 20,
    "beta": None,  # None: the domain's default rationality
    "tie": 0.5,
    "options": 3,
    "particles": 400,
    "moves": 8,
    "scoring_samples": 200,
    "pool_seed": 0,
}
"""Settings of a new session; ``seed`` (of the particles and of every random choice) is
drawn per session unless given.

``env`` and ``query``: the domain and the kind of query; ``acquisition``: a name from
:data:`rewardlearn.active.ACQUISITIONS`; ``queries``: questions per session; ``beta``: the
person's rationality (None: the domain's default); ``tie``: Davidson's propensity for "about
equal"; ``options``: K for choices and rankings; ``particles``: size of the belief;
``moves``: Metropolis-Hastings moves per answer; ``scoring_samples``: particles the
acquisition function sees; ``pool_seed``: the seed of the domain's trajectories.
"""


def query_kinds(env: str, acquisition: str, pool_seed: int = 0) -> tuple[str, ...]:
    """The kinds of query a session in ``env`` with this acquisition function can ask."""
    kinds = make_domain(env, int(pool_seed)).query_kinds
    if acquisition == "volume_removal_rss17":  # its formula needs two options
        return tuple(kind for kind in kinds if kind not in ("choice", "ranking"))
    return kinds


class InvalidAnswerError(ValueError):
    """An answer that does not fit its query; the message names the field at fault."""


@dataclass
class _Live:
    """What a session holds in memory, kept in step with the store.

    Attributes:
        settings: The session's settings.
        belief: The belief after the answers seen so far.
        last_answered: Id of the last answered query seen (-1: none).
        n_answers: Answers seen, skips included.
        n_skipped: Skips among them.
        n_queries: Queries seen, the pending one included.
        pending: Id of the unanswered query, or None.
        used: Pool indices of every query seen (not asked again).
    """

    settings: dict
    belief: ParticleBelief
    last_answered: int = -1
    n_answers: int = 0
    n_skipped: int = 0
    n_queries: int = 0
    pending: int | None = None
    used: set = field(default_factory=set)


def _is_int(value) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def _check_settings(settings: dict, *, draw_seed: bool = True) -> dict:
    unknown = sorted(set(settings) - set(DEFAULT_SETTINGS) - {"seed"})
    if unknown:
        raise ValueError(
            f"settings: unknown {unknown}; expected some of {sorted(DEFAULT_SETTINGS)}"
        )
    merged = {**DEFAULT_SETTINGS, **settings}
    domain = make_domain(merged["env"], int(merged["pool_seed"]))
    if merged["query"] not in QUERY_KINDS:
        raise ValueError(
            f"query: expected one of {', '.join(QUERY_KINDS)}, got {merged['query']!r}"
        )
    if merged["query"] not in domain.query_kinds:
        raise ValueError(
            f"query: the {domain.name} domain offers {', '.join(domain.query_kinds)}, "
            f"not {merged['query']!r}"
        )
    _acquisition(merged["acquisition"])
    if merged["query"] not in query_kinds(
        merged["env"], merged["acquisition"], merged["pool_seed"]
    ):
        raise ValueError(
            f"acquisition: {merged['acquisition']} is defined for pairwise queries, not "
            f"{merged['query']!r}"
        )
    for name, low in (("queries", 1), ("particles", 10), ("moves", 0), ("options", 2),
                      ("scoring_samples", 10)):  # fmt: skip
        if not _is_int(merged[name]) or merged[name] < low:
            raise ValueError(f"{name}: expected an integer >= {low}, got {merged[name]!r}")
    if merged["options"] > len(domain.features):
        raise ValueError(f"options: the pool has only {len(domain.features)} trajectories")
    merged["beta"] = float(domain.default_beta if merged["beta"] is None else merged["beta"])
    for name in ("beta", "tie"):
        if not (np.isfinite(merged[name]) and merged[name] > 0):
            raise ValueError(f"{name}: expected a positive number, got {merged[name]!r}")
    if "seed" not in merged and draw_seed:
        merged["seed"] = int(np.random.default_rng().integers(2**31))
    if "seed" in merged and not _is_int(merged["seed"]):
        raise ValueError(f"seed: expected an integer, got {merged['seed']!r}")
    return merged


class SessionManager:
    """Runs active-learning sessions whose every query and answer lives in a store.

    Safe to share between threads; operations on one session are serialised.

    Args:
        store: The session store (or a path to its SQLite file).
        defaults: Settings for sessions created without their own (see
            :data:`DEFAULT_SETTINGS`).
    """

    def __init__(self, store: SessionStore | str, defaults: dict | None = None) -> None:
        self.store = store if isinstance(store, SessionStore) else SessionStore(store)
        self.defaults = _check_settings(dict(defaults or {}), draw_seed=False)
        self._live: dict[str, _Live] = {}
        self._locks: dict[str, threading.Lock] = {}
        self._guard = threading.Lock()

    # -- sessions ---------------------------------------------------------------------------

    def create(self, **settings) -> str:
        """Start a session; returns its token. Keyword arguments override the defaults."""
        merged = _check_settings({**self.defaults, **settings})
        token = self.store.create_session(merged)
        with self._lock(token):
            self._ensure_query(token, self._session(token))
        return token

    def _lock(self, token: str) -> threading.Lock:
        with self._guard:
            return self._locks.setdefault(token, threading.Lock())

    def _domain(self, settings: dict):
        return make_domain(settings["env"], int(settings["pool_seed"]))

    def domain(self, token: str):
        """The session's query domain: its trajectories and how they are shown."""
        return self._domain(self.store.settings(token))

    def _session(self, token: str) -> _Live:
        """The in-memory session, brought up to date with what the store holds.

        Reads only what is new since the last call, so an answer costs the same late in a
        session as early; answers given elsewhere (another process on the same store) are
        picked up the same way.
        """
        live = self._live.get(token)
        if live is None:
            settings = self.store.settings(token)
            belief = particle_belief(
                len(self._domain(settings).feature_names), n_particles=settings["particles"],
                moves=settings["moves"], rng=np.random.default_rng([settings["seed"], 0]),
            )  # fmt: skip
            live = _Live(settings, belief)
        for query_id, record in self.store.queries(token, after=live.n_queries - 1):
            live.n_queries = query_id + 1
            if "pool_index" in record:
                live.used.add(record["pool_index"])
        for query_id, record, answer in self.store.answers(token, after=live.last_answered):
            item = self._feedback(live.settings, record, answer)
            if item is None:
                live.n_skipped += 1
            else:
                generator = np.random.default_rng([live.settings["seed"], query_id + 1, 1])
                live.belief = live.belief.update(item, rng=generator)
            live.last_answered = query_id
            live.n_answers += 1
        live.pending = self.store.next_query(token)
        self._live[token] = live
        return live

    # -- queries ----------------------------------------------------------------------------

    def _pool(self, settings: dict) -> Choice:
        return _pool(settings["env"], int(settings["pool_seed"]), settings["query"],
                     settings["options"], settings["beta"], settings["tie"])  # fmt: skip

    def _ensure_query(self, token: str, live: _Live) -> int | None:
        """The pending query's id, adding the next one if none is pending (None when done)."""
        if live.pending is not None:
            return live.pending
        settings = live.settings
        if live.n_queries >= settings["queries"]:
            return None
        record = self._next_record(settings, live.belief, live.n_queries, live.used)
        if record is None:
            return None
        added = self.store.add_query(token, record, expected_id=live.n_queries)
        if added is None:  # another process (rewardlearn ask, say) added it first
            return self._session(token).pending
        live.pending, live.n_queries = added, added + 1
        if "pool_index" in record:
            live.used.add(record["pool_index"])
        return live.pending

    def _next_record(
        self, settings: dict, belief: ParticleBelief, n_asked: int, used: set
    ) -> dict | None:
        kind = settings["query"]
        rng = np.random.default_rng([settings["seed"], n_asked, 2])
        domain = self._domain(settings)
        if kind in CHOICE_KINDS:
            pool = self._pool(settings)
            samples = _spread_subset(belief.samples, settings["scoring_samples"])
            scores = score(pool, samples, settings["acquisition"], rng=rng)
            scores[list(used)] = -np.inf
            if not np.isfinite(scores).any():
                return None  # every query of the pool was asked
            best = int(np.argmax(scores))
            return {
                "kind": kind, "pool_index": best,
                "trajectories": _pool_members(settings)[best].tolist(),
                "features": pool.options[best].tolist(),
            }  # fmt: skip
        mdp = domain.mdp
        if kind == "demonstration":
            if settings["acquisition"] == "random":
                start = int(rng.integers(mdp.n_states))
            else:
                samples = _spread_subset(belief.samples, settings["scoring_samples"])
                rewards = unambiguous_batch(mdp, mdp.reward(belief.mean()[None]))
                policy = greedy_policy(value_iteration(mdp, rewards).Q[0])
                start = active_var(mdp, samples, policy).state
            return {"kind": kind, "start": start, "horizon": domain.horizon}
        # critique and E-stop: what the robot would do under one posterior sample
        weights = belief.samples[rng.integers(len(belief.samples))]
        Q = value_iteration(mdp, unambiguous_batch(mdp, mdp.reward(weights[None]))).Q[0]
        path = domain.rollout(greedy_policy(Q), int(rng.integers(mdp.n_states)), rng)
        return {
            "kind": kind,
            "trajectory": {"states": path.states.tolist(), "actions": path.actions.tolist()},
            "step_features": domain.step_features(path).tolist(),
        }

    # -- answers ----------------------------------------------------------------------------

    def answer(self, token: str, query_id, answer) -> dict:
        """Check, store (durably) and learn from an answer; returns the new :meth:`state`.

        Args:
            token: The session.
            query_id: The id of the session's pending query.
            answer: A JSON object: ``{"choice": 0 | 1 | "equal"}`` for comparisons,
                ``{"choice": k}`` for choices, ``{"order": [...]}`` (best first) for rankings,
                ``{"bad": [steps]}`` for critiques, ``{"stop": step or None}`` for E-stops,
                ``{"path": [cells]}`` for demonstrations, or ``{"skip": True}`` for any.

        Raises:
            UnknownSessionError: For a token that does not exist.
            UnknownQueryError: For a query id the session does not have.
            AlreadyAnsweredError: For a query answered before (a replay; nothing changes).
            InvalidAnswerError: For an answer that does not fit the query.
        """
        with self._lock(token):
            live = self._session(token)
            record = self.store.query(token, query_id)  # unknown ids raise here
            if live.pending != query_id:
                raise AlreadyAnsweredError(f"query {query_id} of this session is already answered")
            normalised = _normalise(live.settings, self._domain(live.settings), record, answer)
            self.store.answer(token, query_id, normalised)  # durable; replays raise here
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

    def _state(self, token: str, live: _Live) -> dict:
        settings = live.settings
        domain = self._domain(settings)
        belief = live.belief
        low, high = belief.interval(0.95)
        pending, skipped = live.pending, live.n_skipped
        query = None
        if pending is not None:
            query = _display(domain, self.store.query(token, pending))
            query["id"] = pending
        return {
            "env": settings["env"], "query_kind": settings["query"],
            "acquisition": settings["acquisition"], "answered": live.n_answers - skipped,
            "skipped": skipped, "total": settings["queries"], "done": pending is None,
            "features": list(domain.feature_names),
            "estimate": {"mean": belief.mean().tolist(), "low": low.tolist(),
                         "high": high.tolist()},
            "query": query,
        }  # fmt: skip

    # -- feedback ---------------------------------------------------------------------------

    def _feedback(self, settings: dict, record: dict, answer):
        if answer == {"skip": True}:
            return None
        kind, beta = record["kind"], settings["beta"]
        if kind == "comparison":
            features = np.asarray(record["features"])[None]
            return WeakComparison(features, [answer["choice"]], beta=beta, tie=settings["tie"])
        if kind == "choice":
            return Choice(np.asarray(record["features"])[None], [answer["choice"]], beta=beta)
        if kind == "ranking":
            return Ranking(np.asarray(record["features"])[None], [answer["order"]], beta=beta)
        mdp = self._domain(settings).mdp
        if kind == "critique":
            path = record["trajectory"]
            good = [step not in answer["bad"] for step in range(len(path["states"]))]
            return Critique(mdp, path["states"], path["actions"], good, beta=beta)
        if kind == "estop":
            return EStop(np.asarray(record["step_features"]), answer["stop"], beta=beta)
        cells = answer["path"]
        actions = [self._domain(settings).neighbours(a)[b] for a, b in itertools.pairwise(cells)]
        return Demonstration(mdp, [Trajectory(np.array(cells[:-1]), np.array(actions))], beta=beta)

    def feedback(self, token: str) -> list:
        """The session's answers as feedback items (skips left out), in the order asked."""
        settings = self.store.settings(token)
        items = (self._feedback(settings, r, a) for _, r, a in self.store.answers(token))
        return [item for item in items if item is not None]

    def export(self, token: str) -> str:
        """The session's feedback as a :mod:`rewardlearn.feedback` dataset (JSON lines)."""
        settings = self.store.settings(token)
        domain = self._domain(settings)
        metadata = {
            "source": "rewardlearn session", "env": getattr(domain, "env_id", None) or
            settings["env"], "query": settings["query"], "features": list(domain.feature_names),
        }  # fmt: skip
        return feedback_to_text(self.feedback(token), metadata=metadata)


def _spread_subset(samples: np.ndarray, k: int) -> np.ndarray:
    """About k evenly spaced particles.

    Resampled particles are ordered by their ancestors, so the first k would favour a few.
    """
    return samples[:: -(-len(samples) // k)]


def _pool_members(settings: dict) -> np.ndarray:
    return _members(settings["env"], int(settings["pool_seed"]), settings["query"],
                    settings["options"])  # fmt: skip


@functools.lru_cache(maxsize=32)
def _members(env: str, pool_seed: int, kind: str, options: int) -> np.ndarray:
    """``(m, K)`` trajectory indices of each query of the pool."""
    n = len(make_domain(env, pool_seed).features)
    if kind == "comparison":
        return np.stack(np.triu_indices(n, k=1), axis=1)
    rng = np.random.default_rng([pool_seed, options])
    subsets = np.argsort(rng.random((600, n)), axis=1)[:, :options]
    return np.unique(np.sort(subsets, axis=1), axis=0)


@functools.lru_cache(maxsize=32)
def _pool(env, pool_seed, kind, options, beta, tie) -> Choice:
    features = make_domain(env, pool_seed).features[_members(env, pool_seed, kind, options)]
    if kind == "comparison":
        return WeakComparison(features, beta=beta, tie=tie)
    return (Ranking if kind == "ranking" else Choice)(features, beta=beta)


def _display(domain, record: dict) -> dict:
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
    if not _is_int(value) or not 0 <= value < n:
        raise InvalidAnswerError(f"{name}: expected an integer in [0, {n}), got {value!r}")
    return int(value)


def _normalise(settings: dict, domain, record: dict, answer):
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
        if not (_is_int(choice) and choice in (0, 1)):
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

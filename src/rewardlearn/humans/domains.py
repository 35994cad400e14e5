"""Where the trajectories a person judges come from, and how each is shown.

A query domain holds a fixed pool of trajectories: their features ``(N, d)`` for learning,
and for each one a JSON-ready ``display`` payload the page animates (the Driver task as a
state trajectory drawn on a canvas, a grid path drawn as SVG, a gymnasium environment as
rendered frames). A domain is built from its name and a seed, so a server that restarts
rebuilds exactly the pool its stored sessions refer to.

- ``driver``: the Driver task (:class:`rewardlearn.envs.DriverTask`), random control
  sequences.
- ``gridworld`` (or any registered grid environment, e.g. ``FeatureGrid-8x8-v0``): rollouts
  of optimal policies for random rewards from random starts; the only domain that also
  offers critiques, E-stops and demonstrations, since those need states and actions.
- ``mountain_car``: MountainCarContinuous-v0 with held controls
  (:class:`rewardlearn.envs.GymQueryDomain`), shown as frames rendered by gymnasium
  (:mod:`rewardlearn.humans.mountain_car`).
"""

from __future__ import annotations

import functools
import itertools

import numpy as np

from rewardlearn._validation import as_rng, check_positive_int
from rewardlearn.data.rollouts import rollouts
from rewardlearn.data.trajectory import Trajectory, trajectory_features
from rewardlearn.envs.driver import (
    DRIVER_FEATURES,
    LANES,
    DriverTask,
    driver_features,
    driver_states,
    other_car_states,
)
from rewardlearn.envs.gridworld import ACTION_NAMES
from rewardlearn.envs.mdp import TabularMDP
from rewardlearn.envs.shapes import unambiguous_batch
from rewardlearn.planning.value_iteration import greedy_policy, value_iteration

__all__ = [
    "DOMAINS",
    "DriverDomain",
    "GridDomain",
    "make_domain",
]


def __getattr__(name: str):
    """``CHOICE_KINDS``, ``QUERY_KINDS`` (from the registry) and ``MountainCarDomain``."""
    from rewardlearn.humans.kinds import KINDS
    from rewardlearn.humans.kinds.pooled import PoolKind

    if name == "CHOICE_KINDS":
        return tuple(key for key, kind in KINDS.items() if isinstance(kind, PoolKind))
    if name == "QUERY_KINDS":
        return tuple(KINDS)
    if name == "MountainCarDomain":
        from rewardlearn.humans.mountain_car import MountainCarDomain

        return MountainCarDomain
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class _Offers:
    """The ``query_kinds`` a domain offers: every registered kind whose needs it meets."""

    @property
    def query_kinds(self) -> tuple[str, ...]:
        """Names of the query kinds this domain can show, in the order registered."""
        from rewardlearn.humans.kinds import offered

        return offered(self)


_GRID_ALIASES = {"gridworld": "FeatureGrid-5x5-v0"}
DOMAINS = ("driver", "gridworld", "mountain_car")
"""Domain names; registered grid environments are accepted too."""

_PALETTE = ("#e9c46a", "#2a9d8f", "#e76f51", "#8ab17d", "#6d597a", "#f4a261", "#457b9d",
            "#b5838d")  # fmt: skip
_COLOUR_NAMES = ("yellow", "teal", "coral", "green", "purple", "orange", "blue", "pink")
_DRIVER_TASK = (
    "The orange robot car drives up the road; the blue car keeps straight on in the right "
    "lane. Go by how you would want the orange car to drive."
)
_GRID_TASK = (
    "The robot walks from the cell marked S across coloured cells. There is no right "
    "answer: go by what you would want it to do."
)
_LANE_WIDTH = 0.17
_SPEEDS = ((-0.05, "reversing"), (0.15, "almost stopped"), (0.5, "going slowly"),
           (0.8, "at a steady speed"))  # fmt: skip


class DriverDomain(_Offers):
    """Random Driver trajectories.

    Args:
        seed: Seed of the pool.
        n_trajectories: Pool size N.
    """

    name = "driver"
    feature_names = DRIVER_FEATURES
    default_beta = 1.0

    def __init__(self, seed: int = 0, n_trajectories: int = 40) -> None:
        task = DriverTask(rng=seed)
        self.controls = task.random_controls(check_positive_int(n_trajectories, "n_trajectories"))
        self.states = driver_states(self.controls)  # (N, 51, 4)
        self.features = driver_features(self.states)
        self._display = [{"states": np.round(s, 4).tolist()} for s in self.states]

    def describe(self) -> dict:
        """What the page needs to draw every trajectory of this domain."""
        return {
            "kind": "driver",
            "lanes": LANES.tolist(),
            "road_half_width": 0.255,
            "other_car": np.round(other_car_states(), 4).tolist(),
            "dt": 0.1,
            "task": _DRIVER_TASK,
            "robot_colour": "#f08c1e",
            "other_colour": "#2858dc",
            "car_size": [0.06, 0.12],
        }

    def display(self, index: int) -> dict:
        """The payload the page animates for trajectory ``index``."""
        return self._display[index]

    def text(self, index: int) -> str:
        """Where the robot car ends and how fast it goes, in words."""
        return _driver_text(self.states[index], other_car_states())

    @property
    def language_grounding(self):
        """The shipped Driver sentence grounding (:func:`rewardlearn.language.driver_grounding`).

        Loaded on first use and shared by every Driver domain; the ``language`` query kind
        reads it. Needs the ``language`` extra (the sentence encoder).

        Raises:
            ImportError: If the extra is not installed, saying how to install it.
        """
        return _driver_grounding()


@functools.cache
def _driver_grounding():
    from rewardlearn.humans.kinds.language import language_extra_missing
    from rewardlearn.language import driver_grounding

    missing = language_extra_missing()
    if missing:
        raise ImportError(
            f"language queries need the language extra ({', '.join(missing)} missing): "
            "pip install 'rewardlearn[language]'"
        )
    return driver_grounding()


def _driver_text(states: np.ndarray, other: np.ndarray) -> str:
    """A Driver trajectory in words: where it ends, its speed, near misses.

    Args:
        states: ``(T, 4)`` robot states (x, y, heading, speed).
        other: ``(T, 2)`` positions of the other car.
    """
    x, y, _, v = states[-1]
    lanes = abs(x) / _LANE_WIDTH
    side = "left" if x < 0 else "right"
    if abs(x) <= 0.255:  # on the road: name the lane it is in
        lane = ("left", "middle", "right")[int(np.argmin(np.abs(LANES - x)))]
        where = f"ends in the {lane} lane"
    else:
        where = f"ends off the road, {lanes:.1f} lanes to the {side}"
    if y < states[0, 1]:
        where += ", behind where it started"
    speed = next((words for limit, words in _SPEEDS if v < limit), "going fast")
    gap = np.min(np.hypot(states[:, 0] - other[:, 0], states[:, 1] - other[:, 1]))
    close = "; comes very close to the blue car" if gap < 0.15 else ""
    return f"{where}, {speed}{close}"


class GridDomain(_Offers):
    """Paths on a grid world with one-hot (colour) or other state features.

    Args:
        env: A registered grid environment name (``gridworld`` means ``FeatureGrid-5x5-v0``)
            or a :class:`TabularMDP` with ``grid_shape``.
        seed: Seed of the pool.
        n_trajectories: Pool size N.
        horizon: Steps per path.
    """

    name = "gridworld"
    default_beta = 5.0

    def __init__(
        self, env="gridworld", seed: int = 0, n_trajectories: int = 40, horizon: int = 8
    ) -> None:
        if isinstance(env, TabularMDP):
            mdp, self.env_id = env, None
        else:
            from rewardlearn.envs.registry import make

            self.env_id = _GRID_ALIASES.get(env, env)
            mdp = make(self.env_id)
        if mdp.grid_shape is None or mdp.horizon is not None or mdp.state_action_features:
            raise ValueError(
                "env: expected a discounted grid world with state features (grid_shape set)"
            )
        self.mdp = mdp
        self.horizon = check_positive_int(horizon, "horizon")
        self.feature_names = tuple(f"colour {k}" for k in range(mdp.n_features))
        self.colour_names = tuple(
            _COLOUR_NAMES[k % len(_COLOUR_NAMES)] for k in range(mdp.n_features)
        )
        rng = as_rng(seed)
        weights = rng.normal(size=(check_positive_int(n_trajectories, "n_trajectories"),
                                   mdp.n_features))  # fmt: skip
        Q = value_iteration(mdp, unambiguous_batch(mdp, mdp.reward(weights))).Q
        self.trajectories = [
            self.rollout(greedy_policy(Q[i]), int(rng.integers(mdp.n_states)), rng)
            for i in range(len(weights))
        ]
        self.features = trajectory_features(mdp, self.trajectories)

    def rollout(self, policy: np.ndarray, start: int, rng) -> Trajectory:
        """One path of ``horizon`` steps of an ``(S, A)`` policy from cell ``start``."""
        initial = np.zeros(self.mdp.n_states)
        initial[start] = 1.0
        return rollouts(self.mdp.replace(initial=initial), policy, 1, self.horizon, rng)[0]

    def step_features(self, trajectory: Trajectory) -> np.ndarray:
        """``(T, d)`` discounted features of each step, ``gamma^t phi(s_t)``."""
        discount = self.mdp.gamma ** np.arange(len(trajectory.states))
        return discount[:, None] * self.mdp.features[trajectory.states]

    def neighbours(self, cell: int) -> dict[int, int]:
        """``{next cell: action}`` of every action from ``cell`` (the most likely outcome).

        Where several actions reach the same cell (a move into a wall, or staying), the
        highest-numbered one is kept, so staying put is the ``stay`` action.
        """
        rows = self.mdp.transitions[cell * self.mdp.n_actions : (cell + 1) * self.mdp.n_actions]
        reached = {}
        for action in reversed(range(self.mdp.n_actions)):
            row = rows[[action]]
            target = int(row.indices[np.argmax(row.data)])
            reached.setdefault(target, action)
        return reached

    def describe(self) -> dict:
        """Grid size, each cell's colour and the palette."""
        rows, cols = self.mdp.grid_shape
        colours = np.argmax(self.mdp.features, axis=1).tolist()
        return {
            "kind": "grid", "rows": rows, "cols": cols, "colours": colours,
            "palette": [_PALETTE[k % len(_PALETTE)] for k in range(self.mdp.n_features)],
            "actions": list(ACTION_NAMES),
            "colour_names": list(self.colour_names), "feature_labels": list(self.colour_names),
            "feature_colours": [_PALETTE[k % len(_PALETTE)] for k in range(self.mdp.n_features)],
            "task": _GRID_TASK,
        }  # fmt: skip

    def display(self, index: int) -> dict:
        """The path of pool trajectory ``index``."""
        return {"cells": self.trajectories[index].states.tolist()}

    def text(self, index: int) -> str:
        """The path in words: its start (marked S on the page), its moves, its colours."""
        return _path_words(self.mdp, self.trajectories[index].states, self.colour_names)


_MOVES = {-1: "left", 1: "right", 0: "wait"}


def _path_words(mdp: TabularMDP, cells, colour_names) -> str:
    """A path as its start cell, its moves and the colours it steps on, in words.

    Args:
        mdp: The grid world.
        cells: The path's cells, start first.
        colour_names: The name of each feature's colour.
    """
    cols = mdp.grid_shape[1]
    cells = np.asarray(cells).tolist()
    moves = []
    for a, b in itertools.pairwise(cells):
        step = b - a
        moves.append(
            "down" if step == cols else "up" if step == -cols else _MOVES.get(step, "jump")
        )
    colours = np.argmax(mdp.features[cells[1:]], axis=1) if len(cells) > 1 else []
    counts = {k: int(np.sum(colours == k)) for k in dict.fromkeys(np.asarray(colours).tolist())}
    visited = ", ".join(
        f"{n} step{'s' if n > 1 else ''} on {colour_names[k]}" for k, n in counts.items()
    )
    start = f"starts at S (row {cells[0] // cols + 1}, column {cells[0] % cols + 1})"
    return f"{start}; moves {' '.join(moves) or 'nowhere'}" + (f"; {visited}" if visited else "")


def path_text(mdp: TabularMDP, cells) -> str:
    """A path written as ``(row, col)`` cells."""
    cols = mdp.grid_shape[1]
    return " ".join(f"({c // cols},{c % cols})" for c in np.asarray(cells).tolist())


@functools.cache
def make_domain(name: str, seed: int = 0):
    """The domain called ``name`` with pool seed ``seed`` (built once, then shared).

    Never evicted: a session's feedback refers to its domain's MDP, and a belief replayed
    from the store must see the same object as the live one.
    """
    if name == "driver":
        return DriverDomain(seed)
    if name == "mountain_car":
        from rewardlearn.humans.mountain_car import MountainCarDomain

        return MountainCarDomain(seed)
    from rewardlearn.envs.registry import registered

    grids = {spec.id for spec in registered()} | set(_GRID_ALIASES)
    if name in grids:
        return GridDomain(name, seed)
    raise ValueError(
        f"env: unknown domain {name!r}; expected one of {', '.join(DOMAINS)} or a registered "
        "grid environment (rewardlearn envs)"
    )

"""What the learning-from-demonstration estimators share."""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from rewardlearn.data.trajectory import Trajectory, check_trajectories
from rewardlearn.envs.mdp import TabularMDP

REWARD_KINDS = ("linear", "tabular")


class Pairs(NamedTuple):
    """All (step, state, action) triples of a set of demonstrations, concatenated.

    Attributes:
        steps: ``(N,)`` time step of each pair within its demonstration.
        states: ``(N,)`` state indices.
        actions: ``(N,)`` action indices.
        n_demos: How many demonstrations they came from.
    """

    steps: np.ndarray
    states: np.ndarray
    actions: np.ndarray
    n_demos: int

    def start_distribution(self, n_states: int) -> np.ndarray:
        """Empirical distribution ``(S,)`` of the demonstrations' first states."""
        starts = np.bincount(self.states[self.steps == 0], minlength=n_states)
        return starts / starts.sum()

    @property
    def horizon(self) -> int:
        """Length of the longest demonstration."""
        return int(self.steps.max()) + 1


def demonstration_pairs(mdp: TabularMDP, demonstrations: Sequence[Trajectory]) -> Pairs:
    """Validate tabular demonstrations and flatten them into (step, state, action) arrays."""
    demonstrations = list(demonstrations)
    check_trajectories(mdp, demonstrations)
    lengths = np.array([len(d) for d in demonstrations])
    if not lengths.any():
        raise ValueError("demonstrations: every demonstration is empty")
    steps = np.arange(lengths.sum()) - np.repeat(np.cumsum(lengths) - lengths, lengths)
    states = np.concatenate([d.states for d in demonstrations]).astype(np.int64)
    actions = np.concatenate([d.actions for d in demonstrations]).astype(np.int64)
    return Pairs(steps, states, actions, len(demonstrations))


def reward_features(mdp: TabularMDP, kind: str) -> np.ndarray:
    """Features a reward is linear in: the MDP's own, or one-hot per state (tabular)."""
    if kind == "linear":
        return mdp.features
    if kind == "tabular":
        return np.eye(mdp.n_states)
    raise ValueError(f"reward: expected one of {REWARD_KINDS}, got {kind!r}")


def linear_reward(features: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """``features @ weights`` for ``(S, d)`` / ``(S, A, d)`` features, with the batch first."""
    reward = features @ np.asarray(weights).T
    return np.moveaxis(reward, -1, 0) if np.ndim(weights) == 2 else reward


def optional_import(module: str, needed_by: str, install: str):
    """Import an optional dependency, or say which extra brings it."""
    try:
        return importlib.import_module(module)
    except ImportError as error:  # pragma: no cover - depends on the environment
        raise ImportError(f"{needed_by} needs {module}: {install}") from error


def check_positive(value, name: str) -> float:
    """``value`` as a positive finite float."""
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name}: expected a positive number, got {value}")
    return value


class EstimatorMixin:
    """scikit-learn habits: settings in ``__init__``, shown by ``repr``, read by ``get_params``."""

    def get_params(self) -> dict:
        """The settings given to ``__init__``."""
        parameters = inspect.signature(type(self).__init__).parameters
        return {name: getattr(self, name) for name in parameters if name != "self"}

    def __repr__(self) -> str:
        settings = ", ".join(f"{key}={value!r}" for key, value in self.get_params().items())
        return f"{type(self).__name__}({settings})"

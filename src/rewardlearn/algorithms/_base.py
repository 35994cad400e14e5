"""What the learning-from-demonstration estimators share."""

from __future__ import annotations

import importlib
import inspect

import numpy as np

from rewardlearn._validation import (  # noqa: F401 - re-exported for estimators
    check_choice,
    check_positive,
)
from rewardlearn.envs.mdp import (
    TabularMDP,
    check_tabular_mdp,  # noqa: F401 - re-exported for estimators
)

REWARD_KINDS = ("linear", "tabular")


def reward_features(mdp: TabularMDP, kind: str) -> np.ndarray:
    """Features a reward is linear in: the MDP's own, or one-hot per state (tabular)."""
    check_choice(kind, "reward", REWARD_KINDS)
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


class EstimatorMixin:
    """scikit-learn habits: settings in ``__init__``, shown by ``repr``, read by ``get_params``."""

    def get_params(self) -> dict:
        """The settings given to ``__init__``."""
        parameters = inspect.signature(type(self).__init__).parameters
        return {name: getattr(self, name) for name in parameters if name != "self"}

    def __repr__(self) -> str:
        settings = ", ".join(f"{key}={value!r}" for key, value in self.get_params().items())
        return f"{type(self).__name__}({settings})"

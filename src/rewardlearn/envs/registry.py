"""A registry of environments under versioned names, in the manner of gymnasium.

A published name never changes meaning: a changed environment is registered as ``-v1``
beside ``-v0``. Environments that draw random content use a fixed default seed, so
``make("FeatureGrid-8x8-v0")`` is the same world everywhere; pass ``rng=`` for others.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from rewardlearn.envs.gridworld import feature_gridworld, lava_world
from rewardlearn.envs.mdp import TabularMDP
from rewardlearn.envs.random_mdp import random_mdp

__all__ = ["EnvSpec", "make", "register", "registered", "spec"]

_NAME_PATTERN = re.compile(r"^[A-Za-z][\w.]*(-[\w.]+)*-v\d+$")


@dataclass(frozen=True)
class EnvSpec:
    """How to build one registered environment.

    Attributes:
        id: Versioned name such as ``"FeatureGrid-8x8-v0"``.
        entry_point: Callable that builds the MDP from keyword arguments.
        kwargs: Default keyword arguments for ``entry_point``.
        description: One line shown by ``rewardlearn envs``.
    """

    id: str
    entry_point: Callable[..., TabularMDP]
    kwargs: dict[str, Any] = field(default_factory=dict)
    description: str = ""

    def make(self, **overrides) -> TabularMDP:
        """Build the environment, with ``overrides`` replacing default keyword arguments."""
        mdp = self.entry_point(**{**self.kwargs, **overrides})
        changed = ", ".join(
            f"{key}={value!r}"
            for key, value in overrides.items()
            if not _same_setting(self.kwargs.get(key, _UNSET), value)
        )
        mdp.name = f"{self.id}({changed})" if changed else self.id
        return mdp


_REGISTRY: dict[str, EnvSpec] = {}
_UNSET = object()


def _same_setting(default, value) -> bool:
    """Whether an override repeats a default (compared only for plain values)."""
    plain = (bool, int, float, str, tuple, type(None))
    return default is value or (
        isinstance(default, plain) and type(default) is type(value) and default == value
    )


def register(
    id: str,
    entry_point: Callable[..., TabularMDP],
    *,
    kwargs: dict[str, Any] | None = None,
    description: str = "",
) -> EnvSpec:
    """Register an environment under a new versioned name.

    Raises:
        ValueError: If the name is not of the form ``Name-vN`` or is already registered.
    """
    if not isinstance(id, str) or not _NAME_PATTERN.match(id):
        raise ValueError(f"id: expected a versioned name like 'MyWorld-v0', got {id!r}")
    if id in _REGISTRY:
        raise ValueError(
            f"id: {id!r} is already registered; register a new version instead of changing it"
        )
    if not callable(entry_point):
        raise TypeError(f"entry_point: expected a callable, got {type(entry_point).__name__}")
    if kwargs is not None and not isinstance(kwargs, dict):
        raise TypeError(f"kwargs: expected a dict or None, got {type(kwargs).__name__}")
    if not isinstance(description, str):
        raise TypeError(f"description: expected a str, got {type(description).__name__}")
    new = EnvSpec(id, entry_point, dict(kwargs or {}), description)
    _REGISTRY[id] = new
    return new


def spec(id: str) -> EnvSpec:
    """The :class:`EnvSpec` registered under ``id``, with close matches named if unknown."""
    if not isinstance(id, str):
        raise TypeError(f"id: expected an environment name (str), got {type(id).__name__}")
    try:
        return _REGISTRY[id]
    except KeyError:
        close = difflib.get_close_matches(id, list(_REGISTRY), n=3, cutoff=0.5)
        hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
        raise ValueError(
            f"id: unknown environment {id!r}{hint} (`rewardlearn envs` lists all)"
        ) from None


def make(id: str, **kwargs) -> TabularMDP:
    """Build a registered environment, e.g. ``make("FeatureGrid-8x8-v0", rng=3)``."""
    return spec(id).make(**kwargs)


def registered() -> list[EnvSpec]:
    """All registered specs, sorted by name."""
    return [_REGISTRY[name] for name in sorted(_REGISTRY)]


for _size, _k in ((5, 4), (8, 8), (16, 8), (32, 8), (100, 8)):
    register(
        f"FeatureGrid-{_size}x{_size}-v0",
        feature_gridworld,
        kwargs={"size": _size, "n_features": _k, "gamma": 0.95 if _size < 100 else 0.99, "rng": 0},
        description=f"{_size}x{_size} grid, {_k} one-hot colour features, planted unit weights",
    )
register(
    "FeatureGrid-8x8-Slippery-v0",
    feature_gridworld,
    kwargs={"size": 8, "n_features": 8, "slip": 0.2, "gamma": 0.95, "rng": 0},
    description="8x8 colour grid where 20% of actions are replaced by random ones",
)
register(
    "LavaWorld-v0",
    lava_world,
    description="6x8 grid: reach the goal around a lava pool (features ground, lava, goal)",
)
register(
    "RandomMDP-1000x10-v0",
    random_mdp,
    kwargs={
        "n_states": 1000,
        "n_actions": 10,
        "n_features": 8,
        "branching": 10,
        "gamma": 1.0,
        "horizon": 50,
        "rng": 0,
    },
    description="1000 states, 10 actions, 10 successors each, horizon 50, Gaussian features",
)

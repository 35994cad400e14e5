"""Environments: tabular MDPs, grid worlds, random MDPs and the registry of named worlds.

The worlds and the Driver task are gymnasium environments too, under ``rewardlearn/`` ids
(:mod:`rewardlearn.envs.gym_registry`): registered on import when gymnasium is already
loaded, else by ``import rewardlearn.envs.gym_registry`` or :func:`register_gym_envs`.
"""

import sys as _sys

from rewardlearn.envs.checks import check_mdp
from rewardlearn.envs.driver import DriverTask, driver_features, driver_states
from rewardlearn.envs.gridworld import (
    ACTION_NAMES,
    DEFAULT_LAVA_LAYOUT,
    feature_gridworld,
    grid_transitions,
    gridworld_from_layout,
    lava_world,
)
from rewardlearn.envs.mdp import TabularMDP
from rewardlearn.envs.random_mdp import random_mdp
from rewardlearn.envs.registry import EnvSpec, make, register, registered, spec

__all__ = [
    "ACTION_NAMES",
    "DEFAULT_LAVA_LAYOUT",
    "DriverEnv",
    "DriverTask",
    "EnvSpec",
    "GymQueryDomain",
    "TabularEnv",
    "TabularMDP",
    "check_mdp",
    "driver_features",
    "driver_states",
    "feature_gridworld",
    "grid_transitions",
    "gridworld_from_layout",
    "lava_world",
    "make",
    "make_tabular_env",
    "mountain_car_features",
    "random_mdp",
    "register",
    "register_gym_envs",
    "registered",
    "spec",
]


def __getattr__(name: str):
    # gymnasium is imported only when its adapters are asked for, to keep the import light.
    if name == "TabularEnv":
        from rewardlearn.envs.gym_env import TabularEnv

        return TabularEnv
    if name in ("GymQueryDomain", "mountain_car_features"):
        from rewardlearn.envs import gym_domain

        return getattr(gym_domain, name)
    if name == "DriverEnv":
        from rewardlearn.envs.driver_env import DriverEnv

        return DriverEnv
    if name in ("make_tabular_env", "register_gym_envs"):
        from rewardlearn.envs import gym_registry

        return getattr(gym_registry, name)
    raise AttributeError(f"module 'rewardlearn.envs' has no attribute {name!r}")


if "gymnasium" in _sys.modules:  # registering costs nothing more once gymnasium is loaded
    from rewardlearn.envs import gym_registry as _gym_registry  # noqa: F401 - registers

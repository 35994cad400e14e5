"""Environments: tabular MDPs, grid worlds, random MDPs and the registry of named worlds."""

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
    "mountain_car_features",
    "random_mdp",
    "register",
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
    raise AttributeError(f"module 'rewardlearn.envs' has no attribute {name!r}")

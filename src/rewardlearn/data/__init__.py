"""Trajectories, rollouts, counts along trajectories, and demonstration files."""

from rewardlearn.data.gym_rollouts import gym_rollouts
from rewardlearn.data.io import (
    SCHEMA_VERSION,
    atomic_write_text,
    load_trajectories,
    save_trajectories,
)
from rewardlearn.data.rollouts import rollouts, sample_next_states
from rewardlearn.data.trajectory import (
    Trajectory,
    check_trajectories,
    empirical_occupancy,
    feature_counts,
    trajectory_features,
    trajectory_list,
    trajectory_returns,
)

__all__ = [
    "SCHEMA_VERSION",
    "Trajectory",
    "atomic_write_text",
    "check_trajectories",
    "empirical_occupancy",
    "feature_counts",
    "gym_rollouts",
    "load_trajectories",
    "rollouts",
    "sample_next_states",
    "save_trajectories",
    "trajectory_features",
    "trajectory_list",
    "trajectory_returns",
]

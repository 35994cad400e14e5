"""Trajectories and what is counted along them."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from rewardlearn._validation import as_float_array, check_bool, check_finite, check_unit_interval
from rewardlearn.envs.mdp import TabularMDP, check_tabular_mdp
from rewardlearn.envs.shapes import reward_table

__all__ = [
    "Pairs",
    "Trajectory",
    "check_trajectories",
    "demonstration_pairs",
    "empirical_occupancy",
    "feature_counts",
    "trajectory_features",
    "trajectory_list",
    "trajectory_returns",
]


@dataclass(frozen=True, eq=False)
class Trajectory:
    """One episode as aligned arrays of the states visited and the actions taken.

    At step t the agent was in ``states[t]`` and took ``actions[t]``. For tabular MDPs
    states and actions are integer indices; for other environments they may be arrays of
    observations ``(T, ...)`` and actions ``(T, ...)``. When the episode ends in a terminal
    state, that state is the last entry (with the action taken there, which collects
    ``R(s, a)``) and ``terminated`` is True.

    Attributes:
        states: ``(T, ...)`` states visited.
        actions: ``(T, ...)`` actions taken.
        rewards: Optional ``(T,)`` rewards received.
        terminated: Whether the episode ended in a terminal state.
    """

    states: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray | None = None
    terminated: bool = False

    def __post_init__(self) -> None:
        states = _as_step_array(self.states, "states")
        actions = _as_step_array(self.actions, "actions")
        if len(states) != len(actions):
            raise ValueError(
                f"states, actions: expected one action per state, got {len(states)} states and "
                f"{len(actions)} actions"
            )
        object.__setattr__(self, "states", states)
        object.__setattr__(self, "actions", actions)
        if self.rewards is not None:
            rewards = as_float_array(self.rewards, "rewards", ndim=1)
            if len(rewards) != len(states):
                raise ValueError(
                    f"rewards: expected {len(states)} rewards (one per step), got {len(rewards)}"
                )
            object.__setattr__(self, "rewards", rewards)
        object.__setattr__(self, "terminated", check_bool(self.terminated, "terminated"))

    def __len__(self) -> int:
        return len(self.states)

    def __repr__(self) -> str:
        end = ", terminated" if self.terminated else ""
        return f"Trajectory(length={len(self)}{end})"


def _as_step_array(value, name: str) -> np.ndarray:
    """States or actions as an array with one entry per step: real numbers, finite."""
    try:
        array = np.asarray(value)
    except (TypeError, ValueError) as error:
        raise TypeError(f"{name}: expected an array with one entry per step") from error
    if array.ndim == 0:
        raise ValueError(f"{name}: expected an array with one entry per step, got a scalar")
    if array.dtype.kind not in "biuf":
        raise TypeError(f"{name}: expected integers or real numbers, got dtype {array.dtype}")
    if array.dtype.kind == "f":
        check_finite(array, name)
    return array


def trajectory_list(trajectories, name: str = "trajectories") -> list[Trajectory]:
    """``trajectories`` as a non-empty list of :class:`Trajectory` objects.

    Raises:
        TypeError: For one Trajectory, a string or anything that is not a sequence of them;
            the message names ``name`` (and the index of a wrong entry).
        ValueError: For an empty sequence.
    """
    if isinstance(trajectories, (Trajectory, str, bytes)) or not hasattr(trajectories, "__iter__"):
        raise TypeError(
            f"{name}: expected a sequence of Trajectory objects, got {type(trajectories).__name__}"
        )
    trajectories = list(trajectories)
    if len(trajectories) == 0:
        raise ValueError(f"{name}: expected at least one trajectory")
    for i, traj in enumerate(trajectories):
        if not isinstance(traj, Trajectory):
            raise TypeError(f"{name}[{i}]: expected a Trajectory, got {type(traj).__name__}")
    return trajectories


def check_trajectories(mdp: TabularMDP, trajectories: Sequence[Trajectory]) -> list[Trajectory]:
    """Check tabular trajectories against ``mdp`` and return them as a list.

    Every state and action must be an integer index (an integer dtype: floats such as 0.5
    are refused rather than truncated) inside the MDP.

    Raises:
        TypeError: If ``mdp`` is not a TabularMDP or an entry is not a Trajectory.
        ValueError: If there are no trajectories, or an index is not an integer or lies
            outside ``mdp``; the message names the trajectory.
    """
    check_tabular_mdp(mdp)
    trajectories = trajectory_list(trajectories)
    for i, traj in enumerate(trajectories):
        for name in ("states", "actions"):
            values = getattr(traj, name)
            if values.ndim != 1 or not np.issubdtype(values.dtype, np.integer):
                raise ValueError(
                    f"trajectories[{i}]: a tabular MDP needs integer {name[:-1]} indices, one per "
                    f"step, but {name} has dtype {values.dtype} and shape {values.shape}"
                )
    lengths = np.array([len(t) for t in trajectories])
    owner = np.repeat(np.arange(len(trajectories)), lengths)
    for name, bound in (("states", mdp.n_states), ("actions", mdp.n_actions)):
        values = np.concatenate([getattr(t, name) for t in trajectories])
        outside = (values < 0) | (values >= bound)
        if outside.any():
            step = int(np.argmax(outside))
            i = int(owner[step])
            raise ValueError(
                f"trajectories[{i}]: {name[:-1]} index outside [0, {bound}), found "
                f"{values[step]} at step {step - int(np.sum(lengths[:i]))}"
            )
    return trajectories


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
    demonstrations = check_trajectories(mdp, demonstrations)
    lengths = np.array([len(d) for d in demonstrations])
    if not lengths.any():
        raise ValueError("demonstrations: every demonstration is empty")
    steps = np.arange(lengths.sum()) - np.repeat(np.cumsum(lengths) - lengths, lengths)
    states = np.concatenate([d.states for d in demonstrations]).astype(np.int64)
    actions = np.concatenate([d.actions for d in demonstrations]).astype(np.int64)
    return Pairs(steps, states, actions, len(demonstrations))


def _visit_matrix(
    mdp: TabularMDP,
    trajectories: Sequence[Trajectory],
    discount: float | None,
    *,
    state_action: bool,
) -> sp.csr_array:
    """Sparse ``(n, S)`` or ``(n, S * A)`` discounted visit counts, one row per trajectory."""
    trajectories = check_trajectories(mdp, trajectories)
    gamma = mdp.gamma if discount is None else check_unit_interval(discount, "discount")
    lengths = np.array([len(t) for t in trajectories])
    states = np.concatenate([t.states for t in trajectories])
    rows = np.repeat(np.arange(len(trajectories)), lengths)
    steps = np.arange(len(states)) - np.repeat(np.cumsum(lengths) - lengths, lengths)
    weights = gamma**steps
    if state_action:
        actions = np.concatenate([t.actions for t in trajectories])
        cols, width = states * mdp.n_actions + actions, mdp.n_states * mdp.n_actions
    else:
        cols, width = states, mdp.n_states
    return sp.csr_array((weights, (rows, cols)), shape=(len(trajectories), width))


def empirical_occupancy(
    mdp: TabularMDP, trajectories: Sequence[Trajectory], *, discount: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Average discounted visit counts of demonstrations, the sample analogue of ``occupancy``.

    Returns:
        ``(S,)`` state and ``(S, A)`` state-action counts per trajectory.
    """
    visits = _visit_matrix(mdp, trajectories, discount, state_action=True)
    state_action = np.asarray(visits.sum(axis=0)).reshape(mdp.n_states, mdp.n_actions)
    state_action /= visits.shape[0]
    return state_action.sum(axis=1), state_action


def trajectory_features(
    mdp: TabularMDP, trajectories: Sequence[Trajectory], *, discount: float | None = None
) -> np.ndarray:
    """Discounted feature counts of each trajectory, ``sum_t discount**t phi(s_t[, a_t])``.

    Args:
        mdp: The MDP whose features are counted (state or state-action).
        trajectories: Tabular trajectories.
        discount: Defaults to ``mdp.gamma``.

    Returns:
        ``(n, d)``, one row per trajectory.
    """
    if check_tabular_mdp(mdp).state_action_features:
        visits = _visit_matrix(mdp, trajectories, discount, state_action=True)
        return visits @ mdp.features.reshape(mdp.n_states * mdp.n_actions, -1)
    return _visit_matrix(mdp, trajectories, discount, state_action=False) @ mdp.features


def feature_counts(
    mdp: TabularMDP, trajectories: Sequence[Trajectory], *, discount: float | None = None
) -> np.ndarray:
    """Empirical feature expectations ``mu_D``, the mean of :func:`trajectory_features` ``(d,)``.

    With the same discount and horizon this estimates
    :func:`rewardlearn.planning.feature_expectations` of the demonstrator's policy
    (Abbeel & Ng 2004, Eq. 4).
    """
    return trajectory_features(mdp, trajectories, discount=discount).mean(axis=0)


def trajectory_returns(
    mdp: TabularMDP,
    trajectories: Sequence[Trajectory],
    reward,
    *,
    discount: float | None = None,
) -> np.ndarray:
    """Discounted returns of trajectories under one or many rewards.

    Args:
        mdp: The MDP.
        trajectories: Tabular trajectories.
        reward: ``(S,)``, ``(S, A)``, ``(m, S)`` or ``(m, S, A)``.
        discount: Defaults to ``mdp.gamma``.

    Returns:
        ``(n,)`` for one reward, ``(m, n)`` for a batch.
    """
    R, batched = reward_table(check_tabular_mdp(mdp), reward)
    visits = _visit_matrix(mdp, trajectories, discount, state_action=True)
    returns = visits @ R.reshape(mdp.n_states * mdp.n_actions, -1)  # (n, m)
    return returns.T if batched else returns[:, 0]

"""Sampling trajectories from a policy, all episodes stepped together."""

from __future__ import annotations

import numpy as np

from rewardlearn._validation import as_rng, check_size
from rewardlearn.data.trajectory import Trajectory
from rewardlearn.envs.mdp import TabularMDP, check_tabular_mdp
from rewardlearn.envs.shapes import policy_to_internal, resolve_horizon, reward_table

__all__ = ["rollouts", "sample_next_states"]


def _sample_rows(probabilities: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One index per row of ``(n, k)`` probabilities, by inverting the cumulative sum."""
    cumulative = np.cumsum(probabilities, axis=1)
    u = rng.random(len(probabilities)) * cumulative[:, -1]
    return np.minimum((cumulative <= u[:, None]).sum(axis=1), probabilities.shape[1] - 1)


def _index_array(value, name: str, bound: int) -> np.ndarray:
    array = np.asarray(value)
    if not np.issubdtype(array.dtype, np.integer) or array.ndim != 1:
        raise ValueError(
            f"{name}: expected a 1-D array of integer indices, got dtype {array.dtype} and "
            f"shape {array.shape}"
        )
    if array.size and (array.min() < 0 or array.max() >= bound):
        raise ValueError(
            f"{name}: indices must lie in [0, {bound}), found {array.min()}..{array.max()}"
        )
    return array


def sample_next_states(
    mdp: TabularMDP, states: np.ndarray, actions: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """Draw ``s' ~ P(. | s, a)`` for arrays of states and actions at once.

    Searches the cumulative sum of the CSR data, so the cost is O(n log nnz).

    Args:
        mdp: The MDP.
        states: ``(n,)`` integer state indices.
        actions: ``(n,)`` integer action indices.
        rng: Seed or ``numpy.random.Generator``.

    Returns:
        ``(n,)`` next states.
    """
    check_tabular_mdp(mdp)
    states = _index_array(states, "states", mdp.n_states)
    actions = _index_array(actions, "actions", mdp.n_actions)
    if states.shape != actions.shape:
        raise ValueError(
            f"states, actions: expected one action per state, got {len(states)} states and "
            f"{len(actions)} actions"
        )
    return _sample_next_states(mdp, states, actions, as_rng(rng))


def _sample_next_states(
    mdp: TabularMDP, states: np.ndarray, actions: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    P = mdp.transitions
    cumulative = np.concatenate([[0.0], np.cumsum(P.data)])
    row = states * mdp.n_actions + actions
    start, stop = P.indptr[row], P.indptr[row + 1]
    low, high = cumulative[start], cumulative[stop]
    target = low + rng.random(len(row)) * (high - low)
    entry = np.searchsorted(cumulative, target, side="right") - 1
    return P.indices[np.clip(entry, start, stop - 1)]


def rollouts(
    mdp: TabularMDP,
    policy,
    n: int,
    horizon: int | None = None,
    rng=None,
    *,
    reward=None,
) -> list[Trajectory]:
    """Sample ``n`` episodes of a policy from the MDP's initial distribution.

    An episode stops after ``horizon`` steps or right after the step taken in a terminal
    state, whichever comes first.

    Args:
        mdp: The MDP.
        policy: ``(S, A)`` stationary or ``(H, S, A)`` time-indexed action probabilities.
        n: Number of episodes.
        horizon: Steps per episode; defaults to ``mdp.horizon``.
        rng: Seed or ``numpy.random.Generator``.
        reward: Optional ``(S,)`` or ``(S, A)`` reward to record in ``Trajectory.rewards``.

    Returns:
        ``n`` :class:`Trajectory` objects.
    """
    check_tabular_mdp(mdp)
    n = check_size(n, "n")
    H = resolve_horizon(mdp, horizon)
    if H is None:
        raise ValueError("horizon: the MDP has no horizon, so rollouts needs one")
    check_size(H, "horizon", per_unit=n)  # the episodes are recorded as (n, H) arrays
    pi, batched = policy_to_internal(mdp, policy, H)
    if batched:
        raise ValueError("policy: expected one policy (S, A) or (H, S, A), not a batch")
    pi = np.ascontiguousarray(pi[..., 0].transpose(0, 2, 1))  # (H or 1, S, A)
    if reward is not None:
        R, batched_reward = reward_table(mdp, reward)
        if batched_reward:
            raise ValueError("reward: expected one reward (S,) or (S, A), not a batch")
        R = R[..., 0]
    generator = as_rng(rng)
    states = np.empty((n, H), dtype=np.int64)
    actions = np.empty((n, H), dtype=np.int64)
    lengths = np.full(n, H)
    running = np.ones(n, dtype=bool)
    s = generator.choice(mdp.n_states, size=n, p=mdp.initial)
    for t in range(H):
        a = _sample_rows(pi[min(t, pi.shape[0] - 1)][s], generator)
        states[:, t], actions[:, t] = s, a
        ending = running & mdp.terminal[s]
        lengths[ending] = t + 1
        running &= ~ending
        if not running.any():
            break
        s = _sample_next_states(mdp, s, a, generator)
    return [
        Trajectory(
            states[i, : lengths[i]],
            actions[i, : lengths[i]],
            None if reward is None else R[states[i, : lengths[i]], actions[i, : lengths[i]]],
            terminated=bool(mdp.terminal[states[i, lengths[i] - 1]]),
        )
        for i in range(n)
    ]

"""Episodes of a policy in a gymnasium environment, as :class:`Trajectory` objects."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from rewardlearn._validation import (
    as_rng,
    check_callable,
    check_optional_positive_int,
    check_positive_int,
)
from rewardlearn.data.trajectory import Trajectory

__all__ = ["gym_rollouts"]


def gym_rollouts(
    env,
    policy: Callable[[np.ndarray], object],
    n: int,
    *,
    horizon: int | None = None,
    rng=None,
) -> list[Trajectory]:
    """Run ``n`` episodes of ``policy(observation) -> action`` in a gymnasium environment.

    Args:
        env: A ``gymnasium.Env``.
        policy: Maps one observation to one action.
        n: Number of episodes.
        horizon: Cut episodes after this many steps (besides the environment's own limits).
        rng: Seed or Generator; episode i is reset with a seed drawn from it.

    Returns:
        Trajectories whose ``states`` are the observations ``(T, ...)`` at which actions
        were taken, with ``actions`` ``(T, ...)``, ``rewards`` ``(T,)`` and ``terminated``.
    """
    if not (callable(getattr(env, "reset", None)) and callable(getattr(env, "step", None))):
        raise TypeError(f"env: expected a gymnasium environment, got {type(env).__name__}")
    check_callable(policy, "policy")
    n = check_positive_int(n, "n")
    horizon = check_optional_positive_int(horizon, "horizon")
    seeds = as_rng(rng).integers(2**31 - 1, size=n)
    episodes = []
    for seed in seeds:
        observation, _ = env.reset(seed=int(seed))
        observations, actions, rewards = [], [], []
        terminated = truncated = False
        while not (terminated or truncated):
            action = policy(observation)
            observations.append(np.asarray(observation))
            actions.append(np.asarray(action))
            observation, reward, terminated, truncated, _ = env.step(action)
            rewards.append(float(reward))
            if horizon is not None and len(actions) >= horizon:
                break
        episodes.append(
            Trajectory(np.stack(observations), np.stack(actions), rewards, terminated=terminated)
        )
    return episodes

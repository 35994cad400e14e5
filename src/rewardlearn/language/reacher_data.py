"""Trajectories of MuJoCo's Reacher-v5 for :data:`~rewardlearn.language.REACHER_LANGUAGE`.

Each episode is rolled out by its own randomly drawn controller: a Jacobian-transpose
proportional-derivative law that pulls the fingertip towards the target (read from the
observation's fingertip-target vector), with a random gain (from almost none to strong), a
random damping, a random torque scale and clip, and random action noise (white and slowly
drifting), so that the three features vary widely and not in lockstep. Episodes run in
gymnasium's synchronous vector environment, a batch of them at a time.

The features of a trajectory are those of ``REACHER_LANGUAGE``: the mean distance from the
fingertip to the target, the mean squared torque (per joint) and the mean fingertip speed,
each over the steps after every action.
"""

from __future__ import annotations

import numpy as np

from rewardlearn._validation import as_rng, check_positive_int

__all__ = ["reacher_trajectories"]

LINKS = (0.1, 0.11)
"""Lengths of the arm's two links in Reacher-v5 (the fingertip ends the second)."""
BATCH = 250
"""Episodes run at once in one vector environment."""


def _jacobian(observations: np.ndarray) -> np.ndarray:
    """``(..., 2, 2)`` d fingertip / d joint angles at the observations ``(..., 10)``."""
    c0, c1, s0, s1 = np.moveaxis(observations[..., :4], -1, 0)
    c01, s01 = c0 * c1 - s0 * s1, s0 * c1 + c0 * s1
    first, second = LINKS
    return np.stack(
        [
            np.stack([-first * s0 - second * s01, -second * s01], axis=-1),
            np.stack([first * c0 + second * c01, second * c01], axis=-1),
        ],
        axis=-2,
    )


def _controllers(rng: np.random.Generator, n: int) -> dict[str, np.ndarray]:
    """Random controller parameters of n episodes."""
    return {
        "gain": np.where(rng.random(n) < 0.15, 0.0, 10 ** rng.uniform(0.0, 2.0, n)),
        "damping": rng.uniform(0.0, 0.2, n),
        "scale": 10 ** rng.uniform(-1.0, 0.0, n),
        "clip": rng.uniform(0.1, 1.0, n),
        "noise": rng.uniform(0.0, 0.6, n) * (rng.random(n) < 0.7),
        "drift": rng.uniform(0.0, 0.9, n),
    }


def reacher_trajectories(n: int, rng=None, *, steps: int = 50) -> tuple[np.ndarray, np.ndarray]:
    """Random Reacher-v5 episodes of randomly drawn controllers (see the module).

    Args:
        n: Episodes.
        rng: Seed or generator (controller parameters, noise and the environments' resets).
        steps: Steps per episode (Reacher-v5 truncates at 50).

    Returns:
        ``(steps_inputs (n, T, 12), features (n, 3))``: each step's observation (10
        numbers) before the action and the action taken (2 torques in [-1, 1]); and the
        features mean fingertip-target distance, mean squared torque and mean fingertip
        speed (per second).

    Raises:
        ImportError: If gymnasium's MuJoCo environments are not installed.
    """
    n = check_positive_int(n, "n")
    steps = check_positive_int(steps, "steps")
    rng = as_rng(rng)
    try:
        import gymnasium
        import mujoco  # noqa: F401
    except ImportError as error:
        raise ImportError(
            'reacher_trajectories needs MuJoCo: pip install "gymnasium[mujoco]"'
        ) from error
    size = min(n, BATCH)
    envs = gymnasium.make_vec(
        "Reacher-v5", num_envs=size, vectorization_mode="sync", max_episode_steps=steps + 1
    )
    inputs, features = [], []
    try:
        for start in range(0, n, size):
            count = min(size, n - start)
            params = _controllers(rng, size)
            observation, _ = envs.reset(seed=int(rng.integers(2**31 - 1)))
            drift = np.zeros((size, 2))
            rows, distance, effort, speed = [], [], [], []
            for _ in range(steps):
                towards = -observation[:, 8:10]  # the target minus the fingertip
                jacobian = _jacobian(observation)
                torque = params["gain"][:, None] * np.einsum("nij,ni->nj", jacobian, towards)
                torque -= params["damping"][:, None] * observation[:, 6:8]
                drift = params["drift"][:, None] * drift + rng.normal(size=(size, 2)) * np.sqrt(
                    1 - params["drift"][:, None] ** 2
                )
                torque = params["scale"][:, None] * torque + params["noise"][:, None] * drift
                clip = params["clip"][:, None]
                action = np.clip(torque, -clip, clip)
                rows.append(np.concatenate([observation, action], axis=1))
                observation, *_ = envs.step(action.astype(np.float32))
                velocity = np.einsum("nij,nj->ni", _jacobian(observation), observation[:, 6:8])
                distance.append(np.linalg.norm(observation[:, 8:10], axis=1))
                effort.append(np.mean(action**2, axis=1))
                speed.append(np.linalg.norm(velocity, axis=1))
            batch = np.stack(rows, axis=1)[:count]
            inputs.append(batch)
            features.append(np.stack([np.mean(f, axis=0) for f in (distance, effort, speed)],
                                     axis=1)[:count])  # fmt: skip
    finally:
        envs.close()
    return np.concatenate(inputs).astype(np.float64), np.concatenate(features)

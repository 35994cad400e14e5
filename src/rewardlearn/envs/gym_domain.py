"""Any gymnasium environment with continuous actions as a domain of trajectory queries.

Trajectories are control sequences: ``n_segments`` actions, each held for an equal share of
the horizon. A feature function maps a trajectory's observations ``(T, o)`` and actions
``(T, a)`` to ``(d,)`` features, which are divided by their standard deviation over random
control sequences (fixed seed) so that differences between trajectories are of order one.
Pools of random trajectories can be cached on disk, since simulating them is the slow part.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from rewardlearn._validation import (
    as_float_array,
    as_rng,
    check_callable,
    check_nonnegative_int,
    check_positive_int,
)

__all__ = ["GymQueryDomain", "mountain_car_features"]


def mountain_car_features(observations: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """Features of a MountainCarContinuous trajectory, after common choices in the literature.

    Final position, highest position, mean speed ``|v|`` and mean effort ``a^2``.
    """
    position, velocity = observations[:, 0], observations[:, 1]
    return np.array(
        [position[-1], position.max(), np.abs(velocity).mean(), np.mean(actions[:, 0] ** 2)]
    )


class GymQueryDomain:
    """Trajectory queries in a gymnasium environment with a ``Box`` action space.

    Args:
        env: A gymnasium environment (reset with seeds drawn from ``rng``).
        features: ``features(observations (T, o), actions (T, a)) -> (d,)``.
        horizon: Steps per trajectory.
        n_segments: Number of held controls per trajectory.
        rng: Seed or ``numpy.random.Generator``.
    """

    def __init__(
        self,
        env,
        features: Callable[[np.ndarray, np.ndarray], np.ndarray],
        *,
        horizon: int = 200,
        n_segments: int = 5,
        rng=None,
    ) -> None:
        space = getattr(env, "action_space", None)
        if not hasattr(space, "low") or len(getattr(space, "shape", ()) or ()) != 1:
            raise ValueError("env: expected a continuous (Box) action space")
        self.env = env
        self.feature_function = check_callable(features, "features")
        self.horizon = check_positive_int(horizon, "horizon")
        self.n_segments = check_positive_int(n_segments, "n_segments")
        if self.horizon % self.n_segments:
            raise ValueError("horizon, n_segments: the horizon must split into equal segments")
        self.low, self.high = np.asarray(space.low, float), np.asarray(space.high, float)
        self.n_controls = self.n_segments * len(self.low)
        self.rng = as_rng(rng)
        probe = np.random.default_rng(0).uniform(-1.0, 1.0, size=(200, self.n_controls))
        spread = self._raw_features(probe, seed=0).std(axis=0)
        self.normalisers = np.where(spread > 0, spread, 1.0)
        self.n_features = len(self.normalisers)

    def actions(self, controls: np.ndarray) -> np.ndarray:
        """Controls in [-1, 1] ``(c,)`` to held actions ``(T, a)`` inside the action bounds."""
        unit = np.clip(controls.reshape(self.n_segments, -1), -1.0, 1.0)
        scaled = self.low + (unit + 1.0) / 2.0 * (self.high - self.low)
        return np.repeat(scaled, self.horizon // self.n_segments, axis=0)

    def _raw_features(self, controls: np.ndarray, *, seed: int) -> np.ndarray:
        rows = []
        for index, sequence in enumerate(controls):
            observation, _ = self.env.reset(seed=seed + index)
            observations, taken = [], []
            for action in self.actions(sequence):
                observations.append(observation)
                taken.append(action)
                observation, _, terminated, truncated, _ = self.env.step(action.astype(np.float32))
                if terminated or truncated:
                    break
            rows.append(self.feature_function(np.array(observations), np.array(taken)))
        return np.array(rows, dtype=np.float64)

    def features(self, controls, *, seed: int = 0) -> np.ndarray:
        """``(n, d)`` normalised features of control sequences ``(n, c)`` in [-1, 1]."""
        seed = check_nonnegative_int(seed, "seed")
        u = as_float_array(controls, "controls", ndim=2)
        if u.shape[1] != self.n_controls:
            raise ValueError(f"controls: expected {self.n_controls} per sequence, got {u.shape}")
        return self._raw_features(u, seed=seed) / self.normalisers

    def candidate_pairs(
        self, n_trajectories: int, n_pairs: int, *, cache: str | Path | None = None
    ) -> np.ndarray:
        """Features ``(n_pairs, 2, d)`` of distinct pairs of random trajectories.

        With ``cache``, the simulated trajectories are stored in (and read back from) that
        ``.npz`` file, so experiments over many seeds simulate each pool once.
        """
        n_trajectories = check_positive_int(n_trajectories, "n_trajectories")
        n_pairs = check_positive_int(n_pairs, "n_pairs")
        if cache is not None and not isinstance(cache, (str, Path)):
            raise TypeError(f"cache: expected a path or None, got {type(cache).__name__}")
        path = None if cache is None else Path(cache)
        # draw as if simulating even when cached, so the pairs drawn next do not depend on it
        controls = self.rng.uniform(-1.0, 1.0, size=(n_trajectories, self.n_controls))
        seed = int(self.rng.integers(2**31))
        if path is not None and path.exists():
            stored = np.load(path)
            features = stored["features"]
            if len(features) < n_trajectories:
                raise ValueError(
                    f"cache: {path} holds {len(features)} trajectories, fewer than asked"
                )
            features = features[:n_trajectories]
        else:
            features = self.features(controls, seed=seed)
            if path is not None:
                path.parent.mkdir(parents=True, exist_ok=True)
                np.savez(path, controls=controls, features=features)
        first, second = np.triu_indices(n_trajectories, k=1)
        if n_pairs > len(first):
            raise ValueError(f"n_pairs: at most {len(first)} distinct pairs of {n_trajectories}")
        chosen = self.rng.choice(len(first), size=n_pairs, replace=False)
        return np.stack([features[first[chosen]], features[second[chosen]]], axis=1)

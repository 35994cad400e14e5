"""Fixed-length segments of rollouts, the items a person compares (Christiano et al. 2017).

A :class:`Segments` holds n pieces of T steps each: observations ``(n, T, *obs_shape)``,
actions ``(n, T, *act_shape)``, next observations, ``dones`` ``(n, T)`` (the transition
ended its episode by termination), ``valid`` ``(n, T)`` (False for the absorbing steps that
pad a segment whose episode ended before T steps; they carry no reward) and the true
rewards ``(n, T)`` where known. Padding keeps every segment T steps long while its return
still tells how long the agent lasted: in CartPole every living step earns 1, so segments
cut only from inside episodes would all have the same true return.

Segments are saved as Parquet through pyarrow: an open, columnar format that pandas, polars
and Hugging Face ``datasets`` read directly, with no heavier dependency than pyarrow. Each
row is one segment, each array field a list column of its flattened values; the file's
metadata holds the shapes, dtypes and :data:`SCHEMA_VERSION`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rewardlearn._validation import as_rng, check_positive_int

__all__ = [
    "SCHEMA_VERSION",
    "Segments",
    "load_segments",
    "save_segments",
    "segments_from_episodes",
]

SCHEMA_VERSION = 1
"""Version of the segments' Parquet layout, kept in each file's metadata."""
_ARRAYS = ("obs", "acts", "next_obs", "dones", "valid", "true_rewards")


@dataclass(frozen=True, eq=False)
class Segments:
    """n fixed-length pieces of rollouts.

    Args:
        obs: ``(n, T, *obs_shape)`` observations.
        acts: ``(n, T, *act_shape)`` actions.
        next_obs: ``(n, T, *obs_shape)`` observations after each action.
        dones: ``(n, T)`` whether each transition terminated its episode.
        true_rewards: ``(n, T)`` the environment's rewards, or None if unknown.
        valid: ``(n, T)`` False for padding after the episode ended (None: all True).
        frames: ``(n, T, H, W, 3)`` uint8 images of the environment before each step, for a
            person to watch (:func:`collect_segments` with ``render=True``), or None. They
            are kept in memory only: :func:`save_segments` does not store them.

    Raises:
        ValueError: If the fields disagree in n or T, or next_obs and obs in shape.
    """

    obs: np.ndarray
    acts: np.ndarray
    next_obs: np.ndarray
    dones: np.ndarray
    true_rewards: np.ndarray | None = None
    valid: np.ndarray | None = None
    frames: np.ndarray | None = None

    def __post_init__(self) -> None:
        obs = np.asarray(self.obs)
        if obs.ndim < 2:
            raise ValueError(f"obs: expected shape (n, T, ...), got {obs.shape}")
        n, T = obs.shape[:2]
        fields = {
            "obs": obs,
            "acts": np.asarray(self.acts),
            "next_obs": np.asarray(self.next_obs),
            "dones": np.asarray(self.dones, dtype=bool),
            "valid": np.ones((n, T), bool) if self.valid is None else np.asarray(self.valid, bool),
        }
        if self.true_rewards is not None:
            fields["true_rewards"] = np.asarray(self.true_rewards, dtype=float)
        for name, value in fields.items():
            if value.ndim < 2 or value.shape[:2] != (n, T):
                raise ValueError(
                    f"{name}: expected {n} segments of {T} steps (shape ({n}, {T}, ...)), "
                    f"got shape {value.shape}"
                )
            if name in ("dones", "valid", "true_rewards") and value.ndim != 2:
                raise ValueError(f"{name}: expected shape ({n}, {T}), got {value.shape}")
        if self.frames is not None:
            frames = np.asarray(self.frames)
            if frames.dtype != np.uint8 or frames.ndim != 5 or frames.shape[:2] != (n, T):
                raise ValueError(
                    f"frames: expected uint8 images of shape ({n}, {T}, H, W, 3), got "
                    f"{frames.dtype} of shape {frames.shape}"
                )
            fields["frames"] = frames
        if fields["next_obs"].shape != obs.shape:
            raise ValueError(
                f"next_obs: expected the shape of obs {obs.shape}, got {fields['next_obs'].shape}"
            )
        for name, value in fields.items():
            object.__setattr__(self, name, value)

    def __len__(self) -> int:
        return self.obs.shape[0]

    @property
    def length(self) -> int:
        """Steps per segment T."""
        return self.obs.shape[1]

    def true_returns(self) -> np.ndarray:
        """``(n,)`` summed true rewards of the valid steps."""
        if self.true_rewards is None:
            raise ValueError("true_rewards: these segments have no true rewards")
        return (self.true_rewards * self.valid).sum(axis=1)

    def subset(self, indices) -> Segments:
        """The segments at ``indices`` (an integer array or slice)."""
        return Segments(
            self.obs[indices],
            self.acts[indices],
            self.next_obs[indices],
            self.dones[indices],
            None if self.true_rewards is None else self.true_rewards[indices],
            self.valid[indices],
            None if self.frames is None else self.frames[indices],
        )

    @staticmethod
    def concatenate(parts) -> Segments:
        """The segments of several :class:`Segments` of equal length and shapes, in order."""
        parts = list(parts)
        if not parts or not all(isinstance(p, Segments) for p in parts):
            raise ValueError("parts: expected a non-empty sequence of Segments")
        known = all(p.true_rewards is not None for p in parts)
        return Segments(
            *(np.concatenate([getattr(p, name) for p in parts]) for name in _ARRAYS[:4]),
            true_rewards=np.concatenate([p.true_rewards for p in parts]) if known else None,
            valid=np.concatenate([p.valid for p in parts]),
            frames=(
                np.concatenate([p.frames for p in parts])
                if all(p.frames is not None for p in parts)
                else None
            ),
        )


def _window(steps, start: int, length: int):
    """One segment's arrays from ``steps[start:start+length]``, padded by absorbing steps."""
    piece = steps[start : start + length]
    last_act, last_next = piece[-1][1], piece[-1][2]
    pad = length - len(piece)
    obs = [s[0] for s in piece] + [last_next] * pad
    acts = [s[1] for s in piece] + [last_act] * pad
    next_obs = [s[2] for s in piece] + [last_next] * pad
    dones = [s[3] for s in piece] + [True] * pad
    rewards = [s[4] for s in piece] + [0.0] * pad
    valid = [True] * len(piece) + [False] * pad
    frames = [s[5] if len(s) > 5 else None for s in piece]
    frames += [frames[-1]] * pad  # the last frame held over the padding
    return obs, acts, next_obs, dones, rewards, valid, frames


def _windows(steps: list, terminated: bool, length: int, generator):
    """Consecutive windows of one episode from a random offset, as :func:`_window` arrays."""
    n_steps = len(steps)
    offset = int(generator.integers(length)) if n_steps > length else 0
    last_start = n_steps - 1 if terminated or n_steps <= length else n_steps - length
    for start in range(min(offset, last_start), last_start + 1, length):
        yield _window(steps, start, length)


def _stack(windows: list) -> Segments:
    *arrays, frames = zip(*windows, strict=True)
    obs, acts, next_obs, dones, rewards, valid = (np.asarray(c) for c in arrays)
    rendered = frames[0][0] is not None
    return Segments(
        obs, acts, next_obs, dones, rewards, valid, np.asarray(frames) if rendered else None
    )


def segments_from_episodes(episodes, n_segments: int, length: int, *, rng=None) -> Segments | None:
    """Up to ``n_segments`` segments drawn at random from recorded episodes.

    Args:
        episodes: ``(steps, terminated)`` pairs, each step ``(obs, action, next_obs,
            terminated, true_reward)`` (what ``LearnedRewardVecEnv(record_episodes=True)``
            keeps).
        n_segments: Most segments to return.
        length: Steps per segment T.
        rng: Seed or generator of the offsets and the draw.

    Returns:
        :class:`Segments` (fewer than ``n_segments`` when the episodes hold fewer windows),
        or None when they hold none.
    """
    n_segments = check_positive_int(n_segments, "n_segments")
    length = check_positive_int(length, "length")
    generator = as_rng(rng)
    windows = [
        window
        for steps, terminated in episodes
        if steps
        for window in _windows(steps, terminated, length, generator)
    ]
    if not windows:
        return None
    chosen = generator.permutation(len(windows))[:n_segments]
    return _stack([windows[i] for i in sorted(chosen)])


def save_segments(segments: Segments, path) -> Path:
    """Write ``segments`` to the Parquet file ``path``; returns the path."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    if not isinstance(segments, Segments):
        raise TypeError(f"segments: expected Segments, got {type(segments).__name__}")
    if not isinstance(path, (str, Path)):
        raise TypeError(f"path: expected a str or Path, got {type(path).__name__}")
    n = len(segments)
    columns, meta = {}, {"schema_version": SCHEMA_VERSION, "n": n, "length": segments.length}
    for name in _ARRAYS:
        value = getattr(segments, name)
        if value is None:
            continue
        meta[name] = {"shape": list(value.shape[1:]), "dtype": value.dtype.str}
        flat = value.reshape(n, -1)
        width = flat.shape[1]
        columns[name] = pa.FixedSizeListArray.from_arrays(pa.array(flat.ravel()), width)
    table = pa.table(columns).replace_schema_metadata({"rewardlearn.segments": json.dumps(meta)})
    pq.write_table(table, path)
    return Path(path)


def load_segments(path) -> Segments:
    """The :class:`Segments` :func:`save_segments` wrote to ``path``."""
    import pyarrow.parquet as pq

    if not isinstance(path, (str, Path)):
        raise TypeError(f"path: expected a str or Path, got {type(path).__name__}")
    table = pq.read_table(path)
    raw = (table.schema.metadata or {}).get(b"rewardlearn.segments")
    if raw is None:
        raise ValueError(f"path: {path} is not a segments file (no rewardlearn.segments metadata)")
    meta = json.loads(raw)
    if meta.get("schema_version") != SCHEMA_VERSION:
        raise ValueError(
            f"path: schema version {meta.get('schema_version')!r}, expected {SCHEMA_VERSION}"
        )
    n = meta["n"]
    fields = {}
    for name in _ARRAYS:
        if name not in meta:
            fields[name] = None
            continue
        column = table.column(name).combine_chunks()
        values = column.flatten().to_numpy(zero_copy_only=False)
        fields[name] = values.astype(np.dtype(meta[name]["dtype"])).reshape(n, *meta[name]["shape"])
    return Segments(**fields)

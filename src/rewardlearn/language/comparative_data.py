"""Trajectories and the comparative sentences a simulated person says about their pairs.

Made here, never downloaded: random trajectories of a task, random pairs of them, and for
each pair the sentence of :func:`describe_differences` in a paraphrase drawn from the
training or the held-out wording of :class:`LanguageTask`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rewardlearn._validation import as_float_array, as_rng, check_positive_int
from rewardlearn.envs.driver import DriverTask, driver_features, driver_states, other_car_states
from rewardlearn.language.phrases import LanguageTask, describe_differences

__all__ = ["LanguagePairs", "driver_step_inputs", "driver_trajectories", "language_pairs"]


class LanguagePairs(NamedTuple):
    """Pairs of trajectories with one sentence each.

    Attributes:
        pairs: ``(m, 2)`` indices (A, B) into the trajectories.
        meanings: ``(m, 2)`` (feature, sign) each sentence says of B against A.
        sentences: The m sentences.
    """

    pairs: np.ndarray
    meanings: np.ndarray
    sentences: list[str]


def driver_step_inputs(states) -> np.ndarray:
    """``(n, 50, 7)`` per-step inputs of Driver trajectories ``(n, 51, 4)``.

    Each step after the start: x, y, sin and cos of the heading, speed, and the offset
    (dx, dy) to the other car at that step.
    """
    states = as_float_array(states, "states", ndim=3)
    if states.shape[2] != 4:
        raise ValueError(f"states: expected (n, T, 4) Driver states, got {states.shape}")
    x, y, theta, v = np.moveaxis(states[:, 1:], -1, 0)
    other = other_car_states()[1 : states.shape[1]]
    return np.stack(
        [x, y, np.sin(theta), np.cos(theta), v, x - other[:, 0], y - other[:, 1]], axis=-1
    )


def driver_trajectories(n: int, rng=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random Driver trajectories: ``(controls (n, 10), steps (n, 50, 7), features (n, 4))``."""
    n = check_positive_int(n, "n")
    controls = DriverTask(rng=as_rng(rng)).random_controls(n)
    states = driver_states(controls)
    return controls, driver_step_inputs(states), driver_features(states)


def language_pairs(
    features, task: LanguageTask, n_pairs: int, rng=None, *, split: str = "train", scale=None
) -> LanguagePairs:
    """Random distinct pairs of trajectories and what a simulated person says about each.

    Args:
        features: ``(n, d)`` features of the trajectories.
        task: The words (its ``n_features`` must be d).
        n_pairs: Pairs to draw (with replacement among the n(n-1) ordered pairs).
        rng: Seed or generator.
        split: ``"train"`` or ``"heldout"`` paraphrases.
        scale: ``(d,)`` typical spread of each feature, by which the describer picks the
            most different feature (default: the features' standard deviations).
    """
    features = as_float_array(features, "features", ndim=2)
    if features.shape[1] != task.n_features or len(features) < 2:
        raise ValueError(
            f"features: expected (n >= 2, {task.n_features}) for task {task.name!r}, "
            f"got {features.shape}"
        )
    n_pairs = check_positive_int(n_pairs, "n_pairs")
    rng = as_rng(rng)
    first = rng.integers(0, len(features), n_pairs)
    second = (first + rng.integers(1, len(features), n_pairs)) % len(features)
    pairs = np.stack([first, second], axis=1)
    if scale is None:
        spread = features.std(axis=0)
        scale = np.where(spread > 0, spread, 1.0)
    meanings = describe_differences(features[second] - features[first], scale)
    return LanguagePairs(pairs, meanings, task.sentences(meanings, rng, split))

"""Trajectory improvement from comparative language: move the way the sentence says.

After Yang et al. (CoRL 2024, section 4.2): given the current trajectory tau and a sentence
u saying how it should change, the next trajectory is the one of a pool whose latent
difference from tau points most the way of u,

    tau' = argmax_{tau'' in N(tau)} cos(phi(tau'') - phi(tau), z(u)),

where ``N(tau)`` is the pool, or only its ``candidates`` trajectories nearest tau in the
latent space (a smaller step, which keeps what the sentence did not mention). Iterating with
a person (here simulated) who each time names the feature whose change would gain most
reward moves towards the trajectory they want.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rewardlearn._validation import (
    as_float_array,
    as_rng,
    check_nonnegative_int,
    check_optional_positive_int,
)
from rewardlearn.language.phrases import LanguageTask, describe_differences

__all__ = ["ImprovementCurve", "improve", "improvement_curve"]


def _unit_rows(vectors: np.ndarray) -> np.ndarray:
    """Rows scaled to unit length (zero rows stay zero), without overflow for huge values."""
    peak = np.max(np.abs(vectors), axis=1, keepdims=True)
    scaled = vectors / np.where(peak > 0, peak, 1.0)
    norms = np.linalg.norm(scaled, axis=1, keepdims=True)
    return scaled / np.where(norms > 0, norms, 1.0)


def improve(latents, current: int, sentence_latent, *, candidates: int | None = None) -> int:
    """The index of the pool trajectory the sentence asks for (see the module's formula).

    Args:
        latents: ``(n, k)`` latents of the pool.
        current: Index of the current trajectory.
        sentence_latent: ``(k,)`` the sentence's latent ``z(u)``.
        candidates: Consider only this many trajectories nearest the current one (None:
            the whole pool).
    """
    latents = as_float_array(latents, "latents", ndim=2)
    z = as_float_array(sentence_latent, "sentence_latent", ndim=1)
    if z.shape != (latents.shape[1],):
        raise ValueError(f"sentence_latent: expected ({latents.shape[1]},), got {z.shape}")
    if isinstance(current, bool) or not isinstance(current, (int, np.integer)):
        raise TypeError(f"current: expected an integer index, got {current!r}")
    if not 0 <= current < len(latents) or len(latents) < 2:
        raise ValueError(f"current: expected an index into {len(latents)} (>= 2) trajectories")
    candidates = check_optional_positive_int(candidates, "candidates")
    difference = _unit_rows(latents - latents[current])  # rescaled first: no overflow
    z = _unit_rows(z[None])[0]
    offset = latents - latents[current]
    peak = np.max(np.abs(offset))
    distance = np.linalg.norm(offset / (peak if peak > 0 else 1.0), axis=1)  # its ranking
    score = difference @ z
    score[current] = -np.inf
    if candidates is not None and candidates < len(latents) - 1:
        distance[current] = np.inf
        far = np.argpartition(distance, candidates)[candidates:]
        score[far] = -np.inf
    return int(np.argmax(score))


class ImprovementCurve(NamedTuple):
    """One run of iterated improvement.

    Attributes:
        indices: ``(iterations + 1,)`` the trajectory after each iteration, the start first.
        rewards: ``(iterations + 1,)`` their true rewards.
        normalised: ``(iterations + 1,)`` rewards as a share of the way from the pool's
            worst (0) to its best (1).
        sentences: The sentence said at each iteration.
    """

    indices: np.ndarray
    rewards: np.ndarray
    normalised: np.ndarray
    sentences: list[str]


def improvement_curve(
    space, latents, features, weights, task: LanguageTask, *, start: int, iterations: int = 15,
    candidates: int | None = None, split: str = "heldout", rng=None,
) -> ImprovementCurve:  # fmt: skip
    """Iterate :func:`improve` with a simulated person whose reward is ``weights . Phi``.

    At each iteration the person compares the current trajectory with the best of the pool
    and names the feature of largest ``|w_i| |Phi*_i - Phi_i|`` in the direction of the
    best, in a paraphrase of ``split``.

    Args:
        space: A fitted :class:`LatentSpace`.
        latents: ``(n, k)`` latents of the pool.
        features: ``(n, d)`` features of the pool.
        weights: ``(d,)`` the person's true reward weights.
        task: Its words.
        start: Index of the first trajectory.
        iterations: Sentences said.
        candidates: As in :func:`improve`.
        split: The wording of the sentences.
        rng: Seed or generator for the paraphrases.
    """
    latents = as_float_array(latents, "latents", ndim=2)
    features = as_float_array(features, "features", ndim=2)
    weights = as_float_array(weights, "weights", ndim=1)
    if features.shape != (len(latents), task.n_features) or weights.shape != (task.n_features,):
        raise ValueError(
            f"features, weights: expected ({len(latents)}, {task.n_features}) and "
            f"({task.n_features},), got {features.shape} and {weights.shape}"
        )
    iterations = check_nonnegative_int(iterations, "iterations")
    rng = as_rng(rng)
    rewards = features @ weights
    best = int(np.argmax(rewards))
    indices, said = [int(start)], []
    for _ in range(iterations):
        current = indices[-1]
        if current == best:
            indices.append(current)
            continue
        gap = (features[best] - features[current]) * np.abs(weights)
        meaning = describe_differences(gap[None])
        sentence = task.sentences(meaning, rng, split)
        said.extend(sentence)
        step = improve(latents, current, space.sentence_latents(sentence)[0],
                       candidates=candidates)  # fmt: skip
        indices.append(step)
    path = np.asarray(indices)
    low, high = rewards.min(), rewards.max()
    normalised = (rewards[path] - low) / (high - low) if high > low else np.ones(len(path))
    return ImprovementCurve(path, rewards[path], normalised, said)

"""Fit a task's latent space and grounding in one call, measure alignment, load the shipped one.

:func:`fit_language_space` trains a :class:`LatentSpace` on random pairs of a task's
trajectories and the simulated person's sentences about them (training wording only), then
fits its :class:`SentenceGrounding`. :func:`alignment_accuracy` is the measure of Yang et al.
(CoRL 2024, table 1): on new pairs with sentences in wording never trained on, how often
the latent space picks the trajectory the sentence favours. :func:`driver_grounding` loads
the grounding shipped for the Driver task, made by :func:`fit_language_space` on
:func:`driver_trajectories` (see ``benchmarks/language_feedback.py --write-grounding``), so
that a web session grounds sentences without training anything.
"""

from __future__ import annotations

from importlib import resources
from typing import NamedTuple

import numpy as np

from rewardlearn._validation import as_float_array, as_rng, check_positive_int
from rewardlearn.language.comparative_data import language_pairs
from rewardlearn.language.encoders import SentenceEncoder
from rewardlearn.language.grounding import SentenceGrounding
from rewardlearn.language.phrases import DRIVER_LANGUAGE, LanguageTask

__all__ = [
    "DRIVER_GROUNDING_FILE",
    "FittedLanguage",
    "alignment_accuracy",
    "driver_grounding",
    "fit_language_space",
]

DRIVER_GROUNDING_FILE = "driver_grounding.npz"
"""The shipped Driver grounding, in the package's ``language/data`` folder."""


class FittedLanguage(NamedTuple):
    """A task's fitted latent space and grounding.

    Attributes:
        space: The :class:`LatentSpace`.
        grounding: Its :class:`SentenceGrounding`.
        latents: ``(n, k)`` latents of the training trajectories.
        scale: ``(d,)`` the training features' spreads.
    """

    space: object
    grounding: SentenceGrounding
    latents: np.ndarray
    scale: np.ndarray


def _labels(task: LanguageTask, meanings: np.ndarray) -> np.ndarray:
    return (meanings[:, 0] * 2 + (meanings[:, 1] < 0)).astype(np.int64)


def fit_language_space(
    task: LanguageTask,
    steps,
    features,
    *,
    n_pairs: int = 8000,
    epochs: int = 20,
    latent_dim: int = 16,
    encoder: SentenceEncoder | None = None,
    random_state=None,
) -> FittedLanguage:
    """Train the latent space and grounding of ``task`` on its trajectories.

    Args:
        task: The words (training wording is used; held-out wording never is).
        steps: ``(n, T, p)`` per-step inputs of the trajectories.
        features: ``(n, d)`` their features.
        n_pairs: Random pairs described by the simulated person.
        epochs: Passes of the contrastive training.
        latent_dim: k.
        encoder: The sentence encoder (a new one if None).
        random_state: Seed or generator.
    """
    from rewardlearn.language.latent import LatentSpace

    features = as_float_array(features, "features", ndim=2)
    rng = as_rng(random_state)
    spread = features.std(axis=0)
    scale = np.where(spread > 0, spread, 1.0)
    data = language_pairs(features, task, n_pairs, rng, scale=scale)
    space = LatentSpace(latent_dim=latent_dim, epochs=epochs, encoder=encoder, random_state=rng)
    space.fit(steps, data.pairs, data.sentences, _labels(task, data.meanings))
    latents = space.trajectory_latents(steps)
    changes = (features[data.pairs[:, 1]] - features[data.pairs[:, 0]]) / scale
    grounding = SentenceGrounding.from_latent_space(
        space, data.sentences, changes, feature_names=task.feature_names,
        vocabulary=task.canonical(),
    )  # fmt: skip
    return FittedLanguage(space, grounding, latents, scale)


def alignment_accuracy(
    fitted: FittedLanguage, task: LanguageTask, steps, features, *, n_pairs: int = 2000,
    split: str = "heldout", rng=None,
) -> dict[str, float]:  # fmt: skip
    """How often the latent space picks the trajectory a sentence favours, on new pairs.

    Args:
        fitted: From :func:`fit_language_space`.
        task: Its words.
        steps: ``(n, T, p)`` trajectories not trained on.
        features: ``(n, d)`` their features.
        n_pairs: Pairs to draw; each is scored in both orders.
        split: The wording of the sentences (``"heldout"``, ``"hard"`` or ``"train"``).
        rng: Seed or generator.

    Returns:
        ``{"all": accuracy, feature name: accuracy of the pairs described by it, ...}``.
    """
    n_pairs = check_positive_int(n_pairs, "n_pairs")
    data = language_pairs(features, task, n_pairs, as_rng(rng), split=split, scale=fitted.scale)
    latents = fitted.space.trajectory_latents(steps)
    forward = fitted.space.scores(latents, data.pairs, data.sentences) > 0
    backward = fitted.space.scores(latents, data.pairs[:, ::-1], data.sentences) < 0
    correct = np.concatenate([forward, backward])
    described = np.concatenate([data.meanings[:, 0], data.meanings[:, 0]])
    result = {"all": float(correct.mean())}
    for i, name in enumerate(task.feature_names):
        if np.any(described == i):
            result[name] = float(correct[described == i].mean())
    return result


def driver_grounding(encoder: SentenceEncoder | None = None) -> SentenceGrounding:
    """The grounding shipped for the Driver task (vocabulary: ``DRIVER_LANGUAGE.canonical()``)."""
    source = resources.files("rewardlearn.language").joinpath("data", DRIVER_GROUNDING_FILE)
    with resources.as_file(source) as path:
        grounding = SentenceGrounding.load(path, encoder=encoder)
    if grounding.feature_names != DRIVER_LANGUAGE.feature_names:
        raise ValueError(f"the shipped {DRIVER_GROUNDING_FILE} is not a Driver grounding")
    return grounding

"""Reward learning from comparative language against comparisons, on the same pairs.

After Yang et al. (CoRL 2024, section 5.2): a simulated person with true weights w sees m
random pairs of trajectories. Asked to compare, they answer each pair Boltzmann-rationally
(:class:`~rewardlearn.feedback.Comparison`). Asked to say how B should differ from A, they
pick a meaning among the task's 2d (feature, direction) meanings, the one whose imagined
change ``e_i s * |Phi_B - Phi_A|`` gains most reward being likeliest (the model of
:class:`~rewardlearn.feedback.LanguageComparison` with the true directions), and say it in a
paraphrase the latent space never saw in training. The learner reads the sentence through
its :class:`~rewardlearn.language.SentenceGrounding` only, never the meaning. After the
first 1, 2, ... answers of each kind, the posterior mean's alignment (cosine) with w is
recorded.
"""

from __future__ import annotations

from dataclasses import replace
from typing import NamedTuple

import numpy as np

from rewardlearn._validation import as_float_array, as_rng, check_positive
from rewardlearn.feedback import Comparison, LanguageComparison
from rewardlearn.inference import posterior
from rewardlearn.language.phrases import LanguageTask, meaning_directions
from rewardlearn.metrics import alignment
from rewardlearn.teachers import BoltzmannTeacher

__all__ = ["FeedbackCurves", "language_vs_comparisons", "simulated_sentences"]

KINDS = ("language", "comparisons", "both")


def simulated_sentences(pairs, weights, task: LanguageTask, *, beta: float = 1.0, rng=None,
                        split: str = "heldout") -> list[str]:  # fmt: skip
    """What a Boltzmann-rational person with ``weights`` says about each pair ``(m, 2, d)``."""
    pairs = as_float_array(pairs, "pairs", ndim=3)
    rng = as_rng(rng)
    truth = LanguageComparison.from_pairs(
        pairs, meaning_directions(task.meanings, task.n_features), beta=beta
    )
    answered = BoltzmannTeacher(weights, beta=beta, rng=rng).answer(truth)
    return task.sentences(task.meanings[answered.chosen], rng, split)


def _first(item, n: int):
    sentences = getattr(item, "sentences", None)
    changes = {"sentences": sentences[:n]} if sentences is not None else {}
    return replace(item, options=item.options[:n], chosen=item.chosen[:n], **changes)


class FeedbackCurves(NamedTuple):
    """Alignment of the posterior mean with the true weights after each number of answers.

    Attributes:
        budgets: ``(B,)`` numbers of answers.
        alignment: ``{kind: (seeds, B) array}`` for ``"language"``, ``"comparisons"`` and
            ``"both"`` (the first n answers of each kind together).
    """

    budgets: np.ndarray
    alignment: dict[str, np.ndarray]


def language_vs_comparisons(
    grounding, task: LanguageTask, features, *, seeds=range(5), budgets=range(1, 21),
    beta: float = 1.0, split: str = "heldout", kinds=KINDS, n_samples: int = 1000,
    burn_in: int = 300,
) -> FeedbackCurves:  # fmt: skip
    """Run the module's experiment over seeds; each seed draws new weights and pairs.

    Args:
        grounding: The learner's :class:`~rewardlearn.language.SentenceGrounding`.
        task: The words the simulated person speaks.
        features: ``(n, d)`` features of the trajectories pairs are drawn from.
        seeds: One run per seed (weights uniform on the unit sphere).
        budgets: Numbers of answers after which the posterior is sampled.
        beta: The person's rationality, also assumed by the learner.
        split: The wording the person uses.
        kinds: Which of :data:`KINDS` to run.
        n_samples: Posterior samples (4 chains).
        burn_in: Steps discarded per chain.
    """
    features = as_float_array(features, "features", ndim=2)
    beta = check_positive(beta, "beta", "rationality")
    budgets = np.asarray(list(budgets), dtype=np.int64)
    if budgets.size == 0 or budgets.min() < 1:
        raise ValueError(f"budgets: expected positive numbers of answers, got {budgets}")
    unknown = sorted(set(kinds) - set(KINDS))
    if unknown:
        raise ValueError(f"kinds: expected some of {KINDS}, got {unknown}")
    seeds = list(seeds)
    curves = {kind: np.zeros((len(seeds), len(budgets))) for kind in kinds}
    for row, seed in enumerate(seeds):
        rng = np.random.default_rng(seed)
        weights = rng.normal(size=task.n_features)
        weights /= np.linalg.norm(weights)
        first = rng.integers(0, len(features), budgets.max())
        second = (first + rng.integers(1, len(features), budgets.max())) % len(features)
        pairs = np.stack([features[first], features[second]], axis=1)
        sentences = simulated_sentences(pairs, weights, task, beta=beta, rng=rng, split=split)
        said = grounding.comparisons(pairs, sentences, beta=beta)
        compared = BoltzmannTeacher(weights, beta=beta, rng=rng).answer(
            Comparison(pairs, beta=beta)
        )
        for column, n in enumerate(budgets.tolist()):
            items = {"language": [_first(said, n)], "comparisons": [_first(compared, n)]}
            items["both"] = items["language"] + items["comparisons"]
            for kind in kinds:
                belief = posterior(items[kind], n_samples=n_samples, burn_in=burn_in, thin=1,
                                   rng=int(rng.integers(2**31)))  # fmt: skip
                curves[kind][row, column] = alignment(belief.mean(), weights)
    return FeedbackCurves(budgets, curves)

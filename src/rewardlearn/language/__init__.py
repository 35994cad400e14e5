"""Language: a packaged sentence encoder and reward models over text.

- :class:`SentenceEncoder` (``encoders``): the offline all-MiniLM-L6-v2, 384-number unit
  vectors, cached by sentence.
- :func:`make_text_task`, :func:`rank_responses` (``text_task``): a synthetic text task
  whose hidden reward is known, and Boltzmann-rational rankers.
- :class:`TextRewardModel` (``text_reward``): frozen encoder plus a trained head, fitted to
  K-wise rankings with the InstructGPT loss; best-of-n with the learned reward.
- :func:`select_to_rank` (``selection``): which K responses to ask a person to rank.
- :func:`selection_curve`, :func:`pairwise_accuracy` (``ranking_experiment``): held-out
  accuracy of the text reward model as rankings are asked, by disagreement or at random.

Comparative language feedback (Yang et al., CoRL 2024):

- :class:`LanguageTask`, :data:`DRIVER_LANGUAGE`, :data:`REACHER_LANGUAGE` (``phrases``): the
  meanings of a task's sentences, training wording and held-out paraphrases.
- :func:`driver_trajectories`, :func:`language_pairs` (``comparative_data``),
  :func:`reacher_trajectories` (``reacher_data``, needs ``gymnasium[mujoco]``): trajectories
  and what a simulated person says about their pairs.
- :class:`LatentSpace` (``latent``): trajectory and sentence encoders in one latent space,
  trained contrastively.
- :class:`SentenceGrounding` (``grounding``): a sentence's direction in feature space, and
  answers as :class:`rewardlearn.feedback.LanguageComparison`.
- :func:`fit_language_space`, :func:`alignment_accuracy`, :func:`driver_grounding`
  (``language_space``): both fitted in one call, measured, and the shipped Driver grounding.
- :func:`improve`, :func:`improvement_curve` (``improvement``): trajectory improvement.

torch and sentence-transformers (the ``language`` extra) are imported on first use:
``TextRewardModel`` and ``LatentSpace`` are loaded when first named.
"""

from rewardlearn.language.comparative_data import (
    LanguagePairs,
    driver_step_inputs,
    driver_trajectories,
    language_pairs,
)
from rewardlearn.language.encoders import EMBEDDING_DIM, MAX_CHARACTERS, SentenceEncoder
from rewardlearn.language.grounding import SentenceGrounding
from rewardlearn.language.improvement import ImprovementCurve, improve, improvement_curve
from rewardlearn.language.language_space import (
    FittedLanguage,
    alignment_accuracy,
    driver_grounding,
    fit_language_space,
)
from rewardlearn.language.phrases import (
    DRIVER_LANGUAGE,
    REACHER_LANGUAGE,
    LanguageTask,
    describe_differences,
    expand,
    meaning_directions,
)
from rewardlearn.language.ranking_experiment import (
    pairwise_accuracy,
    ranking_queries,
    ranking_texts,
    selection_curve,
    split_responses,
)
from rewardlearn.language.reacher_data import reacher_trajectories
from rewardlearn.language.selection import disagreement, select_to_rank
from rewardlearn.language.text_task import (
    ATTRIBUTES,
    TRUE_WEIGHTS,
    TextTask,
    make_text_task,
    rank_responses,
    text_attributes,
)


def __getattr__(name: str):
    if name in ("TextRewardModel", "check_rankings"):  # needs torch: import on first use
        from rewardlearn.language import text_reward

        return getattr(text_reward, name)
    if name in ("LatentSpace", "check_pairs"):
        from rewardlearn.language import latent

        return getattr(latent, name)
    raise AttributeError(f"module 'rewardlearn.language' has no attribute {name!r}")


__all__ = [
    "ATTRIBUTES",
    "DRIVER_LANGUAGE",
    "EMBEDDING_DIM",
    "MAX_CHARACTERS",
    "REACHER_LANGUAGE",
    "TRUE_WEIGHTS",
    "FittedLanguage",
    "ImprovementCurve",
    "LanguagePairs",
    "LanguageTask",
    "LatentSpace",
    "SentenceEncoder",
    "SentenceGrounding",
    "TextRewardModel",
    "TextTask",
    "alignment_accuracy",
    "check_pairs",
    "check_rankings",
    "describe_differences",
    "disagreement",
    "driver_grounding",
    "driver_step_inputs",
    "driver_trajectories",
    "expand",
    "fit_language_space",
    "improve",
    "improvement_curve",
    "language_pairs",
    "make_text_task",
    "meaning_directions",
    "pairwise_accuracy",
    "rank_responses",
    "ranking_queries",
    "ranking_texts",
    "reacher_trajectories",
    "select_to_rank",
    "selection_curve",
    "split_responses",
    "text_attributes",
]

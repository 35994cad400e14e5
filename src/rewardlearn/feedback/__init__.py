"""Every kind of human feedback as a reward-rational choice (Jeon, Milli & Dragan 2020).

Each type holds its answers and gives ``log_likelihood(W) -> (n,)`` for a batch of weight
vectors ``W`` ``(n, d)``, and ``choice_log_probabilities(W)`` over its choice set. Every
type registers itself where it is defined (:func:`feedback_types`) with its record fields,
by which it is saved and loaded, and its pool fields, by which answers are pooled;
:func:`rewardlearn.testing.check_feedback` checks that a type keeps these contracts.
"""

from rewardlearn.feedback.base import (
    Feedback,
    Field,
    as_weights,
    feedback_types,
    log_softmax_choice,
)
from rewardlearn.feedback.choices import Choice, Comparison, Ranking
from rewardlearn.feedback.demonstrations import (
    Demonstration,
    StateActionDemonstration,
    action_counts,
    boltzmann_log_likelihood,
)
from rewardlearn.feedback.grounded import (
    Correction,
    CreditAssignment,
    Critique,
    EStop,
    Improvement,
    InitialState,
    MetaChoice,
    ProxyReward,
    RewardPunish,
    SampledDemonstration,
)
from rewardlearn.feedback.io import (
    FEEDBACK_SCHEMA_VERSION,
    feedback_metadata,
    feedback_to_text,
    load_feedback,
    save_feedback,
)
from rewardlearn.feedback.language import LanguageComparison, imagined_changes
from rewardlearn.feedback.ratings import Rating, even_cutpoints, fit_cutpoints
from rewardlearn.feedback.weak_comparisons import WeakComparison

__all__ = [
    "FEEDBACK_SCHEMA_VERSION",
    "Choice",
    "Comparison",
    "Correction",
    "CreditAssignment",
    "Critique",
    "Demonstration",
    "EStop",
    "Feedback",
    "Field",
    "Improvement",
    "InitialState",
    "LanguageComparison",
    "MetaChoice",
    "ProxyReward",
    "Ranking",
    "Rating",
    "RewardPunish",
    "SampledDemonstration",
    "StateActionDemonstration",
    "WeakComparison",
    "action_counts",
    "as_weights",
    "boltzmann_log_likelihood",
    "even_cutpoints",
    "feedback_metadata",
    "feedback_to_text",
    "feedback_types",
    "fit_cutpoints",
    "imagined_changes",
    "load_feedback",
    "log_softmax_choice",
    "save_feedback",
]

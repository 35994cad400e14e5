"""Asking good questions: acquisition functions, query selection and the active loop."""

from rewardlearn.active.acquisition import (
    ACQUISITIONS,
    disagreement,
    max_entropy,
    mutual_information,
    random,
    register_acquisition,
    regret,
    thompson,
    volume_removal,
    volume_removal_rss17,
)
from rewardlearn.active.batch import BATCH_METHODS, select_batch
from rewardlearn.active.continuous import optimise_pair
from rewardlearn.active.critique_loop import CritiqueRun, critique_answer, critique_loop
from rewardlearn.active.critiques import STRATEGIES as CRITIQUE_STRATEGIES
from rewardlearn.active.critiques import (
    critique_candidates,
    critique_entropy,
    critique_information_gain,
    information_gain_query,
    select_critique_query,
)
from rewardlearn.active.language_experiment import (
    FeedbackCurves,
    language_vs_comparisons,
    simulated_sentences,
)
from rewardlearn.active.selection import ActiveLearner, acquisition_function, score, select
from rewardlearn.active.state_queries import StateRisk, active_var

__all__ = [
    "ACQUISITIONS",
    "BATCH_METHODS",
    "CRITIQUE_STRATEGIES",
    "ActiveLearner",
    "CritiqueRun",
    "FeedbackCurves",
    "StateRisk",
    "acquisition_function",
    "active_var",
    "critique_answer",
    "critique_candidates",
    "critique_entropy",
    "critique_information_gain",
    "critique_loop",
    "disagreement",
    "information_gain_query",
    "language_vs_comparisons",
    "max_entropy",
    "mutual_information",
    "optimise_pair",
    "random",
    "register_acquisition",
    "regret",
    "score",
    "select",
    "select_batch",
    "select_critique_query",
    "simulated_sentences",
    "thompson",
    "volume_removal",
    "volume_removal_rss17",
]

"""Asking good questions: acquisition functions, query selection and the active loop."""

from rewardlearn.active.acquisition import (
    ACQUISITIONS,
    disagreement,
    max_entropy,
    mutual_information,
    random,
    regret,
    thompson,
    volume_removal,
    volume_removal_rss17,
)
from rewardlearn.active.batch import BATCH_METHODS, select_batch
from rewardlearn.active.selection import ActiveLearner, score, select

__all__ = [
    "ACQUISITIONS",
    "BATCH_METHODS",
    "ActiveLearner",
    "disagreement",
    "max_entropy",
    "mutual_information",
    "random",
    "regret",
    "score",
    "select",
    "select_batch",
    "thompson",
    "volume_removal",
    "volume_removal_rss17",
]

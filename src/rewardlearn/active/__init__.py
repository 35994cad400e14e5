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
from rewardlearn.active.selection import ActiveLearner, score, select

__all__ = [
    "ACQUISITIONS",
    "ActiveLearner",
    "disagreement",
    "max_entropy",
    "mutual_information",
    "random",
    "regret",
    "score",
    "select",
    "thompson",
    "volume_removal",
    "volume_removal_rss17",
]

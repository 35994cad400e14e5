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
from rewardlearn.active.selection import ActiveLearner, acquisition_function, score, select
from rewardlearn.active.state_queries import StateRisk, active_var

__all__ = [
    "ACQUISITIONS",
    "BATCH_METHODS",
    "ActiveLearner",
    "StateRisk",
    "acquisition_function",
    "active_var",
    "disagreement",
    "max_entropy",
    "mutual_information",
    "optimise_pair",
    "random",
    "register_acquisition",
    "regret",
    "score",
    "select",
    "select_batch",
    "thompson",
    "volume_removal",
    "volume_removal_rss17",
]

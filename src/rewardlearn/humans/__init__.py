"""People in the loop: simulated teachers now, real ones through the same interface."""

from rewardlearn.humans.bpref import BPrefAnswers, BPrefTeacher
from rewardlearn.humans.interactive import DEFAULT_SETTINGS, InvalidAnswerError, SessionManager
from rewardlearn.humans.store import (
    AlreadyAnsweredError,
    OutOfOrderAnswerError,
    SessionStore,
    StoreError,
    UnknownQueryError,
    UnknownSessionError,
)
from rewardlearn.humans.teachers import BoltzmannTeacher, PerfectTeacher

__all__ = [
    "DEFAULT_SETTINGS",
    "AlreadyAnsweredError",
    "BPrefAnswers",
    "BPrefTeacher",
    "BoltzmannTeacher",
    "InvalidAnswerError",
    "OutOfOrderAnswerError",
    "PerfectTeacher",
    "SessionManager",
    "SessionStore",
    "StoreError",
    "UnknownQueryError",
    "UnknownSessionError",
]

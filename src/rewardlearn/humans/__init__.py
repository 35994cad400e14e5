"""People in the loop: sessions, their store and front ends.

:class:`SegmentTeacher` takes a person's answers to the segment comparisons of
:class:`rewardlearn.algorithms.PreferenceRL`, each stored before it is acknowledged; the
browser page it needs is :class:`rewardlearn.web.PersonTeacher`.

Sessions live in an SQLite file (:class:`SessionStore`, the default) or, for many server
processes, in PostgreSQL (:class:`PostgresSessionStore`); :func:`open_store` opens either.

The simulated teachers of :mod:`rewardlearn.teachers` answer through the same interface and
are re-exported here.
"""

from rewardlearn.humans.interactive import (
    DEFAULT_SETTINGS,
    InvalidAnswerError,
    NothingToUndoError,
    SessionManager,
)
from rewardlearn.humans.segment_teacher import SegmentTeacher, TeacherClosedError
from rewardlearn.humans.store import (
    AlreadyAnsweredError,
    OutOfOrderAnswerError,
    SessionStore,
    StoreError,
    UnknownQueryError,
    UnknownSessionError,
)
from rewardlearn.humans.store_postgres import PostgresSessionStore, open_store
from rewardlearn.teachers import BoltzmannTeacher, BPrefAnswers, BPrefTeacher, PerfectTeacher

__all__ = [
    "DEFAULT_SETTINGS",
    "AlreadyAnsweredError",
    "BPrefAnswers",
    "BPrefTeacher",
    "BoltzmannTeacher",
    "InvalidAnswerError",
    "NothingToUndoError",
    "OutOfOrderAnswerError",
    "PerfectTeacher",
    "PostgresSessionStore",
    "SegmentTeacher",
    "SessionManager",
    "SessionStore",
    "StoreError",
    "TeacherClosedError",
    "UnknownQueryError",
    "UnknownSessionError",
    "open_store",
]

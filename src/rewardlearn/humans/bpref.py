"""Former home of the B-Pref teachers, now :mod:`rewardlearn.teachers` (kept importable)."""

from rewardlearn.teachers.bpref import BPrefAnswers, BPrefTeacher

__all__ = ["BPrefAnswers", "BPrefTeacher"]

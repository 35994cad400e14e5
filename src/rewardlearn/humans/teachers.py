"""Former home of the simulated teachers, now :mod:`rewardlearn.teachers` (kept importable)."""

from rewardlearn.teachers.boltzmann import BoltzmannTeacher, PerfectTeacher

__all__ = ["BoltzmannTeacher", "PerfectTeacher"]

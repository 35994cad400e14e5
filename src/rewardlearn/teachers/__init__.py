"""Simulated people: anything with ``answer(query)`` that fills in a feedback query's answers.

Boltzmann-rational and perfect teachers answer choice-type queries with their own true
weights; the B-Pref teachers (myopic, mistaken, skipping, equal) answer segment comparisons.
They sit below :mod:`rewardlearn.active`, which asks them, and :mod:`rewardlearn.humans`,
where real people answer through the same interface.
"""

from rewardlearn.teachers.boltzmann import BoltzmannTeacher, PerfectTeacher
from rewardlearn.teachers.bpref import BPrefAnswers, BPrefTeacher
from rewardlearn.teachers.returns import ReturnsTeacher

__all__ = ["BPrefAnswers", "BPrefTeacher", "BoltzmannTeacher", "PerfectTeacher", "ReturnsTeacher"]

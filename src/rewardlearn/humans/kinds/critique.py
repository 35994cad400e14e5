"""Critiques: the person marks the steps of the robot's path that went wrong."""

from __future__ import annotations

from rewardlearn.feedback.grounded import Critique
from rewardlearn.humans.kinds.base import InvalidAnswerError, check_index, register
from rewardlearn.humans.kinds.paths import RobotPathKind
from rewardlearn.humans.kinds.sketch import numbers

__all__ = ["CritiqueKind"]


class CritiqueKind(RobotPathKind):
    """``{"bad": [steps]}``, stored sorted without repeats; every other step is good."""

    name = "critique"
    field = "bad"
    question = "Which steps went wrong?"
    help = "the numbers of the bad steps, e.g. '3 4' (nothing: all good), or s to skip"

    def normalise(self, domain, record: dict, answer) -> dict:
        """The bad steps, sorted."""
        bad, T = self.answered(answer), self.steps(record)
        if not isinstance(bad, list):
            raise InvalidAnswerError("answer.bad: expected a list of step indices")
        return {"bad": sorted({check_index(step, T, "answer.bad") for step in bad})}

    def feedback(self, settings, domain, record: dict, answer: dict):
        """Each step of the path marked good or bad."""
        path = record["trajectory"]
        good = [step not in answer["bad"] for step in range(len(path["states"]))]
        return Critique(domain.mdp, path["states"], path["actions"], good, beta=settings.beta)

    def parse(self, text: str, query: dict, domain) -> dict:
        """Step numbers, counted from 1."""
        return {"bad": [n - 1 for n in numbers(text)]}


register(CritiqueKind())

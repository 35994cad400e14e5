"""Choices: the best of K trajectories."""

from __future__ import annotations

from rewardlearn.feedback.choices import Choice
from rewardlearn.humans.kinds.base import check_index, register
from rewardlearn.humans.kinds.pooled import PoolKind
from rewardlearn.humans.kinds.sketch import numbers

__all__ = ["ChoiceKind"]


class ChoiceKind(PoolKind):
    """``{"choice": k}``, the index of the best option."""

    name = "choice"
    field = "choice"
    many_options = True
    feedback_type = Choice
    question = "Which is best?"
    help = "the number of the best option (1, 2, ...), or s to skip"

    def normalise(self, domain, record: dict, answer) -> dict:
        """The option's index."""
        K = len(record["trajectories"])
        return {"choice": check_index(self.answered(answer), K, "answer.choice")}

    def parse(self, text: str, query: dict, domain) -> dict:
        """One option number, counted from 1."""
        typed = numbers(text)
        if len(typed) != 1:
            raise self.refuse()
        return {"choice": typed[0] - 1}


register(ChoiceKind())

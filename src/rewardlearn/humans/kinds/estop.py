"""E-stops: the person stops the robot's path where it goes wrong, or lets it run."""

from __future__ import annotations

import numpy as np

from rewardlearn.feedback.grounded import EStop
from rewardlearn.humans.kinds.base import check_index, register
from rewardlearn.humans.kinds.paths import RobotPathKind
from rewardlearn.humans.kinds.sketch import numbers

__all__ = ["EStopKind"]


class EStopKind(RobotPathKind):
    """``{"stop": step or None}`` (None: it ran to the end without a stop)."""

    name = "estop"
    field = "stop"
    question = "At which step would you stop the robot?"
    help = "the step at which you would stop the robot (nothing: let it run), or s to skip"

    def normalise(self, domain, record: dict, answer) -> dict:
        """The step index, or None."""
        stop, T = self.answered(answer), self.steps(record)
        return {"stop": None if stop is None else check_index(stop, T, "answer.stop")}

    def feedback(self, settings, domain, record: dict, answer: dict):
        """A choice among the path's prefixes."""
        return EStop(np.asarray(record["step_features"]), answer["stop"], beta=settings.beta)

    def parse(self, text: str, query: dict, domain) -> dict:
        """One step number counted from 1, or nothing."""
        typed = numbers(text)
        if len(typed) > 1:
            raise self.refuse()
        return {"stop": typed[0] - 1 if typed else None}


register(EStopKind())

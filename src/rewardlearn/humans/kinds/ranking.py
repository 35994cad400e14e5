"""Rankings: K trajectories ordered best first (Plackett-Luce); a top-k prefix is fine."""

from __future__ import annotations

from rewardlearn.feedback.choices import Ranking
from rewardlearn.humans.kinds.base import InvalidAnswerError, check_index, register
from rewardlearn.humans.kinds.pooled import PoolKind
from rewardlearn.humans.kinds.sketch import numbers

__all__ = ["RankingKind"]


class RankingKind(PoolKind):
    """``{"order": [...]}``: 1 to K distinct option indices, best first."""

    name = "ranking"
    field = "order"
    many_options = True
    feedback_type = Ranking
    question = "Rank them, best first."
    help = "the option numbers from best to worst, e.g. '2 1 3', or s to skip"

    def normalise(self, domain, record: dict, answer) -> dict:
        """The order as option indices."""
        order, K = self.answered(answer), len(record["trajectories"])
        if not isinstance(order, list) or not 1 <= len(order) <= K:
            raise InvalidAnswerError(f"answer.order: expected a list of 1 to {K} option indices")
        order = [check_index(value, K, "answer.order") for value in order]
        if len(set(order)) != len(order):
            raise InvalidAnswerError("answer.order: each option may be ranked once")
        return {"order": order}

    def parse(self, text: str, query: dict, domain) -> dict:
        """Option numbers from best to worst, counted from 1."""
        return {"order": [n - 1 for n in numbers(text)]}


register(RankingKind())

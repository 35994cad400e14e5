"""Comparisons: which of two trajectories is better, or about equal (Davidson's ties)."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from rewardlearn.feedback.weak_comparisons import WeakComparison
from rewardlearn.humans.kinds.base import InvalidAnswerError, is_integer, register
from rewardlearn.humans.kinds.pooled import PoolKind

__all__ = ["ComparisonKind"]


class ComparisonKind(PoolKind):
    """``{"choice": 0 | 1 | "equal"}``, stored as 0, 1 or 2 (about equal)."""

    name = "comparison"
    field = "choice"
    feedback_type = WeakComparison
    question = "Which is better?"
    help = "a = A is better, b = B is better, e = about equal, s = skip"
    _typed: ClassVar[dict] = {"a": 0, "b": 1, "e": "equal", "=": "equal", "equal": "equal"}

    def pool_members(self, n: int, pool_seed: int, options: int) -> np.ndarray:
        """Every pair of the pool's trajectories."""
        return np.stack(np.triu_indices(n, k=1), axis=1)

    def batch(self, features: np.ndarray, chosen, beta: float, tie: float):
        """Weak comparisons with Davidson's tie propensity ``tie``."""
        return WeakComparison(features, chosen, beta=beta, tie=tie)

    def normalise(self, domain, record: dict, answer) -> dict:
        """0 (first), 1 (second) or 2 (about equal)."""
        choice = self.answered(answer)
        if choice == "equal" and isinstance(choice, str):
            return {"choice": 2}
        if not (is_integer(choice) and choice in (0, 1)):
            raise InvalidAnswerError(
                f'answer.choice: expected 0 (first), 1 (second) or "equal", got {choice!r}'
            )
        return {"choice": int(choice)}

    def parse(self, text: str, query: dict, domain) -> dict:
        """``a``, ``b`` or ``e``."""
        if text not in self._typed:
            raise self.refuse()
        return {"choice": self._typed[text]}


register(ComparisonKind())

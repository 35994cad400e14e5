"""Comparisons that may be answered "about equal" (Davidson 1970)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import ClassVar

import numpy as np

from rewardlearn.feedback.checks import check_rationality
from rewardlearn.feedback.choices import Choice, _torch
from rewardlearn.feedback.records import Field

__all__ = ["WeakComparison"]


@dataclass(frozen=True, eq=False)
class WeakComparison(Choice):
    """Comparisons that may be answered "about equal" (index 2).

    Davidson's (1970) extension of Bradley-Terry, in choice form: the third option, a tie,
    has utility ``log(nu) + beta (r_a + r_b) / 2``, so
    ``P(tie) = nu sqrt(P_a P_b)`` relative to the two strict answers.

    Args:
        options: ``(m, 2, d)`` features of both trajectories of each pair.
        chosen: ``(m,)`` 0 (first better), 1 (second better) or 2 (about equal).
        beta: Rationality.
        tie: Davidson's nu > 0; larger values make "about equal" more likely.
    """

    tie: float = 1.0
    n_options: ClassVar[int] = 2
    extra_choices: ClassVar[int] = 1
    record_fields = (*Choice.record_fields, Field("tie", optional=True))
    pool_fields = ("beta", "tie")

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "tie", check_rationality(self.tie, "tie", "tie propensity"))

    @cached_property
    def _half_margins(self) -> tuple[np.ndarray, np.ndarray, int]:
        """Half margins ``beta (Phi_first - Phi_second) / 2`` ``(m, d)`` and the answers' part.

        Returns the half margins, their signed sum over the strict answers ``(d,)`` (+ for
        the first, - for the second) and the number of ties.
        """
        chosen = self._answered()
        half = 0.5 * self.beta * (self.options[:, 0] - self.options[:, 1])
        sign = np.select([chosen == 0, chosen == 1], [1.0, -1.0], 0.0)
        return half, sign @ half, int(np.count_nonzero(chosen == 2))

    def log_likelihood(self, W):
        """``sum_answers log P(answer | w)`` from the half margins ``h`` of each pair.

        Relative to their mean the answers' utilities are ``h``, ``-h`` and ``log(nu)``, so
        ``log P = s - |h| - log(1 + y^2 + nu y)`` with ``y = exp(-|h|)`` and s that
        answer's utility: one product, one exponential and one logarithm per pair.
        """
        weights, single = self._weights(W)
        half, signed, ties = self._half_margins
        a = np.abs(weights @ half.T)
        y = np.exp(np.negative(a))
        normaliser = y + self.tie
        normaliser *= y
        normaliser += 1.0
        np.log(normaliser, out=normaliser)
        normaliser += a
        total = weights @ signed + ties * np.log(self.tie) - normaliser.sum(axis=1)
        return float(total[0]) if single else total

    def _utilities(self, W) -> tuple[np.ndarray, bool]:
        strict, single = super()._utilities(W)
        tie = np.log(self.tie) + 0.5 * (strict[..., :1] + strict[..., 1:])
        return np.concatenate([strict, tie], axis=-1), single

    def option_utilities(self, W) -> np.ndarray:
        """``(3, n, m)``: first better, second better, about equal."""
        utilities = super().option_utilities(W)
        np.add(utilities[0], utilities[1], out=utilities[2])
        utilities[2] *= 0.5
        utilities[2] += np.log(self.tie)
        return utilities

    def _torch_utilities(self, scaled):
        torch = _torch()
        tie = np.log(self.tie) + scaled.mean(dim=-1, keepdim=True)
        return torch.cat([scaled, tie], dim=-1)

"""Explicit choices among options: K-way choices, comparisons and rankings.

Every option is given by its feature counts ``Phi`` (summed along the trajectory it stands
for), so an answer set is ``options`` of shape ``(m, K, d)`` with ``chosen`` ``(m,)``.
Comparisons that may be answered "about equal" are in
:mod:`rewardlearn.feedback.weak_comparisons`.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, replace
from functools import cached_property
from typing import ClassVar

import numpy as np
from scipy.special import log_ndtr, log_softmax

from rewardlearn.feedback.base import (
    Feedback,
    _log_softmax_choice,
    _sum_log_sigmoid,
    largest_row_norm,
    weight_limit,
)
from rewardlearn.feedback.checks import (
    as_chosen,
    as_options,
    as_orders,
    check_rationality,
    check_returns,
)
from rewardlearn.feedback.records import Field

__all__ = ["Choice", "Comparison", "Ranking"]

COMPARISON_MODELS = ("bradley_terry", "thurstone")


def _torch():
    import torch

    return torch


@dataclass(frozen=True, eq=False)
class Choice(Feedback):
    """Choices among K options, each made with probability ``softmax(beta w . Phi)``.

    Args:
        options: ``(m, K, d)`` feature counts of the options of m answers (or ``(K, d)``).
        chosen: ``(m,)`` index of the option picked in each answer; None for a query not
            yet answered.
        beta: Rationality of the person answering.
    """

    options: np.ndarray
    chosen: np.ndarray | None = None
    beta: float = 1.0

    n_options: ClassVar[int | None] = None
    """Options per answer the type requires (None: any K >= 2)."""
    extra_choices: ClassVar[int] = 0
    """Answers beyond the options themselves (a tie, say)."""
    record_fields = (Field("options", "numbers"), Field("chosen"), Field("beta", optional=True))
    pool_fields = ("beta",)

    def __post_init__(self) -> None:
        options = as_options(self.options, self.n_options)
        object.__setattr__(self, "options", options)
        m, K = options.shape[:2]
        object.__setattr__(self, "chosen", as_chosen(self.chosen, m, K + self.extra_choices))
        object.__setattr__(self, "beta", check_rationality(self.beta))
        self._bound_weights()

    def _bound_weights(self) -> None:
        """Set the weight bound within which every utility and log-probability is finite.

        A utility is at most ``beta * max|w| * max ||Phi||_1``; a log-likelihood adds up
        one log-probability per answer (an order of K per ranking), each within twice the
        largest utility, so the bound leaves room for all of them.
        """
        m, K = self.options.shape[:2]
        C = K + self.extra_choices
        # margins are differences; w . Phi is formed before it is multiplied by beta
        scale = 2.0 * max(self.beta, 1.0) * largest_row_norm(self.options)
        power = 2 if getattr(self, "model", None) == "thurstone" else 1  # log_ndtr ~ -x^2 / 2
        limit = weight_limit(scale, 2.0 * max(m, 1) * C * K, power=power)
        object.__setattr__(self, "_weight_limit", limit)

    @property
    def n_features(self) -> int:
        """Feature dimension d."""
        return self.options.shape[2]

    @property
    def n_answers(self) -> int:
        """Number of answers m."""
        return self.options.shape[0]

    @property
    def n_choices(self) -> int:
        """Answers each query offers: its K options (and a tie, for a weak comparison)."""
        return self.options.shape[1] + self.extra_choices

    def _utilities(self, W) -> tuple[np.ndarray, bool]:
        weights, single = self._weights(W)
        m, K, d = self.options.shape
        flat = weights @ self.options.reshape(m * K, d).T
        return self.beta * flat.reshape(len(weights), m, K), single

    def option_utilities(self, W) -> np.ndarray:
        """``(C, n, m)`` utility of each answer, answers first (contiguous per answer).

        ``softmax`` over the first axis gives the answer probabilities of the choice
        family; scoring large pools of queries in this layout avoids reducing a short last
        axis.
        """
        weights, _ = self._weights(W)
        m, K, _ = self.options.shape
        utilities = np.empty((K + self.extra_choices, len(weights), m))
        for k in range(K):
            np.matmul(weights, self.options[:, k].T, out=utilities[k])
            utilities[k] *= self.beta
        return utilities

    def _answered(self) -> np.ndarray:
        if self.chosen is None:
            raise ValueError("chosen: this query has not been answered yet")
        return self.chosen

    def choice_log_probabilities(self, W) -> np.ndarray:
        """``(n, m, K)`` log-probability of picking each option."""
        utilities, _ = self._utilities(W)
        return log_softmax(utilities, axis=-1)

    def log_likelihood(self, W):
        """``sum_answers log P(chosen | w)`` for each row of W."""
        chosen = self._answered()
        utilities, single = self._utilities(W)
        total = _log_softmax_choice(utilities, chosen).sum(axis=1)
        return float(total[0]) if single else total

    def answer_indices(self) -> tuple[np.ndarray, np.ndarray]:
        """The option picked in each answer, each of weight 1."""
        chosen = self._answered()
        return chosen, np.ones(len(chosen))

    def pool_key(self):
        """Answered choices pool with those of equal type, fields and option shape (K, d)."""
        key = super().pool_key()
        return None if key is None or self.chosen is None else (*key, self.options.shape[1:])

    @classmethod
    def pooled(cls, items: Sequence[Choice]) -> Choice:
        """The answers of ``items`` (of one pool key) as one item."""
        options = np.concatenate([item.options for item in items])
        chosen = np.concatenate([item.chosen for item in items])
        return replace(items[0], options=options, chosen=chosen)

    def answered(self, chosen) -> Choice:
        """The same options with these answers."""
        return replace(self, chosen=chosen)

    def torch_log_likelihood(self, returns):
        """The same likelihood in torch, for rewards trained by gradient.

        Args:
            returns: ``(m, K)`` tensor of each option's return under the model being
                trained (for example a neural reward summed along each option's trajectory).

        Returns:
            A scalar tensor, differentiable with respect to ``returns``.
        """
        torch = _torch()
        check_returns(returns, self.options.shape[:2])
        utilities = self._torch_utilities(self.beta * returns)
        chosen = torch.as_tensor(self._answered())
        return torch.log_softmax(utilities, dim=-1).gather(1, chosen[:, None]).sum()

    def _torch_utilities(self, scaled):
        return scaled


@dataclass(frozen=True, eq=False)
class Comparison(Choice):
    """Pairwise comparisons: which of two trajectories is better.

    ``model="bradley_terry"``: ``P(a > b) = sigmoid(beta w . (Phi_a - Phi_b))``, the two-option
    case of :class:`Choice`. ``model="thurstone"``: the probit model
    ``P(a > b) = Phi_normal(beta w . (Phi_a - Phi_b))`` of Thurstone's case V.

    Args:
        options: ``(m, 2, d)`` features of both trajectories of each pair (or ``(2, d)``).
        chosen: ``(m,)`` 0 where the first was preferred, 1 where the second was.
        beta: Rationality.
        model: ``"bradley_terry"`` or ``"thurstone"``.
    """

    model: str = "bradley_terry"
    n_options: ClassVar[int] = 2
    record_fields = (*Choice.record_fields, Field("model", optional=True))
    pool_fields = ("beta", "model")

    def __post_init__(self) -> None:
        if not isinstance(self.model, str) or self.model not in COMPARISON_MODELS:
            raise ValueError(f"model: expected one of {COMPARISON_MODELS}, got {self.model!r}")
        super().__post_init__()

    def _margins(self, W) -> tuple[np.ndarray, bool]:
        """``beta w . (Phi_0 - Phi_1)``: ``(n, m)``."""
        weights, single = self._weights(W)
        difference = self.options[:, 0] - self.options[:, 1]
        return self.beta * weights @ difference.T, single

    def _log_link(self, x: np.ndarray) -> np.ndarray:
        """``log P(first preferred)`` from the margins, computed stably."""
        if self.model == "thurstone":
            return log_ndtr(x)
        return -np.logaddexp(0.0, -x)

    def torch_log_likelihood(self, returns):
        """The comparison likelihood in torch; ``returns`` is ``(m, 2)``."""
        torch = _torch()
        check_returns(returns, self.options.shape[:2])
        chosen = torch.as_tensor(self._answered())
        margin = self.beta * (returns[:, 0] - returns[:, 1])
        signed = torch.where(chosen == 0, margin, -margin)
        if self.model == "thurstone":
            return torch.special.log_ndtr(signed).sum()
        return torch.nn.functional.logsigmoid(signed).sum()

    def choice_log_probabilities(self, W) -> np.ndarray:
        """``(n, m, 2)`` log-probability of preferring each trajectory."""
        margins, _ = self._margins(W)
        return np.stack([self._log_link(margins), self._log_link(-margins)], axis=-1)

    @cached_property
    def _preferred_minus_other(self) -> np.ndarray:
        """``beta (Phi_preferred - Phi_other)``, ``(m, d)``.

        The margin of each answer is the dot product of its row with w.
        """
        chosen = self._answered()
        sign = np.where(chosen == 0, 1.0, -1.0)[:, None]
        return self.beta * sign * (self.options[:, 0] - self.options[:, 1])

    def log_likelihood(self, W):
        """``sum_pairs log P(preferred | w)``, one product per comparison."""
        weights, single = self._weights(W)
        difference = self._preferred_minus_other
        if self.model == "thurstone":
            total = log_ndtr(weights @ difference.T).sum(axis=1)
        else:
            total = _sum_log_sigmoid(weights, difference)
        return float(total[0]) if single else total


@dataclass(frozen=True, eq=False)
class Ranking(Choice):
    """Full or partial (top-k) rankings, as Plackett-Luce chains of choices.

    By Luce's choice axiom ``P(a > b > c) = P(a | {a, b, c}) P(b | {b, c})``: the best option
    is chosen from all, the next from the rest, and so on. A top-k ranking stops after k
    choices.

    Args:
        options: ``(m, K, d)`` features of the options of each ranking.
        chosen: ``(m, k)`` option indices from best to worst (k <= K, no repeats).
        beta: Rationality.
    """

    pool_fields = None  # rankings of different lengths k are kept apart, as they are

    def __post_init__(self) -> None:
        options = as_options(self.options)
        object.__setattr__(self, "options", options)
        object.__setattr__(self, "beta", check_rationality(self.beta))
        if self.chosen is not None:
            m, K = options.shape[:2]
            object.__setattr__(self, "chosen", as_orders(self.chosen, m, K))
        self._bound_weights()

    def _arrangement(self) -> np.ndarray:
        """``(m, K)``: each row's ranked options in order, then the unranked ones."""
        order = self._answered()
        m, K = self.options.shape[:2]
        position = np.full((m, K), K)
        np.put_along_axis(position, order, np.arange(order.shape[1])[None], axis=1)
        return np.argsort(position, axis=1, kind="stable")

    def log_likelihood_by_answer(self, W) -> np.ndarray:
        """``(n, m)``: ``sum_j log P(order_j | options not yet ranked)`` for each ranking."""
        order = self._answered()
        utilities, _ = self._utilities(W)  # (n, m, K)
        arranged = np.take_along_axis(utilities, self._arrangement()[None], axis=2)
        # log-sum-exp of everything from position j on: the options still available
        remaining = np.logaddexp.accumulate(arranged[..., ::-1], axis=-1)[..., ::-1]
        k = order.shape[1]
        return (arranged[..., :k] - remaining[..., :k]).sum(axis=2)

    def log_likelihood(self, W):
        """Summed log-probability of the rankings, ``(n,)``."""
        weights, single = self._weights(W)
        total = self.log_likelihood_by_answer(weights).sum(axis=1)
        return float(total[0]) if single else total

    def answer_indices(self) -> tuple[np.ndarray, np.ndarray]:
        """Each ranking's place among the orders of :meth:`choice_log_probabilities`."""
        order = self._answered()
        orders = itertools.permutations(range(self.options.shape[1]), order.shape[1])
        place = {o: i for i, o in enumerate(orders)}
        return np.array([place[tuple(row)] for row in order.tolist()]), np.ones(len(order))

    def torch_log_likelihood(self, returns):
        """The Plackett-Luce likelihood in torch; ``returns`` is ``(m, K)``."""
        torch = _torch()
        check_returns(returns, self.options.shape[:2])
        order = self._answered()
        arranged = (self.beta * returns).gather(1, torch.as_tensor(self._arrangement()))
        remaining = torch.logcumsumexp(arranged.flip(-1), dim=-1).flip(-1)
        k = order.shape[1]
        return (arranged[:, :k] - remaining[:, :k]).sum()

    def choice_log_probabilities(self, W) -> np.ndarray:
        """``(n, m, C)`` over all C orders of length k (exponential in K).

        An order's log-probability is ``sum_j u_(o_j) - sum_j logsumexp(u over the options
        not yet ranked at j)``; the log-sum-exp of each set of remaining options is
        computed once and shared by every order that reaches it.
        """
        K = self.options.shape[1]
        k = K if self.chosen is None else self.chosen.shape[1]
        U = self.option_utilities(W)  # (K, n, m)
        remaining_lse = {}  # bitmask of remaining options -> (n, m) log-sum-exp

        def lse(mask: int) -> np.ndarray:
            if mask not in remaining_lse:
                members = [i for i in range(K) if mask >> i & 1]
                if len(members) == 1:
                    remaining_lse[mask] = U[members[0]]
                else:
                    last = members[-1]
                    remaining_lse[mask] = np.logaddexp(lse(mask & ~(1 << last)), U[last])
            return remaining_lse[mask]

        columns = []
        for order in itertools.permutations(range(K), k):
            mask, total = (1 << K) - 1, 0.0
            for option in order:
                total = total + (U[option] - lse(mask))
                mask &= ~(1 << option)
            columns.append(total)
        return np.stack(columns, axis=-1)


def __getattr__(name: str):
    """``WeakComparison``, which lives in :mod:`rewardlearn.feedback.weak_comparisons`."""
    if name == "WeakComparison":
        from rewardlearn.feedback.weak_comparisons import WeakComparison

        return WeakComparison
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

"""Demonstrations as choices: of a whole trajectory, or of an action in each state.

- :class:`Demonstration`: the choice set is every trajectory, with
  ``P(xi) ∝ exp(beta r_w(xi))`` in its causal form (Ziebart 2010): each action is chosen by
  the soft-optimal policy of ``beta r_w``, exact on tabular MDPs through the soft backup.
- :class:`StateActionDemonstration`: each action is chosen among the actions of its state
  by ``softmax(beta Q*_w(s, .))``, the likelihood of Bayesian IRL (Ramachandran & Amir 2007).

Both are evaluated for a whole batch of weights with one batched planner call.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.special import logsumexp

from rewardlearn._validation import as_float_array
from rewardlearn.data.trajectory import Trajectory, demonstration_pairs
from rewardlearn.envs.mdp import TabularMDP
from rewardlearn.envs.shapes import effective_steps, resolve_horizon, unambiguous_batch
from rewardlearn.feedback.base import Feedback, largest_row_norm, weight_limit
from rewardlearn.feedback.checks import check_mdp, check_rationality, reward_range
from rewardlearn.feedback.records import Field
from rewardlearn.planning import soft_value_iteration, value_iteration

__all__ = ["Demonstration", "StateActionDemonstration", "action_counts", "boltzmann_log_likelihood"]


def _tabular_pairs(mdp, trajectories, name: str):
    """The trajectories as a list and their (step, state, action) pairs, all checked."""
    check_mdp(mdp)
    if isinstance(trajectories, (Trajectory, str, bytes)) or not hasattr(trajectories, "__iter__"):
        raise TypeError(
            f"{name}: expected a sequence of Trajectory, got {type(trajectories).__name__}"
        )
    trajectories = list(trajectories)
    for i, trajectory in enumerate(trajectories):
        actions = getattr(trajectory, "actions", None)
        if isinstance(actions, np.ndarray) and actions.size and actions.dtype.kind not in "iu":
            raise ValueError(
                f"{name}[{i}]: expected integer action indices, got {actions.dtype.name} actions"
            )
    return trajectories, demonstration_pairs(mdp, trajectories)


def action_counts(mdp: TabularMDP, demonstrations: Sequence[Trajectory]) -> np.ndarray:
    """How often each action was demonstrated in each state, ``(S, A)``."""
    _, pairs = _tabular_pairs(mdp, demonstrations, "demonstrations")
    S, A = mdp.n_states, mdp.n_actions
    flat = np.bincount(pairs.states * A + pairs.actions, minlength=S * A)
    return flat.reshape(S, A).astype(np.float64)


def boltzmann_log_likelihood(Q: np.ndarray, counts: np.ndarray, beta: float) -> np.ndarray:
    """``sum_{s,a} counts(s, a) log softmax(beta Q(s, .))(a)`` for a batch ``Q`` (n, S, A).

    Args:
        Q: ``(n, S, A)`` finite action values.
        counts: ``(S, A)`` non-negative finite counts of each demonstrated pair.
        beta: Rationality.

    Raises:
        TypeError: If ``Q`` or ``counts`` is not an array of numbers.
        ValueError: If the shapes do not match, an entry is not finite or a count is
            negative.
    """
    if not (isinstance(Q, np.ndarray) and Q.ndim == 3 and Q.dtype.kind == "f"):
        Q = as_float_array(Q, "Q", ndim=3)
    if not (isinstance(counts, np.ndarray) and counts.dtype.kind == "f"):
        counts = as_float_array(counts, "counts")
    if counts.shape != Q.shape[1:]:
        raise ValueError(f"counts: expected shape {Q.shape[1:]} to match Q, got {counts.shape}")
    beta = check_rationality(beta)
    if not np.all(counts >= 0):  # False for NaN as well as for negative counts
        bad = tuple(int(i) for i in np.argwhere(~(counts >= 0))[0])
        raise ValueError(
            f"counts: expected non-negative finite counts, got {counts[bad]} at index {bad}"
        )
    visited = counts.sum(axis=1) > 0
    c = counts[visited]
    with np.errstate(over="ignore", invalid="ignore"):
        # over every state, so that NaN or inf anywhere in Q leaves the total non-finite
        linear = np.einsum("nsa,sa->n", Q, counts)
        log_normaliser = logsumexp(beta * Q[:, visited, :], axis=2)  # (n, S_visited)
        total = beta * linear - log_normaliser @ c.sum(axis=1)
    if not np.all(np.isfinite(total)):  # checked on the result: Q is large, total is (n,)
        as_float_array(counts, "counts")
        as_float_array(Q, "Q")
        raise ValueError(
            "beta: beta * Q overflows the floating-point range; expected smaller values of Q "
            "or a smaller rationality"
        )
    return total


def value_weight_limit(mdp: TabularMDP, beta: float, terms: float, horizon: int | None) -> float:
    """The weight bound of a likelihood that adds up ``terms`` values of ``beta r_w`` on ``mdp``.

    Values are at most ``max |r|`` times the effective number of steps (where that is
    infinite the planners refuse the MDP themselves).
    """
    steps = effective_steps(mdp, horizon)
    # the reward w . phi is formed before it is multiplied by beta
    scale = max(beta, 1.0) * largest_row_norm(mdp.features)
    scale *= steps if np.isfinite(steps) else 1.0
    return weight_limit(scale, terms)


class _DemonstrationBase(Feedback):
    needs_mdp = True

    def __init__(
        self, mdp: TabularMDP, trajectories: Sequence[Trajectory], *, beta: float = 1.0
    ) -> None:
        self.trajectories, self.pairs = _tabular_pairs(mdp, trajectories, "trajectories")
        self.mdp = mdp
        self.beta = check_rationality(beta)
        self.n_features = mdp.n_features
        self.n_answers = len(self.trajectories)
        terms = 2 * len(self.pairs.states) + 1
        self._weight_limit = value_weight_limit(mdp, self.beta, terms, mdp.horizon)

    def _rewards(self, W) -> tuple[np.ndarray, bool]:
        weights, single = self._weights(W)
        return unambiguous_batch(self.mdp, self.beta * self.mdp.reward(weights)), single

    def _answer_weights(self) -> np.ndarray:
        return np.ones(len(self.pairs.actions))

    def answer_indices(self) -> tuple[np.ndarray, np.ndarray]:
        """The action demonstrated at each step, weighted as in :meth:`log_likelihood`."""
        return self.pairs.actions, self._answer_weights()


class Demonstration(_DemonstrationBase):
    """Trajectories chosen among all trajectories, MaxEnt-style.

    ``log P(xi | w) = sum_t gamma^t log pi_t(a_t | s_t)`` with pi the soft-optimal policy of
    ``beta r_w`` (discounted steps weighted as in :class:`rewardlearn.algorithms.MaxEntIRL`).

    Args:
        mdp: The tabular MDP the demonstrations were given in.
        trajectories: The demonstrations.
        beta: Rationality.
        horizon: Finite horizon; defaults to the MDP's (None: discounted, stationary).
    """

    record_fields = (
        Field("trajectories", "trajectories"), Field("beta", optional=True),
        Field("horizon", optional=True),
    )  # fmt: skip
    pool_fields = ("mdp", "beta", "horizon")

    def __init__(
        self,
        mdp: TabularMDP,
        trajectories: Sequence[Trajectory],
        *,
        beta: float = 1.0,
        horizon: int | None = None,
    ) -> None:
        super().__init__(mdp, trajectories, beta=beta)
        self.horizon = resolve_horizon(mdp, horizon)
        if self.horizon is not None and self.pairs.steps.max() >= self.horizon:
            raise ValueError("trajectories: a demonstration is longer than the horizon")
        terms = 2 * len(self.pairs.states) + 1
        self._weight_limit = value_weight_limit(mdp, self.beta, terms, self.horizon)

    @classmethod
    def pooled(cls, items: Sequence[Demonstration]) -> Demonstration:
        """The trajectories of ``items`` (same MDP, rationality and horizon) as one item."""
        first = items[0]
        trajectories = [t for item in items for t in item.trajectories]
        return cls(first.mdp, trajectories, beta=first.beta, horizon=first.horizon)

    def _answer_weights(self) -> np.ndarray:
        return self.mdp.gamma**self.pairs.steps

    def choice_log_probabilities(self, W) -> np.ndarray:
        """``(n, N, A)``: log-probability of every action at each demonstrated step."""
        rewards, _ = self._rewards(W)
        p = self.pairs
        if len(rewards) == 0:  # an empty batch of weights: nothing to plan
            return np.zeros((0, len(p.states), self.mdp.n_actions))
        with reward_range("W"):  # the rewards are beta w . phi
            soft = soft_value_iteration(self.mdp, rewards, horizon=self.horizon, tol=1e-10)
        log_policy = soft.Q - soft.V[..., None]
        if self.horizon is None:
            return log_policy[:, p.states, :]
        return log_policy[:, p.steps, p.states, :]

    def log_likelihood(self, W):
        """Discounted log-probability of the demonstrated actions, ``(n,)``."""
        weights, single = self._weights(W)
        log_probabilities = self.choice_log_probabilities(weights)
        taken = np.take_along_axis(log_probabilities, self.pairs.actions[None, :, None], axis=2)
        total = taken[..., 0] @ (self.mdp.gamma**self.pairs.steps)
        return float(total[0]) if single else total


class StateActionDemonstration(_DemonstrationBase):
    """Each demonstrated action chosen among its state's actions by ``softmax(beta Q*_w)``.

    Args:
        mdp: A discounted (infinite-horizon) tabular MDP.
        trajectories: The demonstrations; only their (state, action) pairs matter.
        beta: Rationality.
        tol: Value-iteration tolerance.
    """

    record_fields = (
        Field("trajectories", "trajectories"), Field("beta", optional=True),
        Field("tol", optional=True),
    )  # fmt: skip

    def __init__(
        self,
        mdp: TabularMDP,
        trajectories: Sequence[Trajectory],
        *,
        beta: float = 1.0,
        tol: float = 1e-8,
    ) -> None:
        if check_mdp(mdp).horizon is not None:
            raise ValueError("mdp: state-action demonstrations use Q* of a discounted MDP")
        super().__init__(mdp, trajectories, beta=beta)
        self.tol = check_rationality(tol, "tol", "tolerance")
        self.counts = action_counts(mdp, self.trajectories)

    def choice_log_probabilities(self, W) -> np.ndarray:
        """``(n, N, A)``: log softmax of ``beta Q*`` in each demonstrated state."""
        rewards, _ = self._rewards(W)
        if len(rewards) == 0:  # an empty batch of weights: nothing to plan
            return np.zeros((0, len(self.pairs.states), self.mdp.n_actions))
        with reward_range("W"):  # the rewards are beta w . phi
            Q = value_iteration(self.mdp, rewards, tol=self.tol).Q
        scaled = Q[:, self.pairs.states, :]  # rewards already carry beta
        return scaled - logsumexp(scaled, axis=2, keepdims=True)

    def log_likelihood(self, W):
        """Log-probability of the demonstrated actions, ``(n,)``."""
        rewards, single = self._rewards(W)
        if len(rewards) == 0:
            return np.zeros(0)
        with reward_range("W"):
            Q = value_iteration(self.mdp, rewards, tol=self.tol).Q
        total = boltzmann_log_likelihood(Q, self.counts, 1.0)
        return float(total[0]) if single else total

"""Knowing when the demonstrations are enough (Trinh, Chen & Brown).

For every posterior sample of the reward, the loss of acting on the current best guess is
the normalised EVD of the MAP reward's optimal policy under that sample. The
demonstrations are sufficient at level (alpha, delta) when a high-confidence upper bound
on the alpha-quantile of that loss, the alpha-value-at-risk, falls below epsilon. The bound
is an order statistic of the sorted losses with index
``k = ceil(N alpha + z_{1-delta} sqrt(N alpha (1 - alpha)) - 0.5)``.

Also the classical sample-complexity bounds of feature-matching apprenticeship learning,
for comparison: they ask for orders of magnitude more demonstrations.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass

import numpy as np
from scipy.special import ndtri

from rewardlearn._validation import (
    as_float_array,
    check_axis,
    check_number,
    check_positive,
    check_positive_int,
)
from rewardlearn.envs.mdp import TabularMDP, check_tabular_mdp
from rewardlearn.envs.shapes import batch_of_one, unambiguous_batch
from rewardlearn.planning import policy_evaluation, value_iteration

__all__ = [
    "SufficiencyResult",
    "abbeel_ng_bound",
    "demonstration_sufficiency",
    "normalised_evd_by_start",
    "syed_schapire_bound",
    "value_at_risk",
    "var_order_statistic",
]


def _check_level(value: float, name: str) -> float:
    number = check_number(value, name, "probability in (0, 1)")
    if not 0.0 < number < 1.0:
        raise ValueError(f"{name}: expected a probability in (0, 1), got {value!r}")
    return number


def _check_bound_settings(epsilon, delta, gamma, k) -> tuple[float, float, float, int]:
    epsilon = check_positive(epsilon, "epsilon", "accuracy")
    delta = _check_level(delta, "delta")
    gamma = check_number(gamma, "gamma", "discount in [0, 1)")
    if not 0.0 <= gamma < 1.0:
        raise ValueError(f"gamma: expected a discount in [0, 1), got {gamma!r}")
    return epsilon, delta, gamma, check_positive_int(k, "k")


def _demonstrations_needed(numerator: float, epsilon: float, gamma: float, log_term: float):
    """``ceil(numerator / (epsilon (1 - gamma))^2 log_term)``, computed in logs.

    Raises ``ValueError`` naming ``epsilon`` when the count is beyond any integer type.
    """
    log_count = np.log(numerator) - 2 * np.log(epsilon * (1 - gamma)) + np.log(log_term)
    if not log_count < 62 * np.log(2):
        raise ValueError(
            f"epsilon, gamma, k: the bound asks for about e^{log_count:.1f} demonstrations, "
            "more than any integer holds; choose a larger epsilon, a smaller gamma or fewer "
            "features k"
        )
    return int(np.ceil(np.exp(log_count)))


def var_order_statistic(n: int, alpha: float, delta: float) -> int:
    """1-based index k of the sorted loss that bounds the alpha-quantile with confidence 1 - delta.

    ``k = ceil(n alpha + z_{1-delta} sqrt(n alpha (1 - alpha)) - 0.5)``, clipped to [1, n]
    (the normal approximation to the binomial, with a continuity correction).
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n: expected at least one sample, got {n!r}")
    alpha, delta = _check_level(alpha, "alpha"), _check_level(delta, "delta")
    z = -ndtri(delta)  # z_{1-delta}, finite even where 1 - delta rounds to 1
    k = int(np.ceil(n * alpha + z * np.sqrt(n * alpha * (1.0 - alpha)) - 0.5))
    return min(max(k, 1), n)


def value_at_risk(losses, alpha: float = 0.95, delta: float = 0.05, *, axis: int = 0):
    """High-confidence upper bound on the alpha-quantile of ``losses`` along ``axis``."""
    values = as_float_array(losses, "losses")
    if values.ndim == 0:
        raise ValueError("losses: expected an array of losses, got a scalar")
    axis = check_axis(axis, values.ndim)
    if values.shape[axis] == 0:
        raise ValueError(f"losses: expected at least one sample along axis {axis}")
    values = np.sort(values, axis=axis)
    k = var_order_statistic(values.shape[axis], alpha, delta)
    return np.take(values, k - 1, axis=axis)


@contextlib.contextmanager
def _rewards_of(name: str):
    """Name ``name`` in a planner's complaint about the rewards made from it."""
    try:
        yield
    except ValueError as error:
        if not str(error).startswith("reward:"):
            raise
        raise ValueError(f"{name}: the rewards these weights give are unusable ({error})") from None


def _values(mdp: TabularMDP, samples, policy) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Optimal, judged-policy and uniform-policy values ``(n, S)`` under each sample.

    With a finite horizon these are the values at the first step.
    """
    check_tabular_mdp(mdp)
    samples = as_float_array(samples, "samples", ndim=2)
    if len(samples) == 0 or samples.shape[1] != mdp.n_features:
        raise ValueError(
            f"samples: expected (n >= 1, {mdp.n_features}) weights, got shape {samples.shape}"
        )
    rewards = unambiguous_batch(mdp, mdp.reward(samples))
    uniform = np.full((mdp.n_states, mdp.n_actions), 1 / mdp.n_actions)
    with _rewards_of("samples"):
        values = (
            value_iteration(mdp, rewards, tol=1e-10).V,
            policy_evaluation(mdp, policy, rewards),
            policy_evaluation(mdp, uniform, rewards),
        )
    return tuple(v[:, 0] for v in values) if mdp.horizon is not None else values


def _normalised_loss(best: np.ndarray, judged: np.ndarray, uniform: np.ndarray) -> np.ndarray:
    """``(best - judged) / (best - uniform)``, 0 where the uniform policy is already optimal."""
    gap = best - uniform
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.maximum(np.where(gap > 1e-12, (best - judged) / gap, 0.0), 0.0)


def normalised_evd_by_start(mdp: TabularMDP, samples, policy) -> np.ndarray:
    """NEVD of one policy under each sampled reward, from every start state.

    Args:
        mdp: The MDP.
        samples: ``(n, d)`` posterior samples of the weights.
        policy: ``(S, A)`` the policy being judged (e.g. optimal for the MAP reward).

    Returns:
        ``(n, S)``: ``(V*_i(s) - V^pi_i(s)) / (V*_i(s) - V^uniform_i(s))`` (0 where the
        uniform policy is already optimal from s).
    """
    return _normalised_loss(*_values(mdp, samples, policy))


@dataclass(frozen=True)
class SufficiencyResult:
    """Losses of acting on the MAP reward, and their value-at-risk.

    Attributes:
        losses: ``(n,)`` nEVD of the MAP policy under each posterior sample (from the MDP's
            initial distribution).
        var: The (alpha, delta) value-at-risk of ``losses``.
        state_var: ``(S,)`` the same bound when starting from each state, for asking for a
            demonstration where the robot is least sure.
        alpha: Quantile level.
        delta: Confidence level.
    """

    losses: np.ndarray
    var: float
    state_var: np.ndarray
    alpha: float
    delta: float

    def is_sufficient(self, epsilon: float) -> bool:
        """Whether the value-at-risk of the normalised EVD is below ``epsilon``."""
        return bool(self.var < check_number(epsilon, "epsilon", "loss"))

    def query_state(self) -> int:
        """The state whose value-at-risk is highest: where a new demonstration helps most."""
        return int(np.argmax(self.state_var))


def demonstration_sufficiency(
    mdp: TabularMDP, samples, map_weights, *, alpha: float = 0.95, delta: float = 0.05
) -> SufficiencyResult:
    """Value-at-risk of the normalised EVD of the MAP policy under the posterior.

    Args:
        mdp: The MDP.
        samples: ``(n, d)`` posterior samples (e.g. ``BayesianIRL().fit(...).samples_``).
        map_weights: ``(d,)`` the MAP weights, whose optimal policy is judged.
        alpha: Quantile level of the loss.
        delta: One minus the confidence of the bound.

    Returns:
        A :class:`SufficiencyResult`.
    """
    check_tabular_mdp(mdp)
    alpha, delta = _check_level(alpha, "alpha"), _check_level(delta, "delta")
    map_weights = as_float_array(map_weights, "map_weights", ndim=1)
    if map_weights.shape != (mdp.n_features,):
        raise ValueError(
            f"map_weights: expected ({mdp.n_features},) weights, got shape {map_weights.shape}"
        )
    with _rewards_of("map_weights"):
        one = batch_of_one(mdp, mdp.reward(map_weights))
        policy = value_iteration(mdp, one, tol=1e-10).policy[0]
    best, judged, uniform = _values(mdp, samples, policy)
    losses = _normalised_loss(best @ mdp.initial, judged @ mdp.initial, uniform @ mdp.initial)
    by_start = _normalised_loss(best, judged, uniform)
    return SufficiencyResult(
        losses, float(value_at_risk(losses, alpha, delta)),
        value_at_risk(by_start, alpha, delta, axis=0), alpha, delta,
    )  # fmt: skip


def abbeel_ng_bound(epsilon: float, delta: float, gamma: float, k: int) -> int:
    """Demonstrations for feature-matching to within epsilon (Abbeel & Ng 2004, Theorem 2).

    ``m >= 2 k / (epsilon (1 - gamma))^2 log(2 k / delta)`` for k features in [0, 1].
    """
    epsilon, delta, gamma, k = _check_bound_settings(epsilon, delta, gamma, k)
    return _demonstrations_needed(2.0 * k, epsilon, gamma, np.log(2.0 * k / delta))


def syed_schapire_bound(epsilon: float, delta: float, gamma: float, k: int) -> int:
    """The same guarantee for MWAL (Syed & Schapire 2007, Theorem 2).

    ``m >= 2 / (epsilon (1 - gamma))^2 log(2 k / delta)``.
    """
    epsilon, delta, gamma, k = _check_bound_settings(epsilon, delta, gamma, k)
    return _demonstrations_needed(2.0, epsilon, gamma, np.log(2.0 * k / delta))

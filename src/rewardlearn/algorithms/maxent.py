"""Maximum (causal) entropy IRL (Ziebart et al. 2008; Ziebart 2010).

The demonstrator is modelled as the soft-optimal policy ``pi_w`` of a reward linear in
features, ``R = phi . w`` (Ziebart 2010, Eq. 6.5-6.6; see
:func:`rewardlearn.planning.soft_value_iteration`). The weights maximise the discounted
causal log-likelihood of the demonstrated actions,

    L(w) = (1 / N) sum_demos sum_t gamma^t log pi_w,t(a_t | s_t)  -  (l2 / 2) |w|^2,

whose gradient is computed exactly by one backward (soft) and one forward pass. When every
demonstration runs the full horizon in deterministic dynamics the gradient reduces to the
familiar ``mu_D - mu_pi`` (empirical minus expected feature counts, Ziebart et al. 2008,
Eq. 6), so at the optimum the model matches the demonstrator's feature expectations.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from rewardlearn._validation import as_float_array, check_nonnegative
from rewardlearn.algorithms._base import (
    EstimatorMixin,
    linear_reward,
    reward_features,
)
from rewardlearn.algorithms._optimise import check_settings, maximise
from rewardlearn.data.trajectory import Pairs, Trajectory, demonstration_pairs
from rewardlearn.envs.mdp import TabularMDP, check_tabular_mdp
from rewardlearn.envs.shapes import VALUE_LIMIT, batch_of_one, check_value_range, resolve_horizon
from rewardlearn.planning import soft_value_iteration, value_iteration
from rewardlearn.planning.occupancy import signed_occupancy
from rewardlearn.planning.value_iteration import PlanningResult

__all__ = ["MaxEntIRL", "MaxEntObjective", "maxent_log_likelihood", "reward_gradient"]

DIRECT_SOLVE_STATES = 2000
"""Up to this many states the stationary adjoint occupancy is solved by sparse LU."""


class MaxEntObjective(NamedTuple):
    """The MaxEnt objective at some weights.

    Attributes:
        value: ``L(w)``, the per-demonstration discounted log-likelihood minus the prior.
        gradient: ``dL / dw`` ``(d,)``.
        soft: The soft planning result for ``R = phi . w``.
    """

    value: float
    gradient: np.ndarray
    soft: PlanningResult


def _action_features(mdp: TabularMDP, features: np.ndarray) -> np.ndarray:
    """Features as ``(S, A, d)``, repeating state features over actions."""
    if features.ndim == 3:
        return features
    return np.broadcast_to(features[:, None, :], (mdp.n_states, mdp.n_actions, features.shape[-1]))


def _adjoint_start(mdp: TabularMDP, pairs: Pairs, H: int | None) -> np.ndarray:
    """The signed start measure whose occupancy gives the model term of the gradient.

    Each demonstrated pair (s_t, a_t) removes its state at step t and adds the expected
    next state P(. | s_t, a_t) at step t + 1 (nothing after a terminal state). In the
    stationary case the steps are folded together with weights gamma^t.
    """
    S, A, gamma = mdp.n_states, mdp.n_actions, mdp.gamma
    columns = pairs.actions * S + pairs.states  # rows of the action-major backup matrix
    if H is None:
        weights = gamma**pairs.steps
        pushed = sp.csr_array(
            (gamma * weights, (np.zeros_like(columns), columns)), shape=(1, A * S)
        )
        arrivals = (pushed @ mdp.backup_matrix).toarray()[0]
        return arrivals - np.bincount(pairs.states, weights=weights, minlength=S)
    start = -np.bincount(pairs.steps * S + pairs.states, minlength=H * S).reshape(H, S)
    inside = pairs.steps + 1 < H
    pushed = sp.csr_array(
        (np.ones(inside.sum()), (pairs.steps[inside] + 1, columns[inside])), shape=(H, A * S)
    )
    return start + (pushed @ mdp.backup_matrix).toarray()


def _check_horizon(pairs: Pairs, H: int | None) -> None:
    if H is not None and pairs.steps.max() >= H:
        raise ValueError(
            f"demonstrations: a demonstration has {pairs.steps.max() + 1} steps, more than the "
            f"horizon {H}"
        )


def maxent_log_likelihood(
    mdp: TabularMDP,
    demonstrations: Sequence[Trajectory],
    weights,
    *,
    features: np.ndarray | None = None,
    horizon: int | None = None,
    l2: float = 0.0,
    V0=None,
) -> MaxEntObjective:
    """The MaxEnt IRL objective ``L(w)`` and its exact gradient.

    Args:
        mdp: The MDP.
        demonstrations: Tabular trajectories.
        weights: ``(d,)`` reward weights.
        features: ``(S, d)`` or ``(S, A, d)``; defaults to ``mdp.features``.
        horizon: Finite horizon; defaults to ``mdp.horizon`` (None: discounted, stationary).
        l2: Strength of the Gaussian prior ``-(l2 / 2) |w|^2``.
        V0: Warm start for the soft planner (infinite horizon).

    Returns:
        A :class:`MaxEntObjective`.
    """
    check_tabular_mdp(mdp)
    l2 = check_nonnegative(l2, "l2", "prior strength")
    pairs = demonstration_pairs(mdp, demonstrations)
    H = resolve_horizon(mdp, horizon)
    _check_horizon(pairs, H)
    phi = mdp.features if features is None else _check_features(mdp, features)
    w = as_float_array(weights, "weights", ndim=1)
    if w.shape[0] != phi.shape[-1]:
        raise ValueError(
            f"weights: expected {phi.shape[-1]} weights (one per feature), got {w.shape[0]}"
        )
    with np.errstate(over="ignore", invalid="ignore"):
        reward = linear_reward(phi, w)
    check_value_range(
        mdp, reward, H, beta=1.0, name="weights" if features is None else "weights, features",
        advice="use smaller weights",
    )  # fmt: skip
    if l2:
        with np.errstate(over="ignore"):
            prior = l2 * float(w @ w)
        if not prior <= VALUE_LIMIT:
            raise ValueError(
                "weights, l2: the prior term (l2 / 2) |w|^2 is beyond the floating-point range; "
                "use smaller values"
            )
    return _objective(mdp, pairs, phi, w, H, l2, V0, _adjoint_start(mdp, pairs, H))


def _check_features(mdp: TabularMDP, features) -> np.ndarray:
    phi = as_float_array(features, "features", ndim=(2, 3))
    expected = (mdp.n_states,) if phi.ndim == 2 else (mdp.n_states, mdp.n_actions)
    if phi.shape[:-1] != expected:
        raise ValueError(
            f"features: expected shape (S, d) or (S, A, d) with S = {mdp.n_states} and "
            f"A = {mdp.n_actions}, got {phi.shape}"
        )
    return phi


def reward_gradient(
    mdp: TabularMDP,
    pairs: Pairs,
    reward: np.ndarray,
    H: int | None,
    adjoint_start: np.ndarray,
    V0=None,
) -> tuple[float, np.ndarray, PlanningResult]:
    """Log-likelihood per demonstration and its gradient with respect to the reward table.

    Args:
        mdp: The MDP.
        pairs: The demonstrations, flattened.
        reward: ``(S,)`` or ``(S, A)`` reward.
        H: Finite horizon or None.
        adjoint_start: From ``_adjoint_start(mdp, pairs, H)``.
        V0: Warm start for the soft planner (infinite horizon).

    Returns:
        ``L`` (without a prior), ``dL / dR`` ``(S, A)`` (sum it over actions for a state
        reward), and the soft planning result. Any reward model ``R_theta`` then has
        ``dL / dtheta = sum_{s,a} dL/dR(s, a) dR_theta(s, a) / dtheta``.
    """
    soft = soft_value_iteration(mdp, batch_of_one(mdp, reward), horizon=H, tol=1e-11, V0=V0)
    soft = replace(soft, V=soft.V[0], Q=soft.Q[0], policy=soft.policy[0])
    index = (pairs.states, pairs.actions)
    if H is not None:
        index = (pairs.steps, *index)
    log_policy = soft.Q[index] - soft.V[index[:-1]]  # only at the demonstrated pairs
    discount = mdp.gamma**pairs.steps
    value = float(discount @ log_policy) / pairs.n_demos
    # a sparse LU is exact and fastest for small MDPs; iterate for large ones
    method = "direct" if mdp.n_states <= DIRECT_SOLVE_STATES else "iterative"
    visits = signed_occupancy(
        mdp, soft.policy, horizon=H, initial=adjoint_start, method=method
    ).state_action
    np.add.at(visits, (pairs.states, pairs.actions), discount)
    return value, visits / pairs.n_demos, soft


def _objective(
    mdp: TabularMDP,
    pairs: Pairs,
    phi: np.ndarray,
    w: np.ndarray,
    H: int | None,
    l2: float,
    V0,
    adjoint_start: np.ndarray,
) -> MaxEntObjective:
    value, by_reward, soft = reward_gradient(
        mdp, pairs, linear_reward(phi, w), H, adjoint_start, V0
    )
    gradient = np.tensordot(by_reward, _action_features(mdp, phi), axes=([0, 1], [0, 1]))
    prior = 0.5 * l2 * float(w @ w) if l2 else 0.0
    return MaxEntObjective(value - prior, gradient - l2 * w, soft)


class MaxEntIRL(EstimatorMixin):
    """Maximum causal entropy IRL with exact gradients.

    Args:
        horizon: Finite horizon; by default the MDP's (None there: discounted, stationary).
        reward: ``"linear"`` in the MDP's features, or ``"tabular"`` (one weight per state).
        l2: Gaussian prior strength on the weights (useful for tabular rewards).
        optimiser: ``"lbfgs"`` (default) or ``"adam"``.
        lr: Learning rate for ``"adam"``.
        max_iter: Optimiser iterations.
        tol: Gradient tolerance.

    Attributes:
        weights_: ``(d,)`` learned weights.
        reward_: ``(S,)`` (or ``(S, A)``) learned reward.
        soft_policy_: The soft-optimal policy of the learned reward, the model of the expert.
        policy_: The optimal (greedy) policy of the learned reward.
        log_likelihood_: ``L(weights_)``.
        n_iter_: Optimiser iterations used.
    """

    def __init__(
        self,
        *,
        horizon: int | None = None,
        reward: str = "linear",
        l2: float = 0.0,
        optimiser: str = "lbfgs",
        lr: float = 0.1,
        max_iter: int = 200,
        tol: float = 1e-6,
    ) -> None:
        self.horizon = horizon
        self.reward = reward
        self.l2 = l2
        self.optimiser = optimiser
        self.lr = lr
        self.max_iter = max_iter
        self.tol = tol

    def fit(self, mdp: TabularMDP, demonstrations: Sequence[Trajectory]) -> MaxEntIRL:
        """Learn reward weights from demonstrations; returns self."""
        check_tabular_mdp(mdp)
        l2 = check_nonnegative(self.l2, "l2", "prior strength")
        check_settings(self.optimiser, self.lr, self.max_iter, self.tol)
        pairs = demonstration_pairs(mdp, demonstrations)
        H = resolve_horizon(mdp, self.horizon)
        _check_horizon(pairs, H)
        phi = reward_features(mdp, self.reward)
        start = _adjoint_start(mdp, pairs, H)
        warm = {"V": None}

        def value_and_gradient(w):
            result = _objective(mdp, pairs, phi, w, H, l2, warm["V"], start)
            if H is None:
                warm["V"] = result.soft.V
            return result.value, result.gradient

        best = maximise(
            value_and_gradient, np.zeros(phi.shape[-1]), optimiser=self.optimiser, lr=self.lr,
            max_iter=self.max_iter, tol=self.tol,
        )  # fmt: skip
        self.weights_ = best.x
        self.reward_ = linear_reward(phi, best.x)
        final = _objective(mdp, pairs, phi, best.x, H, l2, warm["V"], start)
        self.soft_policy_ = final.soft.policy
        self.log_likelihood_ = final.value
        self.policy_ = value_iteration(mdp, batch_of_one(mdp, self.reward_), horizon=H).policy[0]
        self.n_iter_ = best.n_iter
        return self

"""State and state-action visitation of policies, and their feature expectations."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from rewardlearn._validation import (
    as_float_array,
    check_choice,
    check_distribution,
    check_tol,
    check_unit_interval,
)
from rewardlearn.envs.mdp import TabularMDP, check_tabular_mdp
from rewardlearn.planning._arrays import (
    VALUE_LIMIT,
    policy_to_internal,
    product_into,
    resolve_horizon,
    state_major_policy,
    to_public,
)
from rewardlearn.planning._linear import METHODS, policy_transitions, solve_fixed_point

__all__ = ["Occupancy", "feature_expectations", "occupancy"]


class Occupancy(NamedTuple):
    """Expected (discounted) visitation counts of a policy.

    Attributes:
        state: ``([n,] S)``: ``sum_t discount**t P(s_t = s)``.
        state_action: ``([n,] S, A)``: ``sum_t discount**t P(s_t = s, a_t = a)``.
    """

    state: np.ndarray
    state_action: np.ndarray


def occupancy(
    mdp: TabularMDP,
    policy,
    *,
    horizon: int | None = None,
    discount: float | None = None,
    tol: float = 1e-12,
    method: str = "iterative",
    initial=None,
) -> Occupancy:
    """Visitation of policies from the MDP's initial distribution.

    Infinite horizon: ``d = rho_0 + gamma P_pi^T d``, so ``d`` sums to ``1 / (1 - gamma)``
    when no terminal state is reachable (Syed et al. 2008). Finite horizon H: the forward
    pass ``D_{t+1}(s') = sum_{s,a} D_t(s) pi_t(a|s) P(s'|s, a)`` of MaxEnt IRL (Ziebart et
    al. 2008, Algorithm 1), summed over ``t < H`` with weights ``discount**t``; with
    discount 1 it sums to H. Mass that reaches a terminal state is counted there once and
    then leaves.

    Args:
        mdp: The MDP.
        policy: ``(S, A)`` or ``(n, S, A)``; for a finite horizon ``(S, A)``, ``(H, S, A)``
            or ``(n, H or 1, S, A)``.
        horizon: Finite horizon; defaults to ``mdp.horizon``.
        discount: Weight of step t is ``discount**t``; defaults to ``mdp.gamma``.
        tol: Stopping threshold of the iterative solver (infinite horizon).
        method: ``"iterative"`` or ``"direct"`` (infinite horizon).
        initial: Start measure ``(S,)`` replacing ``mdp.initial``: finite and non-negative
            (a distribution, or any mass: visitation scales with it). With a finite horizon
            it may also be ``(H, S)``: mass entering at each step t, weighted like the rest
            by ``discount**t``.

    Returns:
        An :class:`Occupancy`.
    """
    if initial is not None:
        start = as_float_array(initial, "initial", ndim=(1, 2))
        if np.any(start < 0):
            where = tuple(int(i) for i in np.argwhere(start < 0)[0])
            raise ValueError(
                f"initial: a start measure must be non-negative, found {start[where]} at {where}"
            )
        initial = start
    return signed_occupancy(
        mdp, policy, horizon=horizon, discount=discount, tol=tol, method=method, initial=initial
    )


def signed_occupancy(
    mdp: TabularMDP,
    policy,
    *,
    horizon: int | None = None,
    discount: float | None = None,
    tol: float = 1e-12,
    method: str = "iterative",
    initial=None,
) -> Occupancy:
    """:func:`occupancy` from any finite signed start measure ``initial``.

    Visitation is linear in the start measure, so a signed one is meaningful: the adjoint
    computation of MaxEnt IRL gradients starts from one. Arguments are as for
    :func:`occupancy`.
    """
    check_tabular_mdp(mdp)
    tol = check_tol(tol)
    check_choice(method, "method", METHODS)
    H = resolve_horizon(mdp, horizon)
    # one policy over a horizon (a planner's, say) is pushed forward in its own layout
    state_major = H is not None and getattr(policy, "ndim", None) in (2, 3)
    if state_major:
        pi, sums = state_major_policy(mdp, policy, H)
    else:
        pi, batched = policy_to_internal(mdp, policy, H)
    gamma = mdp.gamma if discount is None else check_unit_interval(discount, "discount")
    if H is None and gamma >= 1.0:
        raise ValueError("discount: an infinite-horizon occupancy needs a discount below 1")
    start = _start_measure(mdp, initial, H)
    steps = float(H) if H is not None else 1.0 / (1.0 - gamma)
    if not np.abs(start).sum() * steps <= VALUE_LIMIT:
        raise ValueError("initial: the start measure is too large for its visitation to be finite")
    if state_major:
        return _state_major_forward_pass(mdp, pi, sums, H, gamma, start)
    if H is not None:
        state, state_action = _forward_pass(mdp, pi, H, gamma, start)
        return Occupancy(to_public(state, batched), to_public(state_action, batched, actions=True))
    S, n = mdp.n_states, pi.shape[-1]
    M_transposed = sp.csr_array(policy_transitions(mdp, pi).T)
    rhs = np.tile(start[0], n)
    state = solve_fixed_point(
        M_transposed, rhs, gamma, tol=tol, method=method, n_blocks=n, norm="l1"
    )
    state = state.reshape(n, S).T
    state_action = state[None] * pi
    return Occupancy(to_public(state, batched), to_public(state_action, batched, actions=True))


def _start_measure(mdp: TabularMDP, initial, H: int | None) -> np.ndarray:
    """The start measure as ``(1, S)``, or ``(H, S)`` for mass entering at every step."""
    if initial is None:
        return mdp.initial[None]
    start = as_float_array(initial, "initial", ndim=(1, 2))
    if start.shape == (mdp.n_states,):
        return start[None]
    if H is not None and start.shape == (H, mdp.n_states):
        return start
    expected = f"({mdp.n_states},)" + ("" if H is None else f" or ({H}, {mdp.n_states})")
    raise ValueError(f"initial: expected shape {expected}, got {start.shape}")


def _forward_pass(
    mdp: TabularMDP, pi: np.ndarray, H: int, discount: float, start: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Summed visitation ``(S, n)`` and ``(A, S, n)`` over H steps of ``pi`` (H or 1, A, S, n).

    ``start`` ``(1 or H, S)`` is the mass entering at each step.
    """
    S, A, n = mdp.n_states, mdp.n_actions, pi.shape[-1]
    D = np.repeat(start[0][:, None], n, axis=1)
    state_action, joint = np.zeros((A, S, n)), np.empty((A, S, n))
    views = (D, state_action, joint, pi, start[:, :, None])
    if n == 1:  # the same arithmetic on 2-D views, which numpy broadcasts faster
        views = tuple(a[..., 0] for a in views)
    D_, total, joint_, pi_, start_ = views

    def mix(t: int) -> None:
        np.multiply(D_, pi_[min(t, len(pi) - 1)], out=joint_)

    _push_forward(mdp.forward_matrix, D_, joint_, total, mix, H, discount, start_)
    return state_action.sum(axis=0), state_action


def _state_major_forward_pass(
    mdp: TabularMDP, pi: np.ndarray, sums: np.ndarray, H: int, discount: float, start
) -> Occupancy:
    """:func:`_forward_pass` of one policy ``(H or 1, S, A)`` with action totals ``sums``.

    Each step's mass is divided by the totals before it meets the policy, which normalises
    the policy without a copy of it; the visitation is built in the public ``(S, A)``
    layout and pushed forward by ``mdp.state_major_forward_matrix``.
    """
    S, A = mdp.n_states, mdp.n_actions
    D, scaled_mass = start[0].copy(), np.empty(S)
    state_action, joint = np.zeros((S, A)), np.empty((S, A))

    def mix(t: int) -> None:
        k = min(t, len(pi) - 1)
        np.divide(D, sums[k], out=scaled_mass)
        np.multiply(scaled_mass[:, None], pi[k], out=joint)

    _push_forward(mdp.state_major_forward_matrix, D, joint, state_action, mix, H, discount, start)
    return Occupancy(state_action @ np.ones(A), state_action)


def _push_forward(forward, D, joint, total, mix, H: int, discount: float, entering) -> None:
    """Add ``discount**t * joint_t`` to ``total`` for t < H, in place.

    ``mix(t)`` writes the state-action mass ``joint`` of step t from the state mass ``D``;
    ``D`` then becomes ``forward @ joint`` plus the mass ``entering[t + 1]`` (when given
    for every step).
    """
    flat = joint.reshape(forward.shape[1], *D.shape[1:])
    scaled = np.empty_like(joint) if discount != 1.0 else None
    weight = 1.0
    for t in range(H):
        mix(t)
        if weight == 1.0:  # weight * joint is joint itself
            total += joint
        else:
            np.multiply(joint, weight, out=scaled)
            total += scaled
        if t + 1 < H:
            product_into(forward, flat, D)
            if len(entering) > 1:
                D += entering[t + 1]
        weight *= discount


def feature_expectations(
    mdp: TabularMDP,
    policy,
    *,
    horizon: int | None = None,
    discount: float | None = None,
    initial=None,
) -> np.ndarray:
    """Expected discounted feature counts ``mu(pi) = E[sum_t discount**t phi(s_t[, a_t])]``.

    Abbeel & Ng (2004), Eq. 3; uses state features ``(S, d)`` or state-action features
    ``(S, A, d)``, whichever the MDP has.

    Args:
        mdp: The MDP.
        policy: A policy as for :func:`occupancy`, or an :class:`Occupancy` already computed.
        horizon: Finite horizon; defaults to ``mdp.horizon``.
        discount: Defaults to ``mdp.gamma``.
        initial: Start distribution replacing ``mdp.initial``: ``(S,)``, or ``(H, S)`` for
            mass entering at each step (see :func:`occupancy`); non-negative, summing to 1
            in all. Unlike :func:`occupancy`, signed measures are refused: feature
            expectations are those of a policy started somewhere.

    Returns:
        ``(d,)``, or ``(n, d)`` for a batch of policies.
    """
    check_tabular_mdp(mdp)
    if isinstance(policy, Occupancy):
        occ = Occupancy(
            as_float_array(policy.state, "policy.state"),
            as_float_array(policy.state_action, "policy.state_action"),
        )
        if occ.state_action.ndim not in (2, 3) or occ.state_action.shape[-2:] != (
            mdp.n_states,
            mdp.n_actions,
        ):
            raise ValueError(
                f"policy: an Occupancy for this MDP needs state_action of shape ([n,] "
                f"{mdp.n_states}, {mdp.n_actions}), got {occ.state_action.shape}"
            )
        if occ.state.shape != occ.state_action.shape[:-1]:
            raise ValueError(
                f"policy: Occupancy.state has shape {occ.state.shape}, expected "
                f"{occ.state_action.shape[:-1]} to match state_action"
            )
    else:
        if initial is not None:
            _check_start_distribution(initial)
        occ = occupancy(mdp, policy, horizon=horizon, discount=discount, initial=initial)
    if mdp.state_action_features:
        return np.tensordot(occ.state_action, mdp.features, axes=([-2, -1], [0, 1]))
    return occ.state @ mdp.features


def _check_start_distribution(initial) -> None:
    """Refuse a start ``(S,)`` or ``(H, S)`` that is not a probability distribution in all."""
    start = as_float_array(initial, "initial", ndim=(1, 2))
    check_distribution(start.ravel(), "initial")

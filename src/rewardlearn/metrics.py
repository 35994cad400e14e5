"""How good is a learned reward or policy, measured against the true reward.

All functions accept a batch of policies ``(n, S, A)`` and return one number per policy.
With a finite horizon H, policies follow the planners' convention: ``(S, A)`` stationary,
``(H, S, A)`` time-indexed, ``(n, H, S, A)`` a batch and ``(n, 1, S, A)`` a batch of
stationary policies. The true reward may be a single ``(S,)`` / ``(S, A)`` reward or a
batch of n rewards, one per policy.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rewardlearn._validation import as_float_array, check_choice, check_nonnegative
from rewardlearn.data.trajectory import Trajectory, trajectory_returns
from rewardlearn.envs.mdp import TabularMDP, check_tabular_mdp
from rewardlearn.envs.shapes import (
    policy_to_internal,
    resolve_horizon,
    reward_table,
    to_public,
)
from rewardlearn.planning.evaluation import batch_size, policy_evaluation
from rewardlearn.planning.value_iteration import default_tie_tol, value_iteration

__all__ = [
    "alignment",
    "evd",
    "expected_return",
    "fraction_wrong_actions",
    "nevd",
    "optimal_actions",
    "policy_loss",
    "return_correlation",
]

_TOL = 1e-10


def _initial_values(V: np.ndarray, horizon: int | None) -> np.ndarray:
    """Values at the first step, ``([n,] S)``."""
    return V[..., 0, :] if horizon is not None else V


def expected_return(mdp: TabularMDP, policy, reward, *, horizon: int | None = None):
    """``J(pi) = sum_s rho_0(s) V^pi(s)``, the expected discounted return from the start.

    Returns:
        A float, or ``(n,)`` for a batch.
    """
    H = resolve_horizon(check_tabular_mdp(mdp), horizon)
    V = policy_evaluation(mdp, policy, reward, horizon=H, tol=_TOL)
    return _initial_values(V, H) @ mdp.initial


def _optimal_return(mdp: TabularMDP, reward, H: int | None):
    result = value_iteration(mdp, reward, horizon=H, tol=_TOL)
    return _initial_values(result.V, H) @ mdp.initial


def evd(mdp: TabularMDP, policy, reward, *, horizon: int | None = None):
    """Expected value difference ``J(pi*) - J(pi)`` under the true reward (Levine et al. 2011).

    Args:
        mdp: The MDP.
        policy: The policy to judge, e.g. the optimal policy of a learned reward.
        reward: The true reward.
        horizon: Finite horizon; defaults to ``mdp.horizon``.

    Returns:
        A non-negative float (up to solver tolerance), or ``(n,)`` for a batch.
    """
    H = resolve_horizon(check_tabular_mdp(mdp), horizon)
    return _optimal_return(mdp, reward, H) - expected_return(mdp, policy, reward, horizon=H)


def nevd(mdp: TabularMDP, policy, reward, *, horizon: int | None = None):
    """Normalised EVD ``(J(pi*) - J(pi)) / (J(pi*) - J(uniform))``.

    0 means optimal, 1 means no better than acting uniformly at random (values above 1 are
    worse than random). This is the scale-free loss used for demonstration sufficiency
    (Trinh, Chen & Brown).

    Raises:
        ValueError: If the reward gives the optimal and the uniform policy the same value,
            so that the ratio is undefined.
    """
    H = resolve_horizon(check_tabular_mdp(mdp), horizon)
    uniform = np.full((mdp.n_states, mdp.n_actions), 1.0 / mdp.n_actions)
    best = _optimal_return(mdp, reward, H)
    gap = best - expected_return(mdp, uniform, reward, horizon=H)
    if np.any(np.abs(gap) <= 1e-12 * (1.0 + np.abs(best))):
        raise ValueError(
            "reward: the optimal and the uniform random policy have the same value, so the "
            "normalised EVD is undefined"
        )
    return (best - expected_return(mdp, policy, reward, horizon=H)) / gap


def policy_loss(mdp: TabularMDP, policy, reward, *, ord=np.inf, horizon: int | None = None):
    """``|| V*(s) - V^pi(s) ||_ord`` over states (Ramachandran & Amir 2007, section 6).

    Returns:
        A float, or ``(n,)`` for a batch.
    """
    H = resolve_horizon(check_tabular_mdp(mdp), horizon)
    if isinstance(ord, bool) or not (
        isinstance(ord, (int, float, np.integer, np.floating)) and ord >= 1
    ):
        raise ValueError(f"ord: expected a norm order >= 1 (np.inf for the max), got {ord!r}")
    V_star = _initial_values(value_iteration(mdp, reward, horizon=H, tol=_TOL).V, H)
    V_pi = _initial_values(policy_evaluation(mdp, policy, reward, horizon=H, tol=_TOL), H)
    return np.linalg.norm(V_star - V_pi, ord=ord, axis=-1)


def optimal_actions(
    mdp: TabularMDP, reward, *, horizon: int | None = None, tie_tol: float | None = None
) -> np.ndarray:
    """Boolean mask ``([n,] [H,] S, A)`` of the actions that are optimal under ``reward``."""
    H = resolve_horizon(check_tabular_mdp(mdp), horizon)
    if tie_tol is not None:
        tie_tol = check_nonnegative(tie_tol, "tie_tol", "tolerance")
    result = value_iteration(mdp, reward, horizon=H, tol=_TOL)
    tie = default_tie_tol(result.Q, mdp.gamma, None if H else _TOL) if tie_tol is None else tie_tol
    return result.Q.max(axis=-1, keepdims=True) - tie <= result.Q


def fraction_wrong_actions(
    mdp: TabularMDP,
    policy,
    reward,
    *,
    states=None,
    horizon: int | None = None,
    tie_tol: float | None = None,
):
    """Probability mass a policy puts on non-optimal actions, averaged over states.

    For a deterministic policy this is the fraction of states whose action is not in the
    set of optimal actions (ties count as optimal).

    Args:
        mdp: The MDP.
        policy: ``([n,] S, A)``; for a finite horizon ``(S, A)``, ``(H, S, A)`` or
            ``(n, H or 1, S, A)``.
        reward: The true reward.
        states: States to average over (mask or indices); defaults to non-terminal states.
        horizon: Finite horizon; defaults to ``mdp.horizon``.
        tie_tol: Tolerance for optimal ties (see :func:`optimal_actions`).

    Returns:
        A float in [0, 1], or ``(n,)`` for a batch.
    """
    H = resolve_horizon(check_tabular_mdp(mdp), horizon)
    mask = _state_mask(mdp, states)
    internal, policy_batched = policy_to_internal(mdp, policy, H)
    pi = to_public(internal, True, actions=True)  # (n, [H or 1,] S, A)
    optimal = optimal_actions(mdp, reward, horizon=H, tie_tol=tie_tol)
    reward_batched = optimal.ndim == (4 if H is not None else 3)
    if reward_batched:
        batch_size(pi.shape[0], optimal.shape[0])
    else:
        optimal = optimal[None]
    wrong = np.where(optimal, 0.0, pi).sum(axis=-1)  # (n, [H,] S)
    wrong = wrong[..., mask].mean(axis=-1)
    if H is not None:
        wrong = wrong.mean(axis=-1)  # average over time steps too
    return wrong if policy_batched or reward_batched else float(wrong[0])


def _state_mask(mdp: TabularMDP, states) -> np.ndarray:
    """The states to average over, as a non-empty boolean mask ``(S,)``."""
    if states is None:
        return ~mdp.terminal if not mdp.terminal.all() else np.ones(mdp.n_states, bool)
    array = np.asarray(states)
    if array.dtype == bool:
        if array.shape != (mdp.n_states,):
            raise ValueError(
                f"states: a boolean mask must have shape ({mdp.n_states},), got {array.shape}"
            )
        mask = array.copy()
    else:
        if array.ndim != 1 or not (array.size == 0 or np.issubdtype(array.dtype, np.integer)):
            raise ValueError("states: expected a boolean mask (S,) or a sequence of state indices")
        if array.size and (array.min() < 0 or array.max() >= mdp.n_states):
            raise ValueError(f"states: state indices must lie in [0, {mdp.n_states})")
        mask = np.zeros(mdp.n_states, dtype=bool)
        mask[array.astype(np.intp)] = True
    if not mask.any():
        raise ValueError("states: expected at least one state to average over")
    return mask


def alignment(weights, reference):
    """Cosine similarity between weight vectors: ``w . w_ref / (|w| |w_ref|)``.

    Args:
        weights: ``(d,)`` or ``(n, d)``.
        reference: ``(d,)``, usually the true weights.

    Returns:
        A float in [-1, 1], or ``(n,)``.
    """
    w = as_float_array(weights, "weights", ndim=(1, 2))
    ref = as_float_array(reference, "reference", ndim=1)
    if w.shape[-1] != ref.shape[0]:
        raise ValueError(
            f"weights: expected {ref.shape[0]} entries to match reference, got {w.shape}"
        )
    w, ref = _peak_scaled(w), _peak_scaled(ref)  # entries in [-1, 1]: no norm can overflow
    norms = np.linalg.norm(w, axis=-1) * np.linalg.norm(ref)
    if np.any(norms == 0):
        raise ValueError("weights, reference: the cosine of a zero vector is undefined")
    return np.clip((w @ ref) / norms, -1.0, 1.0)


def _peak_scaled(x: np.ndarray) -> np.ndarray:
    """``x`` with each vector (last axis) divided by its largest magnitude (zeros kept)."""
    peak = np.max(np.abs(x), axis=-1, keepdims=True, initial=0.0)
    return x / np.where(peak > 0, peak, 1.0)


def return_correlation(
    mdp: TabularMDP,
    trajectories: Sequence[Trajectory],
    reward,
    reference_reward,
    *,
    method: str = "pearson",
    discount: float | None = None,
):
    """Correlation of trajectory returns under a learned reward and the true reward.

    The measure of T-REX (Brown et al. 2019, Fig. 3): a reward that orders trajectories as
    the true one does is useful even on another scale.

    Args:
        mdp: The MDP.
        trajectories: At least two trajectories.
        reward: Learned reward ``(S,)``, ``(S, A)`` or a batch ``(m, ...)``.
        reference_reward: True reward ``(S,)`` or ``(S, A)``, or a batch of one ``(1, S, A)``
            (the spelling an MDP with ``S = A`` needs).
        method: ``"pearson"`` or ``"spearman"``.
        discount: Defaults to ``mdp.gamma``.

    Returns:
        A float, or ``(m,)`` for a batch.
    """
    check_choice(method, "method", ("pearson", "spearman"))
    check_tabular_mdp(mdp)
    if not hasattr(trajectories, "__len__"):
        trajectories = list(trajectories) if hasattr(trajectories, "__iter__") else trajectories
    if not hasattr(trajectories, "__len__") or len(trajectories) < 2:
        raise ValueError("trajectories: a correlation needs at least two trajectories")
    learned = trajectory_returns(mdp, trajectories, reward, discount=discount)
    batched = learned.ndim == 2
    learned = np.atleast_2d(learned)
    reference, reference_batched = reward_table(mdp, reference_reward, name="reference_reward")
    if reference_batched and reference.shape[-1] != 1:
        raise ValueError("reference_reward: expected a single reward (or a batch of one)")
    one = reference.transpose(2, 0, 1)  # (1, S, A): a batch of one, whatever S and A are
    truth = trajectory_returns(mdp, trajectories, one, discount=discount)[0]
    # correlations ignore scale: dividing by the largest return keeps every norm finite
    learned, truth = _peak_scaled(learned), _peak_scaled(truth)
    if method == "spearman":
        import scipy.stats  # loaded on demand: it is slow to import

        learned = scipy.stats.rankdata(learned, axis=-1)
        truth = scipy.stats.rankdata(truth)
    # spreads at rounding level of the returns themselves count as none
    floor_learned = 1e-12 * np.linalg.norm(learned, axis=-1)
    floor_truth = 1e-12 * np.linalg.norm(truth)
    learned = learned - learned.mean(axis=-1, keepdims=True)
    truth = truth - truth.mean()
    if np.linalg.norm(truth) <= floor_truth:
        raise ValueError(
            "reference_reward: every trajectory has the same return, so the correlation is "
            "undefined"
        )
    spread = np.linalg.norm(learned, axis=-1)
    if np.any(spread <= floor_learned):
        raise ValueError(
            "reward: every trajectory has the same return under the learned reward, so the "
            "correlation is undefined"
        )
    correlation = np.clip((learned @ truth) / (spread * np.linalg.norm(truth)), -1.0, 1.0)
    return correlation if batched else float(correlation[0])

"""Shape handling shared by the planners.

Internally a batch of n rewards, values or policies sits on the *last* axis and actions on
the *first*: rewards and action values are ``(A, S, n)``, values ``(S, n)``, policies
``(A, S, n)`` (``(H, A, S, n)`` time-indexed). One sparse product
``backup_matrix @ V`` then backs up every reward at once, and reductions over actions run
over contiguous blocks. These helpers convert between that layout and the public one,
batch first and actions last, and check what users pass in.
"""

from __future__ import annotations

import numpy as np

from rewardlearn._validation import PROBABILITY_ATOL, as_float_array, check_size
from rewardlearn.envs.mdp import TabularMDP


def reward_to_internal(mdp: TabularMDP, reward, name: str = "reward") -> tuple[np.ndarray, bool]:
    """Bring a reward into the internal ``(A or 1, S, n)`` layout.

    Accepted shapes: ``(S,)``, ``(S, A)``, ``(n, S)`` and ``(n, S, A)``. A 2-D array of shape
    ``(S, A)`` is read as one state-action reward (this decides the ambiguous case S = A = n).
    Errors name the argument ``name``.

    Returns:
        The reward as a C-contiguous float array and whether the input had a batch axis.
    """
    S, A = mdp.n_states, mdp.n_actions
    R = as_float_array(reward, name, ndim=(1, 2, 3))
    if R.shape == (S,):
        return R.reshape(1, S, 1), False
    if R.shape == (S, A):
        return np.ascontiguousarray(R.T[:, :, None]), False
    if R.ndim == 2 and R.shape[1] == S:
        return np.ascontiguousarray(R.T[None]), True
    if R.ndim == 3 and R.shape[1:] == (S, A):
        return np.ascontiguousarray(R.transpose(2, 1, 0)), True
    raise ValueError(
        f"{name}: expected shape (S,), (S, A), (n, S) or (n, S, A) with S = {S} and A = {A}, "
        f"got {R.shape}"
    )


def unambiguous_batch(mdp: TabularMDP, rewards: np.ndarray) -> np.ndarray:
    """A batch of state rewards ``(n, S)`` that the planners cannot mistake for ``(S, A)``.

    The planners read a 2-D ``(S, A)`` array as one state-action reward; when a batch has
    ``n = S`` and ``S = A`` it is repeated over actions as ``(n, S, A)`` instead.
    """
    if rewards.ndim == 2 and rewards.shape == (mdp.n_states, mdp.n_actions):
        return np.broadcast_to(rewards[:, :, None], (*rewards.shape, mdp.n_actions))
    return rewards


VALUE_LIMIT = 1e300
"""Largest value magnitude the planners accept, leaving headroom below the float64 maximum."""


def effective_steps(mdp: TabularMDP, H: int | None) -> float:
    """A bound on ``sum_t gamma**t`` over the horizon (``1 / (1 - gamma)`` without one)."""
    discounted = np.inf if mdp.gamma >= 1.0 else 1.0 / (1.0 - mdp.gamma)
    return discounted if H is None else min(float(H), discounted)


def check_value_range(
    mdp: TabularMDP,
    R: np.ndarray,
    H: int | None,
    beta: float | None = None,
    *,
    name: str | None = None,
    advice: str = "rescale the reward",
):
    """Raise if values of rewards ``R`` (soft values, given ``beta``) could overflow float64.

    Values are bounded by ``max |R|`` times :func:`effective_steps`, plus ``log(A) / beta``
    per step for soft values, which are also computed scaled by ``beta``. A NaN in ``R``
    fails the test too. The message names ``name`` (by default the reward, and ``beta``)
    and ends with ``advice``.
    """
    if H is None and mdp.gamma >= 1.0:
        return  # the planner refuses this case itself
    peak = float(np.max(np.abs(R), initial=0.0))
    steps = effective_steps(mdp, H)
    bound = peak * steps
    if beta is not None:
        entropy = np.log(mdp.n_actions) * steps
        bound = max(bound + entropy / beta, beta * bound + entropy)
    if not bound <= VALUE_LIMIT:
        what = name or ("reward, beta" if beta is not None else "reward")
        raise ValueError(
            f"{what}: values could reach {bound:.3g}, beyond the floating-point range; "
            f"{advice} (largest reward magnitude {peak:.3g})"
        )


def values_to_internal(mdp: TabularMDP, V0, n: int) -> np.ndarray:
    """Bring a warm-start value ``(S,)`` or ``(n, S)`` into the ``(S, n)`` layout."""
    V = as_float_array(V0, "V0", ndim=(1, 2))
    if V.size and np.max(np.abs(V)) > VALUE_LIMIT:
        raise ValueError(f"V0: magnitudes above {VALUE_LIMIT:g} are beyond the planners' range")
    S = mdp.n_states
    if V.shape == (S,):
        return np.repeat(V[:, None], n, axis=1)
    if V.shape == (n, S):
        return np.array(V.T, order="C")  # always a copy: the planners write into it
    raise ValueError(f"V0: expected shape ({S},) or ({n}, {S}) to match the reward, got {V.shape}")


def policy_to_internal(mdp: TabularMDP, policy, horizon: int | None) -> tuple[np.ndarray, bool]:
    """Bring a policy into the internal layout and validate it.

    Infinite horizon: ``(S, A)`` or a batch ``(n, S, A)``, returned as ``(A, S, n)``.
    Finite horizon H: ``(S, A)`` (stationary), ``(H, S, A)`` (time-indexed) or a batch
    ``(n, H, S, A)``, returned as ``(H or 1, A, S, n)``.

    Rows may sum to 1 within 1e-7 (a float32 softmax does); they are rescaled to sum to 1.

    Returns:
        The policy in the internal layout and whether the input had a batch axis.
    """
    S, A = mdp.n_states, mdp.n_actions
    pi = as_float_array(policy, "policy", ndim=(2, 3) if horizon is None else (2, 3, 4))
    if pi.shape[-2:] != (S, A):
        raise ValueError(
            f"policy: expected the last two dimensions (S, A) = ({S}, {A}), got {pi.shape}"
        )
    if np.any(pi < 0):
        raise ValueError("policy: action probabilities must be non-negative")
    off = np.abs(pi.sum(axis=-1) - 1.0) > 10 * PROBABILITY_ATOL
    if off.any():
        index = tuple(int(i) for i in np.argwhere(off)[0])
        raise ValueError(
            f"policy: each state's action probabilities must sum to 1, found "
            f"{float(pi.sum(axis=-1)[index]):.12g} at index {index}"
        )
    # rescale rows within tolerance to sum to 1 exactly (to rounding), as for transitions
    pi = pi / pi.sum(axis=-1, keepdims=True)
    if pi.ndim == 2:
        internal = pi.T[:, :, None]
        return (internal if horizon is None else internal[None]), False
    if horizon is None:
        return np.ascontiguousarray(pi.transpose(2, 1, 0)), True
    steps = pi.shape[-3]
    if steps not in (1, horizon):
        raise ValueError(
            f"policy: a time-indexed policy needs {horizon} steps (the horizon) or 1, got "
            f"{steps}; with a horizon, pass a batch of stationary policies as (n, 1, S, A)"
        )
    if pi.ndim == 3:
        return np.ascontiguousarray(pi.transpose(0, 2, 1)[..., None]), False
    return np.ascontiguousarray(pi.transpose(1, 3, 2, 0)), True


def to_public(array: np.ndarray, batched: bool, *, actions: bool = False) -> np.ndarray:
    """Convert an internal array to the public layout.

    Args:
        array: ``(..., S, n)`` values, or with ``actions=True`` ``(..., A, S, n)``.
        batched: Whether to keep the batch (moved to the front) or drop it.
        actions: Whether the array has an action axis (moved after the state axis).
    """
    if actions:
        array = np.swapaxes(array, -3, -2)
    array = np.moveaxis(array, -1, 0) if batched else array[..., 0]
    return np.ascontiguousarray(array)


def resolve_horizon(mdp: TabularMDP, horizon: int | None) -> int | None:
    """The horizon a planner should use: the argument if given, else the MDP's.

    A horizon is refused (naming ``horizon``) when its time-indexed ``(H, S, A)`` arrays
    would pass :data:`rewardlearn._validation.MAX_ELEMENTS` entries.
    """
    if horizon is None:
        return mdp.horizon
    return check_size(horizon, "horizon", per_unit=mdp.n_states * mdp.n_actions)


def discounted_backup_matrix(mdp: TabularMDP, gamma: float | None = None):
    """``gamma * backup_matrix``, so a backup is one product with no separate scaling."""
    return mdp.backup_matrix * (mdp.gamma if gamma is None else gamma)


def backup(matrix, V: np.ndarray, n_actions: int) -> np.ndarray:
    """``matrix @ V`` read as ``(A, S, n)``; ``matrix`` is (a multiple of) the backup matrix."""
    S, n = V.shape
    if n == 1:
        return (matrix @ V[:, 0]).reshape(n_actions, S, 1)
    return (matrix @ V).reshape(n_actions, S, n)


def push_forward(mdp: TabularMDP, joint: np.ndarray) -> np.ndarray:
    """Next-state distribution ``(S, n)`` from state-action mass ``joint`` ``(A, S, n)``."""
    A, S, n = joint.shape
    flat = joint.reshape(A * S, n)
    if n == 1:
        return (mdp.forward_matrix @ flat[:, 0]).reshape(S, 1)
    return mdp.forward_matrix @ flat


def iteration_bound(gamma: float, tol: float, scale: float) -> int:
    """Iterations after which a gamma-contraction started within ``scale`` has residual < tol.

    The residual after k steps is at most ``(1 + gamma) * gamma**k * scale``, where ``scale``
    bounds the initial distance to the fixed point.
    """
    if gamma == 0.0 or scale == 0.0:
        return 2
    k = np.log(tol / ((1.0 + gamma) * scale)) / np.log(gamma)
    return int(min(max(np.ceil(k), 1) + 2, 10_000_000))


def span_stop(change: np.ndarray, gamma: float, tol: float) -> tuple[float, np.ndarray | None]:
    """Span-seminorm stopping test with the MacQueen extrapolation (Puterman 1994, section 6.6).

    For a monotone operator with ``T(V + c) = T V + gamma c`` (a Bellman operator whose
    transitions are stochastic), if ``change = T V - V`` then
    ``V' = T V + gamma / (1 - gamma) * (min change + max change) / 2`` has Bellman residual at
    most ``gamma * span(change) / 2`` and lies within ``gamma span / (2 (1 - gamma))`` of the
    fixed point. The span often shrinks far faster than the sup norm.

    Args:
        change: ``(S, n)`` last change of the iterate, per batch column.
        gamma: Discount factor.
        tol: Target Bellman residual.

    Returns:
        The residual bound (max over columns) and, when it is below ``tol``, the
        ``(n,)`` offsets to add to ``T V``; otherwise None.
    """
    low, high = change.min(axis=0), change.max(axis=0)
    bound = float(np.max(high - low)) * gamma / 2.0
    if bound >= tol:
        return bound, None
    return bound, gamma / (1.0 - gamma) * (low + high) / 2.0


CHUNK_ELEMENTS = 131_072
"""Entries of one ``(A, S, k)`` work array in a batch chunk: about 1 MB, so the arrays of a
backup stay in a core's cache. Measured on 16x16 grids, chunks of this size back up a batch
of 1,000 rewards about 1.7 times faster than one array of the whole batch."""


def column_chunks(n: int, row_size: int) -> list[slice]:
    """Slices of the batch axis such that ``row_size * chunk`` is about ``CHUNK_ELEMENTS``."""
    width = max(1, CHUNK_ELEMENTS // max(row_size, 1))
    return [slice(start, min(start + width, n)) for start in range(0, n, width)]


def reward_table(mdp: TabularMDP, reward, name: str = "reward") -> tuple[np.ndarray, bool]:
    """Any accepted reward as a ``(S, A, n)`` table (state rewards repeated over actions)."""
    R, batched = reward_to_internal(mdp, reward, name)
    table = np.broadcast_to(R, (mdp.n_actions, mdp.n_states, R.shape[-1])).transpose(1, 0, 2)
    return table, batched

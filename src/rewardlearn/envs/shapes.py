"""Shapes of rewards, values and policies of a tabular MDP, public and internal.

Publicly a batch comes first and actions last: rewards ``(S,)``, ``(S, A)``, ``(n, S)``,
``(n, S, 1)`` or ``(n, S, A)`` (a 2-D ``(S, S)`` array with ``S = A`` is refused as
ambiguous); policies ``(S, A)``, ``(n, S, A)`` or time-indexed ``(H, S, A)``. Internally
(what the planners compute on) the batch sits on the *last* axis and actions on the *first*:
rewards and action values ``(A, S, n)``, values ``(S, n)``, policies ``(A, S, n)``. These
functions convert between the two, check what users pass in (naming the argument), and
bound reward magnitudes so that values stay within the floating-point range. Every layer
that takes a reward or a policy of an MDP uses them.
"""

from __future__ import annotations

import numpy as np

from rewardlearn._validation import PROBABILITY_ATOL, as_float_array, check_size
from rewardlearn.envs.mdp import TabularMDP

__all__ = [
    "VALUE_LIMIT",
    "batch_of_one",
    "check_value_range",
    "effective_steps",
    "policy_to_internal",
    "resolve_horizon",
    "reward_table",
    "reward_to_internal",
    "to_public",
    "unambiguous_batch",
    "values_to_internal",
]


def reward_to_internal(mdp: TabularMDP, reward, name: str = "reward") -> tuple[np.ndarray, bool]:
    """Bring a reward into the internal ``(A or 1, S, n)`` layout.

    Accepted shapes: one reward ``(S,)`` or ``(S, A)``; a batch ``(n, S)``, ``(n, S, 1)``
    (state rewards, explicitly a batch) or ``(n, S, A)``. When ``S = A`` a 2-D ``(S, S)``
    array reads both as one state-action reward and as a batch of ``S`` state rewards; it
    is refused, with the two unambiguous spellings in the message. Errors name ``name``.

    Returns:
        The reward as a C-contiguous float array and whether the input had a batch axis.
    """
    S, A = mdp.n_states, mdp.n_actions
    R = as_float_array(reward, name, ndim=(1, 2, 3))
    if R.ndim == 2 and S == A and R.shape == (S, S):
        raise ValueError(
            f"{name}: shape {R.shape} is ambiguous because S = A = {S}: it reads as one "
            f"state-action reward (S, A) and as a batch of {S} state rewards (n, S); pass one "
            f"state-action reward as a batch of one, shape (1, S, A) (e.g. {name}[None]), or "
            f"the batch of state rewards as shape (n, S, 1) (e.g. {name}[:, :, None])"
        )
    if R.shape == (S,):
        return R.reshape(1, S, 1), False
    if R.shape == (S, A):
        return np.ascontiguousarray(R.T[:, :, None]), False
    if R.ndim == 2 and R.shape[1] == S:
        return np.ascontiguousarray(R.T[None]), True
    if R.ndim == 3 and R.shape[1:] == (S, A):
        return np.ascontiguousarray(R.transpose(2, 1, 0)), True
    if R.ndim == 3 and R.shape[1:] == (S, 1):
        return np.ascontiguousarray(R[:, :, 0].T[None]), True
    raise ValueError(
        f"{name}: expected shape (S,), (S, A), (n, S), (n, S, 1) or (n, S, A) with S = {S} "
        f"and A = {A}, got {R.shape}"
    )


def unambiguous_batch(mdp: TabularMDP, rewards: np.ndarray) -> np.ndarray:
    """A batch of rewards ``(n, S)`` or ``(n, S, A)`` in a shape no planner can misread.

    A batch of state rewards ``(n, S)`` becomes ``(n, S, 1)`` (a view), which is a batch
    whatever ``n``, ``S`` and ``A`` are; a 3-D batch is returned as it is.
    """
    if rewards.ndim == 2:
        return rewards[:, :, None]
    return rewards


def batch_of_one(mdp: TabularMDP, reward: np.ndarray) -> np.ndarray:
    """One reward ``(S,)`` or ``(S, A)`` as a batch of one that no planner can misread.

    Returns ``(1, S, 1)`` or ``(1, S, A)`` (views); index the planners' results with ``[0]``.
    Internal callers planning on one reward they computed use this, so that an MDP with
    ``S = A`` never meets the ambiguity :func:`reward_to_internal` refuses.
    """
    R = np.asarray(reward)
    return R.reshape(1, mdp.n_states, -1)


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


def reward_table(mdp: TabularMDP, reward, name: str = "reward") -> tuple[np.ndarray, bool]:
    """Any accepted reward as a ``(S, A, n)`` table (state rewards repeated over actions)."""
    R, batched = reward_to_internal(mdp, reward, name)
    table = np.broadcast_to(R, (mdp.n_actions, mdp.n_states, R.shape[-1])).transpose(1, 0, 2)
    return table, batched

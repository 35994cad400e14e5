"""The linear systems of a fixed policy: ``x = b + gamma M x`` and ``x = b + gamma M^T x``.

Policy evaluation and discounted occupancy measures both solve one of these with
``M = P_pi``, the state-to-state transitions under the policy. A batch of n policies becomes
one block-diagonal ``(n S, n S)`` system, so a single sparse product or factorisation
handles every policy at once.
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from rewardlearn.envs.mdp import TabularMDP
from rewardlearn.exceptions import ConvergenceWarning
from rewardlearn.planning._arrays import iteration_bound, span_stop

METHODS = ("iterative", "direct")


def policy_transitions(mdp: TabularMDP, policy: np.ndarray) -> sp.csr_array:
    """Block-diagonal ``P_pi`` for a batch of stationary policies.

    Args:
        mdp: The MDP (terminal rows are zero, so episodes end there).
        policy: ``(A, S, n)`` in the internal layout.

    Returns:
        CSR ``(n S, n S)`` whose block b is ``P_pi_b[s, s'] = sum_a pi_b(a|s) P(s'|s, a)``;
        row ``b * S + s`` belongs to policy b, state s.
    """
    A, S, n = policy.shape
    a, s, b = np.nonzero(policy)
    weights = sp.csr_array((policy[a, s, b], (b * S + s, a * S + s)), shape=(n * S, A * S))
    stacked = sp.csr_array(weights @ mdp.backup_matrix)  # (n S, S): each block's rows
    if n == 1:
        return stacked
    block_of_entry = np.repeat(np.arange(n * S) // S, np.diff(stacked.indptr))
    return sp.csr_array(
        (stacked.data, stacked.indices + block_of_entry * S, stacked.indptr), shape=(n * S, n * S)
    )


def solve_fixed_point(
    M: sp.csr_array,
    rhs: np.ndarray,
    gamma: float,
    *,
    tol: float,
    method: str,
    n_blocks: int = 1,
    stochastic: bool = False,
    norm: str = "sup",
) -> np.ndarray:
    """Solve ``x = rhs + gamma M x`` for ``x`` of the shape of ``rhs``.

    ``iterative`` repeats the fixed-point map until its residual is below ``tol`` (so
    ``||x - x*|| <= tol / (1 - gamma)``); when ``M`` is row-stochastic it stops on the span
    of the change, block by block, and extrapolates (see ``span_stop``). ``direct``
    factorises ``I - gamma M`` once with SuperLU and is exact to rounding.

    The residual is measured in the norm in which the map contracts: the sup norm when the
    rows of ``M`` sum to at most 1 (policy evaluation), the l1 norm of each block when its
    columns do (``M = P_pi^T``, occupancy measures).

    Args:
        M: ``(m, m)`` sparse matrix.
        rhs: ``(m,)`` or ``(m, k)``.
        gamma: Discount.
        tol: Target residual.
        method: ``"iterative"`` or ``"direct"``.
        n_blocks: For 1-D ``rhs``, the number of equal diagonal blocks of ``M``.
        stochastic: Whether every row of ``M`` sums to 1.
        norm: ``"sup"`` or ``"l1"``, see above.
    """
    if method == "direct":
        system = sp.csc_array(sp.eye_array(M.shape[0]) - gamma * M)
        return spla.splu(system).solve(np.asarray(rhs, dtype=np.float64))
    if method != "iterative":
        raise ValueError(f"method: expected one of {METHODS}, got {method!r}")

    def blocks(v: np.ndarray) -> np.ndarray:  # one column per block (or right-hand side)
        return v.reshape(n_blocks, -1).T if v.ndim == 1 else v

    def size(v: np.ndarray) -> float:
        if norm == "l1":
            return float(np.max(np.abs(blocks(v)).sum(axis=0), initial=0.0))
        return float(np.max(np.abs(v), initial=0.0))

    scaled = M * gamma
    x = rhs.copy()
    max_iter = iteration_bound(gamma, tol, size(rhs) / (1.0 - gamma) if gamma < 1 else 1.0)
    residual = np.inf
    for _ in range(max_iter):
        x_new = scaled @ x
        x_new += rhs
        change = x_new - x
        x = x_new
        if stochastic:
            by_block = blocks(change)
            residual, offset = span_stop(by_block, gamma, tol)
            if offset is not None:
                shift = np.repeat(offset, by_block.shape[0]) if change.ndim == 1 else offset
                return scaled @ (x + shift) + rhs
        else:
            residual = size(change)
            if residual < tol:
                return x
    warnings.warn(
        f"policy fixed point stopped after {max_iter} iterations with residual {residual:.3g}",
        ConvergenceWarning,
        stacklevel=3,
    )
    return x

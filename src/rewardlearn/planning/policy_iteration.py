"""Exact policy iteration, batched and warm-started (Howard 1960; Puterman 1994, section 6.4).

Each round evaluates the policies exactly, ``V = (I - gamma P_pi)^-1 R_pi``, with one sparse
LU factorisation of the block-diagonal system of every policy still improving, then improves
them greedily. Started from a policy that is already optimal (or nearly), as when a Markov
chain over rewards moves a little, it stops after one solve and one greedy check.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from rewardlearn.envs.mdp import TabularMDP, check_tabular_mdp
from rewardlearn.planning._arrays import product_into

__all__ = ["PolicyIteration"]

IMPROVEMENT_TOL = 1e-10
"""An action replaces the policy's own only when it is better by this much, relative to the
largest action value: rounding cannot make the iteration cycle, and the values returned are
optimal to within ``IMPROVEMENT_TOL * (1 + max |Q|) / (1 - gamma)``."""

DENSE_STATES = 128
"""Up to this many states a policy is evaluated by a dense solve (``S * S`` floats, 128 KiB
at most), which beats the sparse factorisation's fixed cost on small MDPs."""


STACKED_SYSTEM_ENTRIES = 4096
"""Dense systems of several policies are solved in stacks of about this many entries
(32 KiB, one 64-state system): small MDPs save per-call work, while the stack never holds
more than one system's worth beyond a single solve's memory."""


class PolicyIteration:
    """Optimal action values of many rewards on one discounted MDP, by policy iteration.

    Args:
        mdp: A discounted infinite-horizon MDP (``gamma < 1``).
        max_rounds: Cap on the rounds of evaluation and improvement (policy iteration ends
            in at most ``A ** S`` rounds, in practice a handful).
    """

    def __init__(self, mdp: TabularMDP, *, max_rounds: int = 1000) -> None:
        check_tabular_mdp(mdp)
        if mdp.horizon is not None or not mdp.gamma < 1.0:
            raise ValueError("mdp: policy iteration needs a discounted MDP with gamma < 1")
        self.S, self.A, self.gamma = mdp.n_states, mdp.n_actions, float(mdp.gamma)
        B = sp.csr_array(mdp.backup_matrix, copy=True)
        B.sum_duplicates()
        self.backup = B
        self.max_rounds = int(max_rounds)

    def solve(self, R: np.ndarray, policies: np.ndarray | None = None, V0=None, sweeps: int = 0):
        """Optimal values of a batch of rewards.

        Args:
            R: ``(A, S, n)`` or ``(1, S, n)`` (state rewards) rewards, one column each.
            policies: ``(n, S)`` deterministic starting policies (action indices), or None
                to start from the greedy policy of ``R``.
            V0: ``(S, n)`` values to start from instead: the start is the greedy policy of
                ``sweeps + 1`` Bellman backups of ``V0`` (modified policy iteration, Puterman
                and Shin 1978), usually closer to the optimum than the last policy.
            sweeps: Backups of ``V0`` before its greedy policy is taken.

        Returns:
            ``Q`` ``(A, S, n)``, ``V`` ``(S, n)`` and the optimal policies ``(n, S)``.
        """
        S, A, n = self.S, self.A, R.shape[-1]
        if V0 is not None:
            V = np.ascontiguousarray(V0)
            q = np.empty((A, S, n))
            for _ in range(sweeps + 1):
                product_into(self.backup, V, q.reshape(A * S, n))
                q *= self.gamma
                q += R
                V = q.max(axis=0)
            policies = np.ascontiguousarray(q.argmax(axis=0).T)
        elif policies is None:
            policies = np.ascontiguousarray(np.broadcast_to(R, (A, S, n)).argmax(axis=0).T)
        else:
            policies = np.array(policies, dtype=np.intp)  # a copy: improved in place
        V = np.empty((S, n))
        Q = np.empty((A, S, n))
        active = np.arange(n)
        for _ in range(self.max_rounds):
            pols, R_active = policies[active], R[..., active]
            v = self._evaluate(R_active, pols)
            V[:, active] = v
            k = len(active)
            q = product_into(self.backup, v, np.empty((A * S, k))).reshape(A, S, k)
            q *= self.gamma
            q += R_active
            Q[..., active] = q
            own = np.take_along_axis(q, pols.T[None], axis=0)[0]  # (S, k)
            best = q.max(axis=0)
            slack = IMPROVEMENT_TOL * (1.0 + np.abs(best).max(axis=0))
            better = best > own + slack  # (S, k)
            changed = better.any(axis=0)
            if not changed.any():
                break
            improved = q.argmax(axis=0).T  # (k, S)
            rows, cols = np.nonzero(better.T)
            pols[rows, cols] = improved[rows, cols]
            policies[active] = pols
            active = active[changed]
        return Q, Q.max(axis=0), policies

    def _evaluate(self, R: np.ndarray, policies: np.ndarray) -> np.ndarray:
        """``V`` ``(S, k)`` of deterministic policies ``(k, S)``, solved exactly.

        Small MDPs solve each ``(S, S)`` system densely; larger ones factorise each sparse
        system (SuperLU, without pivoting: the transpose of ``I - gamma P_pi`` is strictly
        diagonally dominant by columns, so elimination without pivoting is stable).
        """
        S, k, B = self.S, len(policies), self.backup
        rows = (policies * S + np.arange(S)).ravel()  # backup rows, block after block
        starts = B.indptr[rows]
        lengths = B.indptr[rows + 1] - starts
        state_reward = R.shape[0] == 1
        Rpi = R[0].T if state_reward else R[policies, np.arange(S), np.arange(k)[:, None]]
        if S > DENSE_STATES and k > 1:  # one factorisation per policy keeps the fill small
            return np.stack([self._evaluate(R[..., j : j + 1], policies[j : j + 1])[:, 0]
                             for j in range(k)], axis=1)  # fmt: skip
        if S <= DENSE_STATES:
            ends = np.cumsum(lengths)
            offsets = np.repeat(starts - ends + lengths, lengths) + np.arange(ends[-1])
            which = np.repeat(np.arange(len(rows)), lengths)
            cols, vals = B.indices[offsets], B.data[offsets] * -self.gamma
            V = np.empty((k, S))
            group = max(1, min(k, STACKED_SYSTEM_ENTRIES // (S * S)))
            systems = np.empty((group, S, S))
            policy, state = np.divmod(which, S)
            firsts = range(0, k, group)
            bounds = np.searchsorted(policy, [*firsts, k])  # each stack's span of entries
            for first, low, high in zip(firsts, bounds[:-1], bounds[1:], strict=True):
                size = min(group, k - first)
                batch = systems[:size]
                batch.fill(0.0)
                batch.reshape(size, S * S)[:, :: S + 1] = 1.0
                # each (policy, state) row holds distinct columns, so += adds each entry once
                batch[policy[low:high] - first, state[low:high], cols[low:high]] += vals[low:high]
                # a stacked solve: LAPACK solves each system as it would alone
                V[first : first + size] = np.linalg.solve(
                    batch, Rpi[first : first + size, :, None]
                )[..., 0]
            return np.ascontiguousarray(V.T)
        indptr = np.zeros(len(rows) + 1, dtype=np.int64)
        np.cumsum(lengths + 1, out=indptr[1:])
        first = indptr[:-1]
        # each row: the diagonal 1, then -gamma times the policy's transition row
        offsets = np.repeat(starts - first - 1, lengths + 1) + np.arange(indptr[-1])
        offsets[first] = 0
        blocks = np.repeat(np.arange(k) * S, (lengths + 1).reshape(k, S).sum(axis=1))
        indices = B.indices[offsets] + blocks
        data = B.data[offsets] * -self.gamma
        indices[first] = np.arange(len(rows))
        data[first] = 1.0
        # the rows of (I - gamma P_pi) are the columns of its transpose
        system = sp.csc_array((data, indices, indptr), shape=(len(rows), len(rows)))
        system.sum_duplicates()
        lu = splu(system, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                  options={"SymmetricMode": True})  # fmt: skip
        return lu.solve(Rpi.ravel(), trans="T").reshape(k, S).T

"""A conformance check for MDPs, in the spirit of gymnasium's ``check_env``."""

from __future__ import annotations

import numpy as np

from rewardlearn._validation import PROBABILITY_ATOL, check_distribution, check_finite
from rewardlearn.envs.mdp import TabularMDP, check_tabular_mdp

__all__ = ["check_mdp"]


def check_mdp(mdp: TabularMDP) -> list[str]:
    """Check an MDP's invariants again and report what may surprise a learner.

    Construction validates every argument, but arrays can be changed in place afterwards;
    this re-checks them. It then looks for things that are legal yet often a mistake.

    Args:
        mdp: The MDP to check.

    Returns:
        Human-readable observations (empty when nothing stands out): states that cannot be
        reached from the initial distribution, and features that never vary (their weights
        cannot be learned from behaviour).

    Raises:
        ValueError: If an invariant no longer holds (rows that do not sum to 1, negative
            or non-finite entries, an initial distribution that does not sum to 1).
    """
    P = check_tabular_mdp(mdp).transitions
    check_finite(P.data, "transitions")
    if np.any(P.data < 0):
        raise ValueError("transitions: probabilities must be non-negative")
    sums = np.asarray(P.sum(axis=1)).ravel()
    if np.any(np.abs(sums - 1.0) > PROBABILITY_ATOL):
        row = int(np.argmax(np.abs(sums - 1.0)))
        raise ValueError(
            f"transitions: state {row // mdp.n_actions}, action {row % mdp.n_actions} sums to "
            f"{float(sums[row]):.12g}, expected 1"
        )
    check_finite(mdp.features, "features")
    check_distribution(mdp.initial, "initial")

    notes = []
    unreachable = np.setdiff1d(np.arange(mdp.n_states), _reachable(mdp))
    if unreachable.size:
        shown = ", ".join(str(s) for s in unreachable[:10]) + (
            " ..." if unreachable.size > 10 else ""
        )
        notes.append(f"{unreachable.size} state(s) cannot be reached from the start: {shown}")
    flat = mdp.features.reshape(-1, mdp.n_features)
    constant = np.flatnonzero(np.ptp(flat, axis=0) == 0)
    if constant.size:
        notes.append(
            f"feature(s) {constant.tolist()} never vary, so their weights cannot be learned "
            "from behaviour"
        )
    return notes


def _reachable(mdp: TabularMDP) -> np.ndarray:
    """States reachable from the support of the initial distribution (breadth first)."""
    # forward_matrix is (S, A * S): column a * S + s holds P(. | s, a), cut at terminals
    reached = mdp.initial > 0
    frontier = reached.copy()
    while frontier.any():
        pushed = mdp.forward_matrix @ np.tile(frontier, mdp.n_actions).astype(np.float64)
        frontier = (pushed > 0) & ~reached
        reached |= frontier
    return np.flatnonzero(reached)

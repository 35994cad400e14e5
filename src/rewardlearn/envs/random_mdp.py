"""Random sparse MDPs (Garnet-style) for tests and benchmarks."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from rewardlearn._validation import as_rng, check_size
from rewardlearn.envs.mdp import TabularMDP

__all__ = ["random_mdp"]


def _distinct_successors(
    n_rows: int, n_states: int, branching: int, rng: np.random.Generator
) -> np.ndarray:
    """Draw ``branching`` distinct successor states for each of ``n_rows`` rows.

    Samples with replacement, then redraws duplicated entries until each row is distinct;
    with ``branching << n_states`` this takes one or two rounds.
    """
    successors = rng.integers(n_states, size=(n_rows, branching))
    while True:
        ordered = np.sort(successors, axis=1)
        duplicate = np.zeros_like(successors, dtype=bool)
        duplicate[:, 1:] = ordered[:, 1:] == ordered[:, :-1]
        if not duplicate.any():
            return ordered
        successors = ordered
        successors[duplicate] = rng.integers(n_states, size=int(duplicate.sum()))


def random_mdp(
    n_states: int,
    n_actions: int,
    n_features: int,
    *,
    branching: int = 5,
    gamma: float = 0.95,
    horizon: int | None = None,
    rng=None,
) -> TabularMDP:
    """A random MDP in which every (s, a) leads to ``branching`` distinct next states.

    Next-state probabilities are Dirichlet(1) over the successors, features are standard
    normal ``(S, d)``, the planted ``true_weights`` are uniform on the unit sphere and the
    initial distribution is uniform.

    Args:
        n_states: Number of states S.
        n_actions: Number of actions A.
        n_features: Feature dimension d.
        branching: Successors per state-action pair, at most ``n_states``.
        gamma: Discount factor (1 is allowed with a horizon).
        horizon: Optional finite horizon.
        rng: Seed or ``numpy.random.Generator``.

    Returns:
        A :class:`TabularMDP` with ``true_weights`` set.
    """
    n_states = check_size(n_states, "n_states")
    n_actions = check_size(n_actions, "n_actions", per_unit=n_states)
    n_features = check_size(n_features, "n_features", per_unit=n_states)  # features (S, d)
    n_rows = n_states * n_actions
    branching = check_size(branching, "branching", per_unit=n_rows)  # successors (S * A, b)
    if branching > n_states:
        raise ValueError(f"branching: expected at most n_states = {n_states}, got {branching}")
    generator = as_rng(rng)
    successors = _distinct_successors(n_rows, n_states, branching, generator)
    probabilities = generator.dirichlet(np.ones(branching), size=n_rows)
    transitions = sp.csr_array(
        (
            probabilities.ravel(),
            successors.ravel(),
            np.arange(0, n_rows * branching + 1, branching),
        ),
        shape=(n_rows, n_states),
    )
    weights = generator.normal(size=n_features)
    weights /= np.linalg.norm(weights)
    return TabularMDP(
        transitions,
        generator.normal(size=(n_states, n_features)),
        gamma=gamma,
        initial=np.full(n_states, 1.0 / n_states),
        horizon=horizon,
        true_weights=weights,
        name=f"random MDP {n_states}x{n_actions}",
    )

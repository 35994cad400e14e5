"""The tabular Markov decision process every planner and learner in rewardlearn works on."""

from __future__ import annotations

from functools import cached_property

import numpy as np
import scipy.sparse as sp

from rewardlearn._validation import (
    PROBABILITY_ATOL,
    as_float_array,
    check_distribution,
    check_finite,
    check_optional_size,
    check_positive_int,
)

__all__ = ["TabularMDP"]


class TabularMDP:
    """A finite MDP with sparse transitions and reward features.

    Transitions are stored as a scipy CSR array of shape ``(S * A, S)`` whose row
    ``s * A + a`` holds P(. | s, a). Rewards are linear in features: ``features`` of shape
    ``(S, d)`` give state rewards ``R(s) = phi(s) . w`` and features of shape ``(S, A, d)``
    give state-action rewards ``R(s, a) = phi(s, a) . w``.

    Terminal states end an episode: in a terminal state the agent collects ``R(s, a)`` and
    nothing after it (its continuation value is zero, and visitation stops there).

    Args:
        transitions: Dense array ``(S, A, S)`` or sparse matrix ``(S * A, S)`` of
            probabilities; every row must sum to 1 (tolerance 1e-8) and is rescaled to sum
            to 1 exactly. The MDP keeps its own copy.
        features: ``(S, d)`` state features or ``(S, A, d)`` state-action features.
        gamma: Discount factor. Must lie in [0, 1) unless ``horizon`` is given, in which
            case 1 is allowed.
        initial: Initial state distribution ``(S,)`` summing to 1, or a single start state.
        horizon: Episode length for finite-horizon problems, or None for infinite horizon.
        terminal: Terminal states as a boolean mask ``(S,)`` or a sequence of indices.
        true_weights: Optional planted reward weights ``(d,)`` (for synthetic worlds).
        grid_shape: Optional ``(rows, cols)`` when states are cells of a grid, row-major.
        name: Optional human-readable name.

    Raises:
        ValueError: If any argument is malformed; the message names the argument.
    """

    def __init__(
        self,
        transitions,
        features,
        *,
        gamma: float,
        initial,
        horizon: int | None = None,
        terminal=None,
        true_weights=None,
        grid_shape: tuple[int, int] | None = None,
        name: str | None = None,
    ) -> None:
        self.transitions, self.n_states, self.n_actions = _as_transition_matrix(transitions)
        self.features = _as_features(features, self.n_states, self.n_actions).copy()
        self.horizon = check_optional_size(
            horizon, "horizon", per_unit=self.n_states * self.n_actions
        )
        self.gamma = _as_gamma(gamma, finite_horizon=self.horizon is not None)
        self.initial = _as_initial(initial, self.n_states)
        self.terminal = _as_terminal(terminal, self.n_states)
        self.true_weights = None
        if true_weights is not None:
            w = as_float_array(true_weights, "true_weights", ndim=1)
            if w.shape[0] != self.n_features:
                raise ValueError(
                    f"true_weights: expected {self.n_features} weights (one per feature), "
                    f"got {w.shape[0]}"
                )
            self.true_weights = w
        self.grid_shape = _as_grid_shape(grid_shape, self.n_states)
        if name is not None and not isinstance(name, str):
            raise TypeError(f"name: expected a str or None, got {type(name).__name__}")
        self.name = name

    # ------------------------------------------------------------------ properties
    @property
    def n_features(self) -> int:
        """Number of reward features d."""
        return int(self.features.shape[-1])

    @property
    def state_action_features(self) -> bool:
        """True when features (and so linear rewards) depend on the action."""
        return self.features.ndim == 3

    @cached_property
    def backup_matrix(self) -> sp.csr_array:
        """Action-major continuation transitions ``(A * S, S)`` used by the planners.

        Row ``a * S + s`` holds P(. | s, a), except that rows of terminal states are zero
        (an episode ends there). The planners compute ``backup_matrix @ V`` and read the
        result as ``(A, S)``, so each action's values are contiguous in memory.
        """
        S, A = self.n_states, self.n_actions
        order = (np.arange(S)[None, :] * A + np.arange(A)[:, None]).ravel()
        matrix = sp.csr_array(self.transitions[order])
        if self.terminal.any():
            keep = np.tile(~self.terminal, A).astype(np.float64)
            matrix = sp.csr_array(sp.diags_array(keep) @ matrix)
            matrix.eliminate_zeros()
        return _compact_indices(matrix)

    @property
    def discounted_backup_matrix(self) -> sp.csr_array:
        """``gamma * backup_matrix``, so that a backup is one product.

        It is the backup matrix itself when gamma is 1, and kept otherwise (for the current
        gamma): scaling a large matrix costs as much as many backups.
        """
        kept = self.__dict__.get("_discounted")
        if kept is None or kept[0] != self.gamma:
            matrix = self.backup_matrix
            kept = self.__dict__["_discounted"] = (
                self.gamma, matrix if self.gamma == 1.0 else matrix * self.gamma
            )  # fmt: skip
        return kept[1]

    @cached_property
    def forward_matrix(self) -> sp.csr_array:
        """``(S, A * S)`` transpose of :attr:`backup_matrix`, for pushing visitation forward."""
        return _compact_indices(sp.csr_array(self.backup_matrix.T))

    @cached_property
    def state_major_forward_matrix(self) -> sp.csr_array:
        """:attr:`forward_matrix` with its columns in the order ``s * A + a`` of ``(S, A)``.

        It pushes state-major ``(S, A)`` visitation forward; each row keeps the entry order
        of :attr:`forward_matrix`, so the two give the same sums bit for bit.
        """
        F, S, A = self.forward_matrix, self.n_states, self.n_actions
        indices = (F.indices % S) * A + F.indices // S
        # copies: scipy sorts indices in place (for .max(), say), which would reorder shared data
        return sp.csr_array((F.data.copy(), indices, F.indptr.copy()), shape=F.shape)

    # ------------------------------------------------------------------ methods
    def reward(self, weights) -> np.ndarray:
        """Linear reward from weights.

        Args:
            weights: ``(d,)`` or a batch ``(n, d)``.

        Returns:
            ``(S,)`` / ``(n, S)`` for state features, ``(S, A)`` / ``(n, S, A)`` for
            state-action features.
        """
        w = as_float_array(weights, "weights", ndim=(1, 2))
        if w.shape[-1] != self.n_features:
            raise ValueError(
                f"weights: expected last dimension {self.n_features} (the number of features), "
                f"got shape {w.shape}"
            )
        reward = self.features @ w.T
        return np.moveaxis(reward, -1, 0) if w.ndim == 2 else reward

    def dense_transitions(self) -> np.ndarray:
        """Transitions as a dense ``(S, A, S)`` array (for small MDPs and inspection)."""
        return self.transitions.toarray().reshape(self.n_states, self.n_actions, self.n_states)

    def replace(self, **changes) -> TabularMDP:
        """Return a copy with some constructor arguments changed, e.g. ``replace(gamma=0.99)``."""
        arguments = {
            "transitions": self.transitions,
            "features": self.features,
            "gamma": self.gamma,
            "initial": self.initial,
            "horizon": self.horizon,
            "terminal": self.terminal,
            "true_weights": self.true_weights,
            "grid_shape": self.grid_shape,
            "name": self.name,
        }
        unknown = set(changes) - set(arguments)
        if unknown:
            raise TypeError(f"replace: unknown argument(s) {sorted(unknown)}")
        arguments.update(changes)
        transitions = arguments.pop("transitions")
        features = arguments.pop("features")
        return TabularMDP(transitions, features, **arguments)

    def __repr__(self) -> str:
        label = f"{self.name!r}, " if self.name else ""
        horizon = f", horizon={self.horizon}" if self.horizon is not None else ""
        return (
            f"TabularMDP({label}n_states={self.n_states}, n_actions={self.n_actions}, "
            f"n_features={self.n_features}, gamma={self.gamma}{horizon})"
        )


# ---------------------------------------------------------------------- validation helpers
def _as_transition_matrix(transitions) -> tuple[sp.csr_array, int, int]:
    if sp.issparse(transitions):
        if transitions.dtype.kind not in "biuf":
            raise TypeError(
                f"transitions: expected real probabilities, got a sparse matrix of dtype "
                f"{transitions.dtype}"
            )
        if transitions.ndim != 2:
            raise ValueError(f"transitions: expected a 2-D sparse matrix, got {transitions.ndim}-D")
        matrix = sp.csr_array(transitions, dtype=np.float64, copy=True)
        rows, n_states = matrix.shape
        if n_states == 0 or rows % n_states != 0:
            raise ValueError(
                "transitions: a sparse transition matrix must have shape (S * A, S), "
                f"got {matrix.shape}"
            )
        n_actions = rows // n_states
        matrix.sum_duplicates()
        check_finite(matrix.data, "transitions")
        if np.any(matrix.data < 0):
            row = int(np.searchsorted(matrix.indptr, np.argmax(matrix.data < 0), side="right") - 1)
            raise ValueError(
                f"transitions: probabilities must be non-negative; row for state "
                f"{row // n_actions}, action {row % n_actions} has a negative entry"
            )
    else:
        dense = as_float_array(transitions, "transitions", ndim=3)
        n_states, n_actions, n_next = dense.shape
        if n_next != n_states or n_states == 0 or n_actions == 0:
            raise ValueError(
                "transitions: a dense transition array must have shape (S, A, S), "
                f"got {dense.shape}"
            )
        if np.any(dense < 0):
            s, a, _ = np.argwhere(dense < 0)[0]
            raise ValueError(
                f"transitions: probabilities must be non-negative; P(. | state {s}, action {a}) "
                "has a negative entry"
            )
        matrix = sp.csr_array(dense.reshape(n_states * n_actions, n_states))
    matrix.eliminate_zeros()
    sums = np.asarray(matrix.sum(axis=1)).ravel()
    bad = np.abs(sums - 1.0) > PROBABILITY_ATOL
    if bad.any():
        row = int(np.argmax(bad))
        raise ValueError(
            f"transitions: each row P(. | s, a) must sum to 1 (tolerance {PROBABILITY_ATOL:g}); "
            f"state {row // n_actions}, action {row % n_actions} sums to {float(sums[row]):.12g}"
        )
    # rows within tolerance are rescaled to sum to 1 exactly (to rounding): the planners'
    # span-based stopping relies on T(V + c) = T V + gamma c, which needs stochastic rows
    matrix.data /= np.repeat(sums, np.diff(matrix.indptr))
    matrix.sort_indices()
    return matrix, int(n_states), int(n_actions)


def _as_features(features, n_states: int, n_actions: int) -> np.ndarray:
    phi = as_float_array(features, "features", ndim=(2, 3))
    if phi.shape[0] != n_states:
        raise ValueError(
            f"features: expected {n_states} rows (one per state) to match transitions, "
            f"got shape {phi.shape}"
        )
    if phi.ndim == 3 and phi.shape[1] != n_actions:
        raise ValueError(
            f"features: state-action features must have shape (S, A, d) = ({n_states}, "
            f"{n_actions}, d), got {phi.shape}"
        )
    return phi


def _as_gamma(gamma, *, finite_horizon: bool) -> float:
    if isinstance(gamma, bool) or not isinstance(gamma, (int, float, np.floating, np.integer)):
        raise TypeError(f"gamma: expected a number, got {type(gamma).__name__}")
    gamma = float(gamma)
    if finite_horizon:
        if not 0.0 <= gamma <= 1.0:
            raise ValueError(f"gamma: expected a value in [0, 1] for a finite horizon, got {gamma}")
    elif not 0.0 <= gamma < 1.0:
        raise ValueError(
            f"gamma: expected a value in [0, 1) for an infinite horizon (give a horizon to use "
            f"gamma = 1), got {gamma}"
        )
    return gamma


def _as_initial(initial, n_states: int) -> np.ndarray:
    if isinstance(initial, (int, np.integer)) and not isinstance(initial, bool):
        if not 0 <= initial < n_states:
            raise ValueError(f"initial: start state {initial} is outside [0, {n_states})")
        start = np.zeros(n_states)
        start[int(initial)] = 1.0
        return start
    p = as_float_array(initial, "initial", ndim=1)
    if p.shape[0] != n_states:
        raise ValueError(
            f"initial: expected a distribution over {n_states} states, got shape {p.shape}"
        )
    check_distribution(p, "initial")
    return p / p.sum()


def _compact_indices(matrix: sp.csr_array) -> sp.csr_array:
    """``matrix`` with 32-bit indices where they fit: the same products in less memory."""
    if matrix.indices.dtype == np.int32 or max(*matrix.shape, matrix.nnz) >= 2**31 - 1:
        return matrix
    return sp.csr_array(
        (matrix.data, matrix.indices.astype(np.int32), matrix.indptr.astype(np.int32)),
        shape=matrix.shape,
    )


def _as_terminal(terminal, n_states: int) -> np.ndarray:
    if terminal is None:
        return np.zeros(n_states, dtype=bool)
    try:
        array = np.asarray(terminal)
    except (TypeError, ValueError):
        raise ValueError(
            "terminal: expected a boolean mask (S,) or a sequence of state indices"
        ) from None
    if array.dtype == bool:
        if array.shape != (n_states,):
            raise ValueError(
                f"terminal: a boolean mask must have shape ({n_states},), got {array.shape}"
            )
        return array.copy()
    if array.size == 0:
        return np.zeros(n_states, dtype=bool)
    if not np.issubdtype(array.dtype, np.integer) or array.ndim != 1:
        raise ValueError("terminal: expected a boolean mask (S,) or a sequence of state indices")
    if array.min() < 0 or array.max() >= n_states:
        raise ValueError(
            f"terminal: state indices must lie in [0, {n_states}), got {array.tolist()}"
        )
    mask = np.zeros(n_states, dtype=bool)
    mask[array] = True
    return mask


def _as_grid_shape(grid_shape, n_states: int) -> tuple[int, int] | None:
    if grid_shape is None:
        return None
    if isinstance(grid_shape, (str, bytes)) or not hasattr(grid_shape, "__len__"):
        raise TypeError(f"grid_shape: expected (rows, cols), got {type(grid_shape).__name__}")
    if len(grid_shape) != 2:
        raise ValueError(f"grid_shape: expected (rows, cols), got {grid_shape!r}")
    rows, cols = (check_positive_int(v, "grid_shape") for v in grid_shape)
    if rows * cols != n_states:
        raise ValueError(f"grid_shape: {rows} x {cols} cells do not match {n_states} states")
    return rows, cols


def check_tabular_mdp(mdp, name: str = "mdp") -> TabularMDP:
    """``mdp`` if it is a :class:`TabularMDP`, else ``TypeError`` naming ``name``.

    (Not to be confused with :func:`rewardlearn.envs.check_mdp`, the conformance check.)
    """
    if not isinstance(mdp, TabularMDP):
        raise TypeError(f"{name}: expected a TabularMDP, got {type(mdp).__name__}")
    return mdp

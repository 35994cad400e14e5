"""Grid worlds: coloured-feature grids (as in the IRL literature) and a lava world."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp

from rewardlearn._validation import (
    as_float_array,
    as_rng,
    check_size,
    check_unit_interval,
)
from rewardlearn.envs.mdp import TabularMDP

__all__ = [
    "ACTION_NAMES",
    "DEFAULT_LAVA_LAYOUT",
    "feature_gridworld",
    "grid_transitions",
    "gridworld_from_layout",
    "lava_world",
]

ACTION_NAMES = ("up", "down", "left", "right", "stay")
"""Actions of every grid world, in index order."""

_MOVES = np.array([(-1, 0), (1, 0), (0, -1), (0, 1), (0, 0)])

_CELL_ENTRIES = len(_MOVES) * (len(_MOVES) + 1)
"""Entries per cell of the work arrays that :func:`grid_transitions` builds."""


def _grid_sides(rows, cols, name_rows: str, name_cols: str) -> tuple[int, int]:
    """Grid sides as ints, refused by name when the grid's arrays would be too large."""
    rows = check_size(rows, name_rows, per_unit=_CELL_ENTRIES)
    return rows, check_size(cols, name_cols, per_unit=_CELL_ENTRIES * rows)


DEFAULT_LAVA_LAYOUT = (
    "........",
    "..LLLL..",
    "..LLLL..",
    "S.LLLL.G",
    "..LLLL..",
    "........",
)
"""Start ``S`` on the left, goal ``G`` on the right, a lava pool ``L`` in between."""


def grid_transitions(rows: int, cols: int, slip: float = 0.0) -> sp.csr_array:
    """Transitions of a 4-connected grid with a stay action.

    With probability ``1 - slip`` the chosen action is executed; with probability ``slip``
    it is replaced by one drawn uniformly from all five actions. Moves off the grid leave
    the agent where it is. States are cells in row-major order.

    Args:
        rows: Number of grid rows.
        cols: Number of grid columns.
        slip: Probability in [0, 1] that the action is replaced by a random one.

    Returns:
        CSR array of shape ``(S * 5, S)`` with ``S = rows * cols``.
    """
    rows, cols = _grid_sides(rows, cols, "rows", "cols")
    slip = check_unit_interval(slip, "slip", "probability")
    n_states, n_actions = rows * cols, len(_MOVES)
    r, c = np.divmod(np.arange(n_states), cols)
    next_r = np.clip(r[:, None] + _MOVES[None, :, 0], 0, rows - 1)
    next_c = np.clip(c[:, None] + _MOVES[None, :, 1], 0, cols - 1)
    successor = next_r * cols + next_c  # (S, A): where each action leads
    row_index = np.arange(n_states * n_actions)
    # the intended move, then slip / A towards each action's successor
    row_ids = np.concatenate([row_index, np.repeat(row_index, n_actions)])
    col_ids = np.concatenate([successor.ravel(), np.repeat(successor, n_actions, axis=0).ravel()])
    values = np.concatenate(
        [np.full(row_index.size, 1.0 - slip), np.full(row_index.size * n_actions, slip / n_actions)]
    )
    keep = values > 0
    matrix = sp.coo_array(
        (values[keep], (row_ids[keep], col_ids[keep])), shape=(n_states * n_actions, n_states)
    )
    return sp.csr_array(matrix)


def _is_index(value) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _cell_index(cell, rows: int, cols: int, name: str) -> int:
    """A flat index, or a ``(row, col)`` pair, as a flat index; floats are refused."""
    if _is_index(cell):
        index = int(cell)
    else:
        if (
            isinstance(cell, (str, bytes))
            or not hasattr(cell, "__len__")
            or len(cell) != 2
            or not all(_is_index(v) for v in cell)
        ):
            raise ValueError(
                f"{name}: expected a flat cell index or a (row, col) pair of integers, got {cell!r}"
            )
        r, c = int(cell[0]), int(cell[1])
        if not (0 <= r < rows and 0 <= c < cols):
            raise ValueError(f"{name}: cell {(r, c)} is outside the {rows} x {cols} grid")
        index = r * cols + c
    if not 0 <= index < rows * cols:
        raise ValueError(f"{name}: state {index} is outside [0, {rows * cols})")
    return index


def _grid_size(size) -> tuple[int, int]:
    if _is_index(size):
        return _grid_sides(size, size, "size", "size")
    if isinstance(size, (str, bytes)) or not hasattr(size, "__len__") or len(size) != 2:
        raise ValueError(f"size: expected a side length or (rows, cols), got {size!r}")
    rows, cols = size
    return _grid_sides(rows, cols, "size", "size")


def feature_gridworld(
    size: int | tuple[int, int],
    n_features: int,
    *,
    slip: float = 0.0,
    gamma: float = 0.95,
    terminals: Sequence = (),
    horizon: int | None = None,
    rng=None,
) -> TabularMDP:
    """A grid whose every cell has one of ``n_features`` colours, with a planted reward.

    Each cell's feature vector is the one-hot code of its colour, drawn uniformly; the MDP's
    ``true_weights`` are a standard normal vector scaled to unit norm, so the reward of a cell
    is the weight of its colour (the "object world" family of Abbeel & Ng 2004 and
    Levine et al. 2011). The initial distribution is uniform over non-terminal cells.

    Args:
        size: Side length, or ``(rows, cols)``.
        n_features: Number of colours k (the feature dimension).
        slip: Probability that an action is replaced by a uniformly random one.
        gamma: Discount factor.
        terminals: Terminal cells, as flat indices or ``(row, col)`` pairs.
        horizon: Optional finite horizon.
        rng: Seed or ``numpy.random.Generator`` for colours and weights.

    Returns:
        A :class:`TabularMDP` with ``grid_shape`` and ``true_weights`` set.
    """
    rows, cols = _grid_size(size)
    n_states = rows * cols
    k = check_size(n_features, "n_features", per_unit=n_states)  # features are (S, k)
    generator = as_rng(rng)
    colours = generator.integers(k, size=n_states)
    features = np.zeros((n_states, k))
    features[np.arange(n_states), colours] = 1.0
    weights = generator.normal(size=k)
    weights /= np.linalg.norm(weights)
    if isinstance(terminals, (str, bytes)) or not hasattr(terminals, "__iter__"):
        raise TypeError(f"terminals: expected a sequence of cells, got {type(terminals).__name__}")
    terminal = np.zeros(n_states, dtype=bool)
    terminal[[_cell_index(t, rows, cols, "terminals") for t in terminals]] = True
    if terminal.all():
        raise ValueError("terminals: at least one cell must be non-terminal")
    initial = (~terminal) / np.count_nonzero(~terminal)
    return TabularMDP(
        grid_transitions(rows, cols, slip),
        features,
        gamma=gamma,
        initial=initial,
        horizon=horizon,
        terminal=terminal,
        true_weights=weights,
        grid_shape=(rows, cols),
        name=f"feature gridworld {rows}x{cols}, {k} colours",
    )


def gridworld_from_layout(
    layout: Sequence[str],
    legend: dict[str, int],
    weights,
    *,
    terminal_symbols: str = "",
    start_symbol: str | None = None,
    slip: float = 0.0,
    gamma: float = 0.95,
    horizon: int | None = None,
    name: str | None = None,
) -> TabularMDP:
    """Build a grid world from rows of symbols.

    Args:
        layout: Equal-length strings, one per grid row.
        legend: Map from symbol to feature index; each cell gets that one-hot feature.
        weights: Planted reward weights, one per feature (stored as ``true_weights``).
        terminal_symbols: Symbols whose cells are terminal.
        start_symbol: Symbol of the start cell(s); without one, the start is uniform over
            non-terminal cells.
        slip: Probability that an action is replaced by a uniformly random one.
        gamma: Discount factor.
        horizon: Optional finite horizon.
        name: Optional name.

    Returns:
        A :class:`TabularMDP` with ``grid_shape`` and ``true_weights`` set.
    """
    if isinstance(layout, (str, bytes)) or not hasattr(layout, "__iter__"):
        raise TypeError(f"layout: expected a sequence of strings, got {type(layout).__name__}")
    layout = list(layout)
    if not all(isinstance(row, str) for row in layout):
        raise TypeError("layout: expected a sequence of strings, one per grid row")
    if not layout or len({len(row) for row in layout}) != 1 or not layout[0]:
        raise ValueError("layout: expected non-empty rows of equal length")
    n_features = _check_legend(legend)
    for name, value in (("terminal_symbols", terminal_symbols), ("start_symbol", start_symbol)):
        if value is not None and not isinstance(value, str):
            raise TypeError(f"{name}: expected a str, got {type(value).__name__}")
    symbols = np.array([list(row) for row in layout])
    unknown = set(symbols.ravel()) - set(legend)
    if unknown:
        raise ValueError(
            f"layout: symbols {sorted(unknown)} are not in the legend {sorted(legend)}"
        )
    rows, cols = symbols.shape
    w = as_float_array(weights, "weights", ndim=1)
    if w.shape[0] != n_features:
        raise ValueError(f"weights: expected {n_features} weights for the legend, got {w.shape[0]}")
    flat = symbols.ravel()
    features = np.eye(n_features)[[legend[s] for s in flat]]
    terminal = np.isin(flat, list(terminal_symbols))
    if terminal.all():
        raise ValueError(
            f"layout: every cell is terminal (terminal_symbols {terminal_symbols!r}); at least "
            "one must be non-terminal"
        )
    if start_symbol is not None and np.any(flat == start_symbol):
        start = flat == start_symbol
    else:
        start = ~terminal
    return TabularMDP(
        grid_transitions(rows, cols, slip),
        features,
        gamma=gamma,
        initial=start / start.sum(),
        horizon=horizon,
        terminal=terminal,
        true_weights=w,
        grid_shape=(rows, cols),
        name=name,
    )


def _check_legend(legend) -> int:
    """The number of features a legend names; its values must be feature indices >= 0."""
    if not isinstance(legend, dict) or not legend:
        raise TypeError(
            f"legend: expected a non-empty dict from symbol to feature index, got {legend!r}"
        )
    for symbol, index in legend.items():
        if not isinstance(symbol, str) or len(symbol) != 1:
            raise ValueError(f"legend: expected one-character symbols, got {symbol!r}")
        if not _is_index(index) or index < 0:
            raise ValueError(
                f"legend: expected a non-negative integer feature index for {symbol!r}, got "
                f"{index!r}"
            )
    return max(int(v) for v in legend.values()) + 1


def lava_world(
    layout: Sequence[str] = DEFAULT_LAVA_LAYOUT,
    *,
    weights=(-0.1, -1.0, 1.0),
    slip: float = 0.0,
    gamma: float = 0.95,
    horizon: int | None = None,
) -> TabularMDP:
    """A grid with lava to avoid on the way to a terminal goal.

    Features are one-hot ``(ground, lava, goal)``; the start cell ``S`` counts as ground.
    The default weights, a small cost per step, a large cost for lava and a reward at the
    goal, are scaled to unit norm.

    Args:
        layout: Rows of ``.`` ground, ``L`` lava, ``G`` goal (terminal) and ``S`` start.
        weights: Reward weights for ``(ground, lava, goal)``.
        slip: Probability that an action is replaced by a uniformly random one.
        gamma: Discount factor.
        horizon: Optional finite horizon.

    Returns:
        A :class:`TabularMDP` with ``grid_shape`` and ``true_weights`` set.
    """
    w = as_float_array(weights, "weights", ndim=1)
    peak = float(np.max(np.abs(w), initial=0.0))
    if peak == 0:
        raise ValueError("weights: expected a non-zero weight vector")
    w = w / peak  # entries in [-1, 1] first, so that the norm cannot overflow
    return gridworld_from_layout(
        layout,
        {".": 0, "S": 0, "L": 1, "G": 2},
        w / np.linalg.norm(w),
        terminal_symbols="G",
        start_symbol="S",
        slip=slip,
        gamma=gamma,
        horizon=horizon,
        name="lava world",
    )

"""Pictures of grid worlds: heatmaps of rewards or values, and policy arrows.

Needs matplotlib (the ``cli`` extra). Figures are built with ``matplotlib.figure.Figure``,
so no GUI backend is involved and they work on headless machines.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rewardlearn.envs.gridworld import ACTION_NAMES
from rewardlearn.envs.mdp import TabularMDP

__all__ = ["plot_policy", "plot_reward_comparison", "plot_values", "save_figure"]


def _grid(mdp: TabularMDP) -> tuple[int, int]:
    if mdp.grid_shape is None:
        raise ValueError("mdp: plotting needs a grid world (an MDP with grid_shape)")
    if mdp.n_actions != len(ACTION_NAMES):
        raise ValueError(f"mdp: grid plots expect the {len(ACTION_NAMES)} grid actions")
    return mdp.grid_shape


def _new_axes(ax):
    if ax is not None:
        return ax.figure, ax
    from matplotlib.figure import Figure

    figure = Figure(figsize=(5.0, 4.2), layout="constrained")
    return figure, figure.add_subplot()


def plot_values(mdp: TabularMDP, values, *, ax=None, title: str = "", cmap: str = "viridis"):
    """Heatmap of a per-state quantity ``(S,)`` on the grid; terminal cells are outlined.

    Returns:
        The matplotlib ``Figure``.
    """
    rows, cols = _grid(mdp)
    figure, ax = _new_axes(ax)
    image = ax.imshow(np.asarray(values, dtype=float).reshape(rows, cols), cmap=cmap)
    figure.colorbar(image, ax=ax, shrink=0.85)
    for state in np.flatnonzero(mdp.terminal):
        r, c = divmod(int(state), cols)
        ax.add_patch(_square(r, c, edgecolor="white"))
    ax.set_title(title)
    ax.set_xticks([])
    ax.set_yticks([])
    return figure


def _square(r: int, c: int, **style):
    from matplotlib.patches import Rectangle

    return Rectangle((c - 0.5, r - 0.5), 1, 1, fill=False, linewidth=2, **style)


def plot_policy(mdp: TabularMDP, policy, *, values=None, ax=None, title: str = ""):
    """Arrows for a stationary policy ``(S, A)`` on the grid, over an optional heatmap.

    Each move's arrow is as long as its probability; the stay action is a dot whose size
    grows with its probability.

    Returns:
        The matplotlib ``Figure``.
    """
    rows, cols = _grid(mdp)
    pi = np.asarray(policy, dtype=float)
    if pi.shape != (mdp.n_states, mdp.n_actions):
        raise ValueError(
            f"policy: expected shape ({mdp.n_states}, {mdp.n_actions}), got {pi.shape}"
        )
    if values is not None:
        figure = plot_values(mdp, values, ax=ax, title=title, cmap="Greys")
        ax = figure.axes[0] if ax is None else ax
    else:
        figure, ax = _new_axes(ax)
        ax.set_xlim(-0.5, cols - 0.5)
        ax.set_ylim(rows - 0.5, -0.5)
        ax.set_aspect("equal")
        ax.set_title(title)
        ax.set_xticks([])
        ax.set_yticks([])
    r, c = np.divmod(np.arange(mdp.n_states), cols)
    # up, down, left, right in image coordinates (rows grow downwards)
    for action, (dr, dc) in enumerate(((-1, 0), (1, 0), (0, -1), (0, 1))):
        length = 0.45 * pi[:, action]
        show = length > 0.02
        ax.quiver(
            c[show], r[show], dc * length[show], dr * length[show],
            angles="xy", scale_units="xy", scale=1, color="tab:red", width=0.05 / cols,
        )  # fmt: skip
    stay = pi[:, 4]
    shown = stay > 0.02
    # marker area in points^2, scaled with the cell size so large grids stay readable
    ax.scatter(c[shown], r[shown], s=(60.0 / cols) ** 2 * stay[shown], color="tab:red")
    return figure


def plot_reward_comparison(mdp: TabularMDP, rewards: dict[str, np.ndarray]):
    """Heatmaps of several rewards side by side, each standardised.

    Rewards learned from behaviour are known only up to scale and shift, so each map shows
    ``(R - mean) / std`` on a common colour scale.

    Args:
        mdp: A grid world.
        rewards: Title to ``(S,)`` reward, e.g. ``{"true": R, "MaxEnt IRL": irl.reward_}``.

    Returns:
        The matplotlib ``Figure``.
    """
    from matplotlib.figure import Figure

    rows, cols = _grid(mdp)
    figure = Figure(figsize=(3.2 * len(rewards), 3.2), layout="constrained")
    axes = figure.subplots(1, len(rewards), squeeze=False)[0]
    for ax, (title, reward) in zip(axes, rewards.items(), strict=True):
        values = np.asarray(reward, dtype=float).reshape(rows, cols)
        spread = values.std()
        standardised = (values - values.mean()) / (spread if spread > 0 else 1.0)
        ax.imshow(standardised, cmap="viridis", vmin=-2.5, vmax=2.5)
        ax.set_title(title)
        ax.set_xticks([])
        ax.set_yticks([])
    return figure


def save_figure(figure, path: str | Path) -> Path:
    """Write ``figure`` as a PNG at 120 dpi and return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=120)
    return path

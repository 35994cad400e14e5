"""The pictures the commands write.

Grid heatmaps with labelled colour bars, and policies with a legend for their arrows and dots.
"""

from __future__ import annotations

__all__ = ["comparison_figure", "policy_figure", "values_figure"]

STANDARDISED = "standardised reward ((R - mean) / sd)"


def _label_colour_bars(figure, label: str) -> None:
    for ax in figure.axes:
        for image in ax.images:
            if image.colorbar is not None:
                image.colorbar.set_label(label)


def values_figure(mdp, values, *, title: str, label: str):
    """A heatmap of a per-state quantity whose colour bar says what it shows."""
    from rewardlearn import plotting

    figure = plotting.plot_values(mdp, values, title=title)
    _label_colour_bars(figure, label)
    return figure


def policy_figure(mdp, policy, *, values, title: str, value_label: str):
    """Policy arrows over a value heatmap, with a legend for the arrows and the dots."""
    from matplotlib.lines import Line2D

    from rewardlearn import plotting

    figure = plotting.plot_policy(mdp, policy, values=values, title=title)
    _label_colour_bars(figure, value_label)
    handles = [
        Line2D([], [], color="tab:red", marker=r"$\rightarrow$", markersize=14,
               linestyle="None", label="move: arrow length = probability"),
        Line2D([], [], color="tab:red", marker="o", markersize=7, linestyle="None",
               label="stay: dot size = probability"),
    ]  # fmt: skip
    figure.legend(handles=handles, loc="outside lower center", ncols=2, fontsize="small")
    return figure


def comparison_figure(mdp, rewards: dict):
    """Rewards side by side on one colour scale, with a colour bar that names the scale."""
    from rewardlearn import plotting

    figure = plotting.plot_reward_comparison(mdp, rewards)
    axes = list(figure.axes)
    figure.colorbar(axes[-1].images[0], ax=axes, shrink=0.85, label=STANDARDISED)
    return figure

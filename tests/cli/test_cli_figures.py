"""The PNGs the commands write label their colour bars and explain the policy's marks."""

import rewardlearn as rl
from rewardlearn.cli.figures import STANDARDISED, comparison_figure, policy_figure, values_figure


def _colour_bar_labels(figure) -> list[str]:
    return [image.colorbar.ax.get_ylabel() for ax in figure.axes for image in ax.images
            if image.colorbar is not None]  # fmt: skip


def test_heatmaps_and_the_policy_say_what_their_colours_and_marks_mean():
    mdp = rl.envs.make("FeatureGrid-5x5-v0")
    reward = mdp.reward(mdp.true_weights)
    optimal = rl.planning.value_iteration(mdp, reward)
    assert _colour_bar_labels(values_figure(mdp, reward, title="r", label="reward R(s)")) == [
        "reward R(s)"
    ]
    figure = policy_figure(mdp, optimal.policy, values=optimal.V, title="p", value_label="V*")
    assert _colour_bar_labels(figure) == ["V*"]
    (legend,) = figure.legends
    texts = [text.get_text() for text in legend.get_texts()]
    assert any("arrow" in text for text in texts) and any("dot" in text for text in texts)
    figure = comparison_figure(mdp, {"true": reward, "learned": -reward})
    colour_bars = [ax for ax in figure.axes if ax.get_ylabel() == STANDARDISED]
    assert len(colour_bars) == 1

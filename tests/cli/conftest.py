"""Files the command-line tests share: a feedback file of demonstrations, a study file."""

import numpy as np
import pytest

import rewardlearn as rl


@pytest.fixture
def demonstration_answers(tmp_path):
    """Three short demonstrations in ``gridworld`` as a feedback file, like an export."""
    from rewardlearn.feedback import Demonstration, save_feedback

    mdp = rl.envs.make("FeatureGrid-5x5-v0")
    optimal = rl.planning.value_iteration(mdp, mdp.reward(mdp.true_weights))
    expert = rl.planning.softmax_policy(optimal.Q, 5.0)
    demos = rl.data.rollouts(mdp, expert, 3, 8, rng=np.random.default_rng(0))
    path = tmp_path / "demonstrations.jsonl"
    save_feedback(path, [Demonstration(mdp, demos, beta=5.0)], metadata={"env": "gridworld"})
    return path


def one_line(text: str) -> str:
    """The only line of ``text`` (fails on none or several)."""
    lines = [line for line in text.splitlines() if line.strip()]
    assert len(lines) == 1, lines
    return lines[0]


@pytest.fixture
def single_line():
    """:func:`one_line`, for tests."""
    return one_line

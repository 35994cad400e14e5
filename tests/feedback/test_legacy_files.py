"""Files written in schema version 1 before feedback types described their own records."""

from pathlib import Path

import numpy as np

import rewardlearn as rl
from rewardlearn.feedback import feedback_metadata, load_feedback

DATA = Path(__file__).parent / "data" / "feedback_v1.jsonl"

TYPES = [
    "Choice", "Choice", "Comparison", "Comparison", "WeakComparison", "Ranking",
    "Demonstration", "Demonstration", "StateActionDemonstration", "EStop", "EStop", "Critique",
]  # fmt: skip


def test_a_version_1_file_loads_with_the_likelihoods_it_was_written_with():
    mdp = rl.envs.feature_gridworld(3, 3, gamma=0.9, rng=0)
    metadata = feedback_metadata(DATA)
    items = load_feedback(DATA, mdp=mdp)
    assert [type(item).__name__ for item in items] == TYPES
    W = np.array(metadata["W"])
    for item, expected in zip(items, metadata["log_likelihoods"], strict=True):
        if expected is None:  # an unanswered query
            assert item.chosen is None
        else:
            np.testing.assert_allclose(item.log_likelihood(W), expected, rtol=1e-10)
    assert items[3].model == "thurstone" and items[4].tie == 0.4
    assert items[6].horizon == 6 and items[8].tol == 1e-9 and items[10].stop is None

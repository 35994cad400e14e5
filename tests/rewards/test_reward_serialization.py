import json

import numpy as np
import pytest

from rewardlearn.rewards import (
    RewardNet,
    ShapedRewardNet,
    load_reward_model,
    make_ensemble,
    save_reward_model,
)


@pytest.mark.parametrize(
    "build",
    [
        lambda o, a: RewardNet(o, a, kind="transition", hidden=(8, 8), seed=1),
        lambda o, a: ShapedRewardNet(o, a, gamma=0.9, use_action=False, seed=2),
        lambda o, a: make_ensemble(o, a, 3, kind="state", seed=4),
        lambda o, a: make_ensemble(o, a, 2, shaped=True, seed=5),
    ],
)
def test_a_saved_model_predicts_the_same_after_loading(tmp_path, cartpole, build):
    model = build(cartpole.observation_space, cartpole.action_space)
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(50, 4)).astype(np.float32)
    model.train()
    model(obs, rng.integers(2, size=50), obs, np.zeros(50))  # moves the input statistics
    inputs = (obs, rng.integers(2, size=50), obs[::-1].copy(), rng.integers(2, size=50))
    folder = save_reward_model(model, tmp_path / "reward")
    description = json.loads((folder / "config.json").read_text())
    assert description["format_version"] == 1 and description["class"] == type(model).__name__
    loaded = load_reward_model(folder)
    assert type(loaded) is type(model)
    np.testing.assert_array_equal(loaded.predict(*inputs), model.predict(*inputs))


def test_loading_refuses_what_is_not_a_saved_model(tmp_path):
    with pytest.raises(ValueError, match=r"path: .* holds no config.json"):
        load_reward_model(tmp_path)
    with pytest.raises(TypeError, match="model"):
        save_reward_model("reward", tmp_path)
    (tmp_path / "config.json").write_text(json.dumps({"format_version": 99, "class": "RewardNet"}))
    with pytest.raises(ValueError, match="format version 99"):
        load_reward_model(tmp_path)

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rewardlearn as rl


def test_passes_the_gymnasium_checker():
    env = rl.envs.TabularEnv(rl.envs.lava_world(), horizon=20)
    check_env(env, skip_render_check=True)


def test_episode_returns_match_policy_evaluation():
    mdp = rl.envs.feature_gridworld(4, 3, slip=0.2, gamma=0.9, rng=0)
    R = mdp.reward(mdp.true_weights)
    policy = rl.planning.value_iteration(mdp, R).policy
    env = rl.envs.TabularEnv(mdp, horizon=60)
    rng = np.random.default_rng(0)
    returns = []
    for episode in range(400):
        state, _ = env.reset(seed=episode)
        total, discount, done = 0.0, 1.0, False
        while not done:
            action = int(rng.choice(5, p=policy[state]))
            state, reward, terminated, truncated, _ = env.step(action)
            total += discount * reward
            discount *= mdp.gamma
            done = terminated or truncated
        returns.append(total)
    expected = rl.metrics.expected_return(mdp, policy, R)
    assert np.mean(returns) == pytest.approx(expected, abs=4 * np.std(returns) / 20 + 0.9**60 * 2)


def test_terminal_step_ends_the_episode():
    mdp = rl.envs.gridworld_from_layout(
        ["G."], {".": 0, "G": 1}, [0.0, 1.0], terminal_symbols="G", start_symbol="G"
    )
    env = rl.envs.TabularEnv(mdp)
    env.reset(seed=0)
    state, reward, terminated, truncated, _ = env.step(4)
    assert (state, reward, terminated, truncated) == (0, 1.0, True, False)
    with pytest.raises(ValueError, match="action: expected an integer"):
        env.step(7)

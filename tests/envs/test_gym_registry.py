import subprocess
import sys
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import rewardlearn as rl
from rewardlearn.envs import gym_registry
from rewardlearn.envs.driver_env import DriverEnv
from rewardlearn.envs.gym_env import TabularEnv

WORLD_IDS = [f"rewardlearn/{spec.id}" for spec in rl.envs.registered()]
ALL_IDS = sorted([*WORLD_IDS, gym_registry.DRIVER_ID])


def test_every_world_and_the_driver_task_are_registered():
    assert gym_registry.gym_ids() == ALL_IDS
    assert "rewardlearn/FeatureGrid-8x8-v0" in ALL_IDS
    assert "rewardlearn/LavaWorld-v0" in ALL_IDS
    assert "rewardlearn/RandomMDP-1000x10-v0" in ALL_IDS
    assert gym_registry.register_gym_envs() == []  # a second call registers nothing twice


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_make_builds_the_world(env_id):
    env = gymnasium.make(env_id)
    assert env.spec.id == env_id
    if env_id == gym_registry.DRIVER_ID:
        assert isinstance(env.unwrapped, DriverEnv)
        assert env.spec.max_episode_steps == 50
    else:
        assert isinstance(env.unwrapped, TabularEnv)
        mdp = env.unwrapped.mdp
        assert mdp.name == env_id.removeprefix("rewardlearn/")
        assert env.observation_space.n == mdp.n_states
        assert env.action_space.n == mdp.n_actions
        reward = mdp.reward(mdp.true_weights)  # the planted reward, (S,) or (S, A)
        state, _ = env.reset(seed=0)
        for action in range(mdp.n_actions):
            env.reset(seed=0)
            paid = env.step(action)[1]
            assert paid == (reward[state] if reward.ndim == 1 else reward[state, action])
    env.close()


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_passes_the_gymnasium_and_stable_baselines3_checkers(env_id):
    kwargs = {"render_mode": "rgb_array"} if env_id == gym_registry.DRIVER_ID else {}
    env = gymnasium.make(env_id, **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any complaint of either checker fails the test
        check_env(env.unwrapped, skip_render_check=False)
        sb3_check_env(env.unwrapped, warn=True)
        sb3_check_env(env, warn=True)  # the wrappers gymnasium.make adds pass too
    env.close()


def _episode(env, seed, steps):
    observation, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    observations, rewards = [observation], []
    for _ in range(steps):
        observation, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        observations.append(observation)
        rewards.append(reward)
        if terminated or truncated:
            break
    return np.array(observations), np.array(rewards)


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_the_same_seed_gives_the_same_episode(env_id):
    first = _episode(gymnasium.make(env_id), 7, 60)
    second = _episode(gymnasium.make(env_id), 7, 60)
    for a, b in zip(first, second, strict=True):
        np.testing.assert_array_equal(a, b)


def test_other_seeds_give_other_episodes_in_a_random_world():
    firsts = {int(_episode(gymnasium.make("rewardlearn/FeatureGrid-8x8-v0"), s, 1)[0][0])
              for s in range(20)}  # fmt: skip
    assert len(firsts) > 5  # start states are uniform over the 64 cells


def test_discounted_worlds_are_truncated_where_the_discount_fades():
    env = gymnasium.make("rewardlearn/FeatureGrid-8x8-v0")
    assert env.unwrapped.horizon == gym_registry.discount_horizon(0.95) == 90
    assert 0.95**90 < 0.01 < 0.95**89
    _, rewards = _episode(env, 0, 1000)
    assert len(rewards) == 90
    assert gymnasium.make("rewardlearn/RandomMDP-1000x10-v0").unwrapped.horizon == 50
    assert gymnasium.make("rewardlearn/FeatureGrid-8x8-v0", horizon=12).unwrapped.horizon == 12
    assert gym_registry.discount_horizon(0.99) == 459
    assert gym_registry.discount_horizon(0.0) == 1


def test_make_passes_world_arguments_through():
    env = gymnasium.make("rewardlearn/FeatureGrid-8x8-v0", rng=3)
    expected = rl.envs.make("FeatureGrid-8x8-v0", rng=3)
    np.testing.assert_array_equal(env.unwrapped.mdp.true_weights, expected.true_weights)
    assert env.unwrapped.mdp.name == "FeatureGrid-8x8-v0(rng=3)"


def test_tabular_arguments_are_checked_by_name():
    with pytest.raises(ValueError, match="render_mode"):
        gymnasium.make("rewardlearn/LavaWorld-v0", render_mode="rgb_array")
    with pytest.raises(ValueError, match="horizon"):
        gym_registry.make_tabular_env("LavaWorld-v0", horizon=0)
    with pytest.raises(TypeError, match="name"):
        gym_registry.make_tabular_env(3)
    with pytest.raises(ValueError, match="id: unknown environment"):
        gym_registry.make_tabular_env("LavaWorld-v9")
    with pytest.raises(ValueError, match="gamma"):
        gym_registry.discount_horizon(1.0)
    with pytest.raises(TypeError, match="gamma"):
        gym_registry.discount_horizon("0.9")


def test_worlds_registered_later_join_on_the_next_call(monkeypatch):
    from rewardlearn.envs import registry

    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    monkeypatch.setattr(gymnasium.envs.registration, "registry", dict(gymnasium.registry))
    monkeypatch.setattr(gym_registry.gym, "registry", gymnasium.envs.registration.registry)
    rl.envs.register("TinyLava-v0", rl.envs.lava_world, kwargs={"gamma": 0.5})
    assert gym_registry.register_gym_envs() == ["rewardlearn/TinyLava-v0"]
    env = gymnasium.envs.registration.make("rewardlearn/TinyLava-v0")
    assert env.unwrapped.mdp.gamma == 0.5 and env.unwrapped.horizon == 7


def _run(code: str) -> str:
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr
    return result.stdout.strip()


def test_registration_needs_no_import_with_a_module_prefix():
    out = _run(
        "import sys, gymnasium;"
        "env = gymnasium.make('rewardlearn.envs.gym_registry:rewardlearn/Driver-v0');"
        "print(type(env.unwrapped).__name__, 'torch' in sys.modules)"
    )
    assert out == "DriverEnv False"


def test_importing_rewardlearn_after_gymnasium_registers_and_stays_light():
    out = _run(
        "import sys, gymnasium, rewardlearn;"
        "env = gymnasium.make('rewardlearn/FeatureGrid-5x5-v0');"
        "print(type(env.unwrapped).__name__, 'torch' in sys.modules)"
    )
    assert out == "TabularEnv False"


def test_the_plugin_entry_point_registers_as_gymnasium_before_1_0_would():
    # gymnasium 1.x reads no entry points; older releases load this one under its namespace
    out = _run(
        "from importlib.metadata import entry_points\n"
        "import gymnasium\n"
        "from gymnasium.envs.registration import namespace\n"
        "(plugin,) = [p for p in entry_points(group='gymnasium.envs') if p.name == 'rewardlearn']\n"
        "with namespace(plugin.name):\n"
        "    plugin.load()()\n"
        "print(sorted(k for k in gymnasium.registry if k.startswith('rewardlearn/'))[0])\n"
        "print(type(gymnasium.make('rewardlearn/Driver-v0').unwrapped).__name__)\n"
    )
    assert out.splitlines() == ["rewardlearn/Driver-v0", "DriverEnv"]

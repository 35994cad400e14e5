"""Short PPO runs on the registered environments beat a random policy on the true return."""

import time

import gymnasium
import numpy as np
import pytest

torch = pytest.importorskip("torch")
stable_baselines3 = pytest.importorskip("stable_baselines3")

import rewardlearn as rl  # noqa: E402
import rewardlearn.envs.gym_registry  # noqa: E402 - registers the environments


@pytest.fixture(autouse=True)
def _one_thread():
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def _driver_return(env, act) -> float:
    observation, _ = env.reset(seed=0)
    total, done = 0.0, False
    while not done:
        observation, reward, terminated, truncated, _ = env.step(act(observation))
        total += reward
        done = terminated or truncated
    return total


def test_ppo_beats_random_driving():
    env = gymnasium.make("rewardlearn/Driver-v0")
    env.action_space.seed(0)
    random_returns = [_driver_return(env, lambda _: env.action_space.sample()) for _ in range(30)]
    model = stable_baselines3.PPO(
        "MlpPolicy", env, n_steps=500, batch_size=100, learning_rate=1e-3, gamma=0.9,
        seed=0, device="cpu",
    )  # fmt: skip
    untrained = _driver_return(env, lambda o: model.predict(o, deterministic=True)[0])
    start = time.perf_counter()
    model.learn(20_000)
    seconds = time.perf_counter() - start
    trained = _driver_return(env, lambda o: model.predict(o, deterministic=True)[0])
    print(
        f"Driver-v0 PPO 20k steps in {seconds:.1f} s: random {np.mean(random_returns):.3f} "
        f"+- {np.std(random_returns):.3f}, untrained {untrained:.3f}, trained {trained:.3f}"
    )
    assert trained > np.mean(random_returns) + 2 * np.std(random_returns)
    assert trained > untrained + 0.2


def _policy_table(model, n_states: int) -> np.ndarray:
    """Action probabilities ``(S, A)`` of a PPO policy over Discrete states."""
    with torch.no_grad():
        observations, _ = model.policy.obs_to_tensor(np.arange(n_states))
        probs = model.policy.get_distribution(observations).distribution.probs.numpy()
    probs = probs.astype(float)
    return probs / probs.sum(axis=1, keepdims=True)


def test_ppo_beats_random_walking_on_a_small_grid():
    env = gymnasium.make("rewardlearn/FeatureGrid-5x5-v0")
    mdp = env.unwrapped.mdp
    reward = mdp.reward(mdp.true_weights)
    model = stable_baselines3.PPO(
        "MlpPolicy", env, n_steps=450, batch_size=90, learning_rate=1e-3, gamma=mdp.gamma,
        seed=0, device="cpu",
    )  # fmt: skip
    start = time.perf_counter()
    model.learn(10_000)
    seconds = time.perf_counter() - start

    def value(policy):  # exact expected discounted return from the initial distribution
        return float(rl.metrics.expected_return(mdp, policy, reward))

    uniform = value(np.full((mdp.n_states, mdp.n_actions), 1.0 / mdp.n_actions))
    optimal = value(rl.planning.value_iteration(mdp, reward).policy)
    trained = value(_policy_table(model, mdp.n_states))
    print(
        f"FeatureGrid-5x5-v0 PPO 10k steps in {seconds:.1f} s: uniform {uniform:.3f}, "
        f"trained {trained:.3f}, optimal {optimal:.3f}"
    )
    assert trained > uniform + 0.5 * (optimal - uniform)

"""T-REX on CartPole-v1: does the policy trained on the learned reward beat the best demo?

Brown, Goo, Nagarajan & Niekum (ICML 2019): the reward learned from a ranking extrapolates
past the best demonstration, so RL on it can do better than every demonstrator.

Demonstrations: a hand-written CartPole controller that balances for the full 500 steps,
mixed with uniformly random actions at rates ``--ladder`` (default 1.0, 0.75, 0.5,
``--per-level`` 3 episodes each), so every demonstration is poor; they are ranked by
their true return (the episode length). T-REX draws 2,000 pairs of 20-step snippets
(padded after a termination), fits an ensemble of three state-only reward networks (32x32,
5 epochs of batches of 64 at 1e-3), and PPO (the rl-baselines3-zoo CartPole settings, 8
envs) learns on the learned reward only, standardised by a running std, for
``--timesteps`` steps. The figure is the policy's mean true return over 20 deterministic
evaluation episodes, beside the best and mean demonstration returns and the learned
reward's Spearman rank correlation with the true return on 22 held-out episodes
(random-action rates 1.0 to 0.0). The wall time is the fit alone.

Measured (2 shared CPU cores, 50,000 PPO steps), with the reward anchored by
``absorbing_reward="auto"`` (``"lowest"`` here: the longer demonstrations rank higher):
seed 0, best demonstration 131, T-REX+PPO 124.0 (Spearman 0.967); seed 1, 353 against
115.8 (0.987); seed 2, 390 against 139.2 (0.990). Unanchored (``"none"``), before: 140.1
(0.833), 104.5 (0.899), 156.8 (0.980), and with 100,000 steps seed 0 fell to 17.0. The
anchoring made the learned reward rank episodes better, but the learned policy beat the
best demonstration on no seed of three here (on Hopper-v5 it did:
``benchmarks/deep_ranked_mujoco.py``).

Run: python benchmarks/deep_trex.py [--timesteps 50000] [--seeds 0 1 2]
     [--ladder 1.0 0.75 0.5] [--per-level 3]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
import torch
from scipy.stats import spearmanr

import rewardlearn as rl
from rewardlearn.algorithms import CARTPOLE_PPO
from rewardlearn.algorithms.trex import TREX

PPO_CARTPOLE = CARTPOLE_PPO


def expert(observation) -> int:
    x, x_dot, theta, theta_dot = observation
    return int(theta + 0.5 * theta_dot + 0.1 * x + 0.1 * x_dot > 0)


def ladder(epsilons, per_level: int, seed: int):
    env, rng = gym.make("CartPole-v1"), np.random.default_rng(seed)
    episodes = []
    for epsilon in epsilons:

        def act(observation, epsilon=epsilon):
            return int(rng.integers(2)) if rng.random() < epsilon else expert(observation)

        episodes += rl.data.gym_rollouts(env, act, per_level, rng=int(rng.integers(2**31)))
    return episodes


def evaluate(policy, n: int = 20) -> float:
    env = gym.make("CartPole-v1")
    episodes = rl.data.gym_rollouts(
        env, lambda o: int(policy.predict(o, deterministic=True)[0]), n, rng=10_000
    )
    return float(np.mean([e.rewards.sum() for e in episodes]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=int, default=50_000)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--ladder", type=float, nargs="+", default=[1.0, 0.75, 0.5])
    parser.add_argument("--per-level", type=int, default=3)
    arguments = parser.parse_args()
    torch.set_num_threads(1)
    held_out = ladder(np.linspace(1.0, 0.0, 11), 2, seed=99)
    held_returns = np.array([e.rewards.sum() for e in held_out])
    header = ("seed", "best demo", "mean demo", "T-REX+PPO", "spearman", "fit s")
    print(" ".join(f"{name:>9}" for name in header))
    for seed in arguments.seeds:
        demos = ladder(arguments.ladder, arguments.per_level, seed=seed)
        returns = np.array([d.rewards.sum() for d in demos])
        began = time.perf_counter()
        trex = TREX(
            n_pairs=2000, snippet_length=20, reward_hidden=(32, 32), reward_epochs=5,
            total_timesteps=arguments.timesteps, n_envs=8, learner_kwargs=PPO_CARTPOLE,
            random_state=seed,
        ).fit("CartPole-v1", demos, returns)  # fmt: skip
        seconds = time.perf_counter() - began
        rho = spearmanr(trex.predict_returns(held_out), held_returns)[0]
        print(
            f"{seed:>9} {returns.max():>9.1f} {returns.mean():>9.1f} "
            f"{evaluate(trex.policy_):>9.1f} {rho:>9.3f} {seconds:>9.1f}",
            flush=True,
        )


if __name__ == "__main__":
    main()

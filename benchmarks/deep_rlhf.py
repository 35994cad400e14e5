"""Preference RL on CartPole-v1: label efficiency by query selection, and its overhead.

For each label budget and query selection (random pairs, ensemble disagreement, mutual
information over the ensemble members), PreferenceRL with a Boltzmann teacher on the true
returns trains PPO (the rl-baselines3-zoo CartPole settings) for the same policy steps; the
figure is the trained policy's true return (10 deterministic episodes), mean over seeds.

Overhead, two ways (target <= 15%):

- inside the loop, from ``PreferenceRL.timings_``: reward-model training, replay-buffer
  relabelling and query selection together, as a fraction of the wall time of the SB3
  learner's ``learn`` calls in the same run (median over every run of the table);
- end to end: the wall time PreferenceRL spends beyond PPO trained alone (a separate run)
  on the same number of environment steps, as a fraction of PPO's. It also counts the
  segment rollouts, the simulated teacher and setup, so it bounds the first from above.

Run: python benchmarks/deep_rlhf.py [--labels 250 500 1000] [--seeds 3] [--timesteps 20000]
     [--reward-batch-size 64]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor

from rewardlearn.algorithms import CARTPOLE_PPO, PreferenceRL

PPO_SETTINGS = CARTPOLE_PPO
SELECTIONS = ("random", "disagreement", "mutual_information")
OVERHEAD_TARGET = 0.15


def true_return(model) -> float:
    """Mean true return of 10 deterministic CartPole episodes."""
    mean, _ = evaluate_policy(model, Monitor(gym.make("CartPole-v1")), n_eval_episodes=10,
                              deterministic=True)  # fmt: skip
    return float(mean)


def main() -> None:
    """Print the label-efficiency table and the overhead beside its target."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--labels", type=int, nargs="+", default=[250, 500, 1000])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--timesteps", type=int, default=20_000)
    parser.add_argument("--segment-length", type=int, default=50)
    parser.add_argument("--weight-decay", type=float, default=1e-2)
    parser.add_argument("--reward-batch-size", type=int, default=None,
                        help="labels per reward-training step (default: all of them)")  # fmt: skip
    arguments = parser.parse_args()
    torch.set_num_threads(1)  # small networks: one thread is fastest on a shared machine
    overheads, inside = [], []
    print(
        f"CartPole-v1, {arguments.timesteps} policy steps, {arguments.seeds} seed(s), "
        f"{arguments.segment_length}-step segments, weight decay {arguments.weight_decay}, "
        f"reward batch {arguments.reward_batch_size or 'all labels'}"
    )
    print(f"{'labels':>7} " + " ".join(f"{name:>20}" for name in SELECTIONS))
    for labels in arguments.labels:
        row = []
        for selection in SELECTIONS:
            returns = []
            for seed in range(arguments.seeds):
                start = time.perf_counter()
                learned = PreferenceRL(
                    n_labels=labels, n_rounds=5, total_timesteps=arguments.timesteps,
                    n_envs=8, query_selection=selection, learner_kwargs=PPO_SETTINGS,
                    segment_length=arguments.segment_length,
                    reward_weight_decay=arguments.weight_decay,
                    reward_batch_size=arguments.reward_batch_size, random_state=seed,
                ).fit("CartPole-v1")  # fmt: skip
                seconds = time.perf_counter() - start
                returns.append(true_return(learned.policy_))
                t = learned.timings_
                extra = t["reward_training"] + t["relabelling"] + t["queries"]
                inside.append(extra / t["policy"])
                if selection == "disagreement":
                    start = time.perf_counter()
                    venv = make_vec_env("CartPole-v1", n_envs=8, seed=seed)
                    PPO("MlpPolicy", venv, seed=seed, **PPO_SETTINGS).learn(learned.env_steps_)
                    alone = time.perf_counter() - start
                    overheads.append((seconds - alone) / alone)
            row.append(f"{np.mean(returns):8.1f} +- {np.std(returns):6.1f}")
        print(f"{labels:>7} " + " ".join(f"{cell:>20}" for cell in row))
    print(
        f"overhead inside the loop (reward training + relabelling + query selection): "
        f"{np.median(inside):.1%} of the learner's wall time (median of {len(inside)} runs, "
        f"range {min(inside):.1%} to {max(inside):.1%}; target <= {OVERHEAD_TARGET:.0%})"
    )
    overhead = float(np.median(overheads))
    print(f"end to end, beyond PPO alone on the same steps: {overhead:.0%} of PPO's wall time "
          f"(median of {len(overheads)} runs; target <= {OVERHEAD_TARGET:.0%})")  # fmt: skip


if __name__ == "__main__":
    main()

"""Train stable-baselines3 experts and cache them with 10-trajectory demonstrations.

Run: python benchmarks/train_experts.py [--tasks CartPole-v1 Pendulum-v1 ...] [--out DIR]
     [--gail-airl] [--mujoco-timesteps 500000]

For each task an expert (PPO for CartPole-v1 and the MuJoCo tasks, SAC for Pendulum-v1) is
trained, saved as ``DIR/<task>/expert.zip`` and rolled out deterministically for 10 episodes,
written as ``DIR/<task>/demos.json`` (``rl.data.save_trajectories``, readable with
``rl.data.load_trajectories``) with the expert's mean return in the metadata. A task whose
files exist is skipped. ``DIR`` defaults to ``.cache/experts`` (git-ignored).

The MuJoCo tasks (``HalfCheetah-v5``, ``Hopper-v5``; ``pip install "gymnasium[mujoco]"``)
get PPO with normalised observations and rewards (``VecNormalize``, its statistics saved as
``DIR/<task>/vecnormalize.pkl``; the demonstrations hold the raw observations) on a budget
of ``--mujoco-timesteps`` (default 500,000, about 5 minutes of one CPU core each): far
below the SAC experts of 1M steps that published imitation benchmarks use, so these experts
are weaker, and their returns are recorded in ``demos.json``.

``--gail-airl`` then runs the longer GAIL and AIRL variants on the cached CartPole-v1
demonstrations (the tests use a hand-written controller and short budgets) and prints the
return of each, of the expert, and of a fresh PPO trained on the AIRL reward.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import rewardlearn as rl
from rewardlearn.algorithms import CARTPOLE_PPO

# budgets and settings (rl-baselines3-zoo's for CartPole-v1 and Pendulum-v1; PPO's defaults
# of Schulman et al. 2017 for MuJoCo, in rollouts of 4 x 512 steps)
MUJOCO_PPO = {"n_steps": 512, "batch_size": 64, "n_epochs": 10, "gamma": 0.99,
              "gae_lambda": 0.95, "learning_rate": 3e-4, "ent_coef": 0.0}  # fmt: skip
EXPERTS = {
    "CartPole-v1": (
        "PPO",
        100_000,
        8,
        CARTPOLE_PPO,
    ),
    "Pendulum-v1": ("SAC", 20_000, 1, {"learning_rate": 1e-3}),
    "HalfCheetah-v5": ("PPO", 500_000, 4, MUJOCO_PPO),
    "Hopper-v5": ("PPO", 500_000, 4, MUJOCO_PPO),
}  # fmt: skip
NORMALISED = {"HalfCheetah-v5", "Hopper-v5"}  # trained on VecNormalize's observations


def train_expert(task: str, out: Path, timesteps: int | None = None) -> Path:
    """Train (or find) the expert of ``task`` and its demonstrations; the task's folder.

    Args:
        task: A key of ``EXPERTS``.
        out: The cache folder.
        timesteps: The expert's budget; by default that of ``EXPERTS``.
    """
    import gymnasium as gym
    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(1)

    folder = out / task
    if (folder / "expert.zip").exists() and (folder / "demos.json").exists():
        print(f"{task}: cached in {folder}")
        return folder
    algorithm, budget, n_envs, kwargs = EXPERTS[task]
    budget = budget if timesteps is None else timesteps
    start = time.perf_counter()
    venv = make_vec_env(task, n_envs=n_envs, seed=0)
    if task in NORMALISED:
        venv = VecNormalize(venv, gamma=kwargs.get("gamma", 0.99))
    model = getattr(sb3, algorithm)("MlpPolicy", venv, seed=0, device="cpu", **kwargs)
    model.learn(budget)
    folder.mkdir(parents=True, exist_ok=True)
    model.save(folder / "expert.zip")
    if task in NORMALISED:
        venv.save(str(folder / "vecnormalize.pkl"))
        venv.training = False
    env = gym.make(task)
    discrete = hasattr(env.action_space, "n")

    def act(observation):
        if task in NORMALISED:
            observation = venv.normalize_obs(observation)
        action = model.predict(observation, deterministic=True)[0]
        return int(action) if discrete else action

    demos = rl.data.gym_rollouts(env, act, 10, rng=0)
    expert_return = float(np.mean([d.rewards.sum() for d in demos]))
    rl.data.save_trajectories(
        folder / "demos.json",
        demos,
        metadata={
            "env": task,
            "algorithm": algorithm,
            "timesteps": budget,
            "return": expert_return,
            "vecnormalize": task in NORMALISED,
        },
    )
    print(
        f"{task}: {algorithm} expert, {budget} steps in {time.perf_counter() - start:.0f} s, "
        f"mean return of 10 demonstrations {expert_return:.1f}"
    )
    return folder


def adversarial_cartpole(folder: Path) -> None:
    """GAIL and AIRL on the cached CartPole-v1 demonstrations, at larger budgets."""
    import gymnasium as gym

    from rewardlearn.algorithms import AIRL, GAIL

    demos = rl.data.load_trajectories(folder / "demos.json")
    env = gym.make("CartPole-v1")
    kwargs = EXPERTS["CartPole-v1"][3]

    def mean_return(model) -> float:
        episodes = rl.data.gym_rollouts(
            env, lambda o: int(model.predict(o, deterministic=True)[0]), 20, rng=1
        )
        return float(np.mean([d.rewards.sum() for d in episodes]))

    print(f"expert: {np.mean([d.rewards.sum() for d in demos]):.1f}")
    variants = [
        (GAIL, {}),
        (AIRL, {"policy_reward": "logit"}),
        (AIRL, {"policy_reward": "softplus"}),
    ]
    for kind, extra in variants:
        start = time.perf_counter()
        fitted = kind(learner_kwargs=kwargs, total_timesteps=150_000, random_state=0, **extra)
        fitted.fit("CartPole-v1", demos)
        name = f"{kind.__name__}{extra or ''}"
        print(
            f"{name}: {mean_return(fitted.policy_):.1f} after 150000 steps "
            f"({time.perf_counter() - start:.0f} s)"
        )
        if kind is AIRL:
            start = time.perf_counter()
            fresh = fitted.retrain("CartPole-v1", total_timesteps=150_000, random_state=1)
            print(
                f"PPO on the reward of {name}: {mean_return(fresh):.1f} after 150000 steps "
                f"({time.perf_counter() - start:.0f} s)"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", nargs="+", default=["CartPole-v1", "Pendulum-v1"],
                        choices=sorted(EXPERTS))  # fmt: skip
    parser.add_argument("--out", type=Path, default=Path(".cache/experts"))
    parser.add_argument("--gail-airl", action="store_true")
    parser.add_argument("--mujoco-timesteps", type=int, default=None,
                        help="budget of the MuJoCo experts (default 500000)")  # fmt: skip
    args = parser.parse_args()
    folders = {
        task: train_expert(task, args.out, args.mujoco_timesteps if task in NORMALISED else None)
        for task in args.tasks
    }
    if args.gail_airl:
        folder = folders.get("CartPole-v1") or train_expert("CartPole-v1", args.out)
        adversarial_cartpole(folder)


if __name__ == "__main__":
    main()

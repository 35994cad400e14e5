"""Confidence-weighted imitation from mixed-quality demonstrations, against GAIL.

On CartPole-v1 (the default), 20 demonstrations: 20% from a hand-written linear controller
that balances the pole for all 500 steps, 80% from the same controller with a uniformly
random action at rate ``--noise`` (0.5: mean return about 150), with the rl-baselines3-zoo
CartPole PPO settings (8 envs x 32 steps a rollout). On ``--task Hopper-v5`` or
``HalfCheetah-v5``, the expert is the cached PPO expert of ``benchmarks/train_experts.py``
(``.cache/experts/<task>/``; run that first), and the other 80% either add Gaussian noise
of std ``--noise`` to its actions (clipped to the action box; ``--suboptimal noise``) or
come from an early checkpoint of another PPO run (``--suboptimal checkpoint``: the ladder
of ``benchmarks/deep_ranked_mujoco.py``, ``--checkpoint`` steps, 50,000 by default,
trained there if missing), and the learner and discriminator
settings are those of ``benchmarks/deep_imitation.py`` (PPO, 8 envs x 256 steps a rollout).
Each method gets the same demonstrations, the same learner and the same number of learner
steps:

- GAIL (Ho & Ermon 2016) on all the demonstrations, unweighted;
- 2IWIL and IC-GAIL (Wu et al. 2019) with confidence labels for 30% of the demonstrations
  (2 expert ones labelled 1, 4 noisy ones labelled 0);
- CAIL (Zhang et al. 2021) with a partial ranking: each of the 4 expert demonstrations
  ranked above each of 4 noisy ones (16 pairs; 12 noisy demonstrations unranked).

The figure is the normalised return ``(R - R_random) / (R_expert - R_random)`` of the
trained policy's mean true return ``R`` over 10 deterministic episodes (seeds 10000...),
``R_expert`` the mean return of the expert demonstrations (500 on CartPole) and
``R_random`` the mean of 10 episodes of random actions; also shown: the same for the policy
sampled rather than deterministic (its actions drawn from ``pi(a | s)``, torch seeded with
0), which shows the noise a policy imitated from the whole mixture keeps where its most
likely action is still the expert's; the learner's best round (mean true return of the
episodes it finished in that round while training), the wall time of the fit, and for
2IWIL and CAIL the AUC of their confidences of expert against noisy demonstrations (1 =
every expert one above every noisy one). Results vary from seed to seed at small budgets;
pass several ``--seeds``.

Measured on Hopper-v5 (2 shared CPU cores, 300,000 learner steps, seed 0, ``--suboptimal
checkpoint``: expert demonstrations 2,461.8, the others 455.3): normalised return
(deterministic / sampled) GAIL 0.50 / 0.41, 2IWIL 1.31 / 0.59 (confidence AUC 1.00),
IC-GAIL 0.51 / 0.40, CAIL 0.48 / 0.49 (AUC 0.88); fits 847, 721, 312 and 195 s under load.
With ``--suboptimal noise --noise 0.5`` (the others 577.7) GAIL alone reached 1.16 / 0.97:
zero-mean action noise leaves the mixture's mean action the expert's.

Run: python benchmarks/deep_confidence.py [--task CartPole-v1] [--timesteps 50000]
     [--seeds 0 1 2] [--noise 0.5] [--methods gail two_iwil ic_gail cail]
     python benchmarks/deep_confidence.py --task Hopper-v5 --timesteps 300000
         [--suboptimal noise|checkpoint] [--noise 0.5] [--checkpoint 50000]
"""

from __future__ import annotations

import argparse
import pickle
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

import rewardlearn as rl
from rewardlearn.algorithms import CARTPOLE_PPO
from rewardlearn.algorithms.cail import CAIL
from rewardlearn.algorithms.gail import GAIL
from rewardlearn.algorithms.ic_gail import ICGAIL
from rewardlearn.algorithms.two_iwil import TwoIWIL

PPO = CARTPOLE_PPO
MUJOCO = {  # benchmarks/deep_imitation.py's settings
    "n_envs": 8, "hidden": (32, 32), "disc_lr": 1e-3, "n_disc_updates_per_round": 4,
    "demo_batch_size": 128,
    "learner_kwargs": {"n_steps": 256, "batch_size": 64, "n_epochs": 10, "gamma": 0.99,
                       "gae_lambda": 0.95, "learning_rate": 3e-4, "ent_coef": 0.0},
}  # fmt: skip
METHODS = ("gail", "two_iwil", "ic_gail", "cail")
TASKS = ("CartPole-v1", "Hopper-v5", "HalfCheetah-v5")


def expert(observation) -> int:
    x, x_dot, theta, theta_dot = observation
    return int(theta + 0.5 * theta_dot + 0.1 * x + 0.1 * x_dot > 0)


def mujoco_expert(task: str, experts: Path):
    """The cached PPO expert of ``task`` as ``raw obs -> action`` (deterministic)."""
    import stable_baselines3 as sb3

    folder = experts / task
    if not (folder / "expert.zip").exists():
        raise SystemExit(f"no expert in {folder}: run benchmarks/train_experts.py --tasks {task}")
    model = sb3.PPO.load(folder / "expert.zip", device="cpu")
    with open(folder / "vecnormalize.pkl", "rb") as handle:
        normaliser = pickle.load(handle)
    return lambda observation: model.predict(normaliser.normalize_obs(observation), True)[0]


def mixed_demos(task: str, seed: int, args, n: int = 20, share: float = 0.2):
    """``n`` demonstrations, the first ``share`` of them the expert's, and their count."""
    env, rng, noise = gym.make(task), np.random.default_rng(seed), args.noise
    if task == "CartPole-v1":
        act = expert

        def noisy(observation):
            return int(rng.integers(2)) if rng.random() < noise else expert(observation)
    elif args.suboptimal == "checkpoint":
        from deep_ranked_mujoco import checkpoint_policy, train_ladder

        act, folder = mujoco_expert(task, args.experts), Path(args.ladders) / task
        train_ladder(task, [args.checkpoint], folder)
        noisy = checkpoint_policy(folder, args.checkpoint)
    else:
        act = mujoco_expert(task, args.experts)
        low, high = env.action_space.low, env.action_space.high

        def noisy(observation):
            return np.clip(act(observation) + noise * rng.normal(size=low.shape), low, high)

    k = round(n * share)
    demos = rl.data.gym_rollouts(env, act, k, rng=seed + 1)
    return demos + rl.data.gym_rollouts(env, noisy, n - k, rng=seed + 2), k


def evaluate(task: str, act, episodes: int = 10) -> float:
    env, returns = gym.make(task), []
    for i in range(episodes):
        observation, _ = env.reset(seed=10_000 + i)
        env.action_space.seed(10_000 + i)
        total, done = 0.0, False
        while not done:
            observation, reward, terminated, truncated, _ = env.step(act(observation, env))
            total, done = total + float(reward), terminated or truncated
        returns.append(total)
    return float(np.mean(returns))


def auc(positive, negative) -> float:
    positive, negative = np.asarray(positive)[:, None], np.asarray(negative)[None]
    return float(np.mean(positive > negative) + 0.5 * np.mean(positive == negative))


def run(task: str, method: str, demos, k: int, timesteps: int, seed: int):
    settings = {"learner_kwargs": PPO} if task == "CartPole-v1" else dict(MUJOCO)
    settings.update(total_timesteps=timesteps, random_state=seed)
    labels = {i: float(i < k) for i in (0, 1, k, k + 1, k + 2, k + 3)}
    start = time.perf_counter()
    if method == "gail":
        model, score = GAIL(**settings).fit(task, demos), None
    elif method == "two_iwil":
        model = TwoIWIL(**settings).fit(task, demos, labels)
        score = auc(model.demo_confidences_[:k], model.demo_confidences_[k:])
    elif method == "ic_gail":
        model, score = ICGAIL(**settings).fit(task, demos, labels), None
    else:
        ranking = [(i, j) for i in range(k) for j in range(k, 2 * k)]
        model = CAIL(**settings).fit(task, demos, ranking)
        score = auc(model.confidences_[:k], model.confidences_[k:])
    seconds = time.perf_counter() - start
    policy = model.policy_
    value = evaluate(task, lambda o, env: policy.predict(o, deterministic=True)[0])
    torch.manual_seed(0)
    sampled = evaluate(task, lambda o, env: policy.predict(o, deterministic=False)[0])
    return value, sampled, float(np.nanmax(model.history_["true_return"])), seconds, score


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="CartPole-v1", choices=TASKS)
    parser.add_argument("--experts", default=".cache/experts", type=Path)
    parser.add_argument("--suboptimal", default="noise", choices=["noise", "checkpoint"])
    parser.add_argument("--checkpoint", type=int, default=50_000)
    parser.add_argument("--ladders", default=".cache/ladders")
    parser.add_argument("--timesteps", type=int, default=50_000)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument(
        "--noise", type=float, default=0.5, help="random-action rate or action-noise std"
    )
    parser.add_argument("--methods", nargs="+", choices=METHODS, default=list(METHODS))
    args = parser.parse_args()
    torch.set_num_threads(1)
    random = evaluate(args.task, lambda o, env: env.action_space.sample())
    if args.suboptimal == "checkpoint" and args.task != "CartPole-v1":
        other = f"the others from the checkpoint at {args.checkpoint} steps"
    else:
        other = f"noise {args.noise}"
    print(f"{args.task}, {args.timesteps} learner steps, {other}, "
          f"R_random {random:.1f}")  # fmt: skip
    rows = {m: [] for m in args.methods}
    for seed in args.seeds:
        demos, k = mixed_demos(args.task, seed, args)
        returns = np.array([d.rewards.sum() for d in demos])
        top = returns[:k].mean()
        print(f"seed {seed}: demonstrations' mean return {returns.mean():.1f} (expert "
              f"{top:.1f}, noisy {returns[k:].mean():.1f}); R_expert {top:.1f}")  # fmt: skip
        for method in args.methods:
            value, sampled, best, seconds, score = run(
                args.task, method, demos, k, args.timesteps, seed
            )
            normalised = (value - random) / (top - random)
            rows[method].append((normalised, (sampled - random) / (top - random)))
            extra = "" if score is None else f"  confidence AUC {score:.2f}"
            print(f"  {method:9s} normalised {normalised:5.2f}  return {value:6.1f}  sampled "
                  f"{rows[method][-1][1]:5.2f} ({sampled:5.1f})  best round {best:6.1f}  "
                  f"fit {seconds:5.1f}s{extra}", flush=True)  # fmt: skip
    print("mean normalised return (deterministic / sampled): " + "  ".join(
        f"{m} {np.mean(v, axis=0)[0]:.2f} / {np.mean(v, axis=0)[1]:.2f}" for m, v in rows.items()
    ))  # fmt: skip


if __name__ == "__main__":
    main()

"""SSRR against T-REX, D-REX and AIRL: how well each learned reward tracks the true return.

Chen, Paleja & Gombolay (CoRL 2021), "Learning from suboptimal demonstration via
self-supervised reward regression", compare the correlation of learned and true returns
on trajectories of many qualities; their figures (the paper's, MuJoCo, not ours): SSRR
0.979 on HalfCheetah and 0.953 on Hopper, AIRL 0.913 and 0.864, with D-REX and T-REX below.

Here, on CartPole-v1 by default: the demonstrator is a hand-written controller that
balances for 500 steps, mixed with uniformly random actions at rate ``--demo-noise``
(default 0.4; ``--n-demos`` 10 episodes), so every method sees suboptimal demonstrations.
T-REX is given their true ranking (more than the others get); D-REX ranks its own
noise-injected BC rollouts by noise; SSRR runs AIRL (``--airl-timesteps``, PPO with the
rl-baselines3-zoo settings, GAIL's ``-log(1 - D)`` as the learner's reward, which CartPole
needs) and regresses a new reward onto the sigmoid of AIRL's returns against noise. The
AIRL column is that same AIRL's reward ``g`` (with its learned terminal constant). Each
reward scores 22 held-out episodes (random-action rates 1.0 to 0.0, two each) and the
table gives Pearson's and Spearman's correlation of the learned with the true return.

``--tasks Hopper-v5 HalfCheetah-v5`` uses the cached PPO experts of
``benchmarks/train_experts.py`` (``--experts`` folder; needs ``gymnasium[mujoco]``), with
random actions of the Box space at the same rates, and a 1,000-step horizon; these are far
longer runs (several minutes per task per method) and were not run for the figures below.

Measured (2 shared CPU cores, CartPole-v1, the defaults; Pearson / Spearman), with T-REX,
D-REX and SSRR anchoring their rewards by ``absorbing_reward="auto"`` (``"lowest"``:
longer episodes rank higher; the AIRL column is AIRL's own ``g``, unanchored):

    seed   T-REX          D-REX          SSRR           AIRL
    0      0.981 / 0.983  0.998 / 0.984  0.951 / 0.975  -0.979 / -0.961
    1      0.990 / 0.981  0.999 / 0.981  0.987 / 0.976  -0.967 / -0.951
    2      0.984 / 0.971  0.998 / 0.976  0.988 / 0.968  -0.947 / -0.899

Before the anchoring (the same runs unanchored): T-REX 0.157 / 0.030, -0.317 / -0.231,
0.442 / 0.321; D-REX 0.782 / 0.703, 0.915 / 0.935, 0.881 / 0.902; SSRR -0.975 / -0.970,
-0.988 / -0.978, -0.992 / -0.970. AIRL's ``g`` comes out about -1 per step in every state
with a terminal constant near 0 (the demonstrations fall too, so ending is not what tells
them apart), so its returns fall with episode length and, unanchored, SSRR regressed onto
that inverted curve. Anchored, the rollouts' AIRL returns fall with noise (Spearman -0.93
to -0.99 against noise) and SSRR ranks the held-out episodes as the paper's ordering
expects, though D-REX is as good here. Fits took 154-217 s (T-REX), 111-289 s (D-REX) and
25-127 s (SSRR, AIRL included) on a loaded machine.

"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from scipy.stats import pearsonr, spearmanr

import rewardlearn as rl
from rewardlearn.algorithms import CARTPOLE_PPO
from rewardlearn.algorithms.drex import DREX
from rewardlearn.algorithms.ssrr import SSRR
from rewardlearn.algorithms.trex import TREX

PPO_CARTPOLE = CARTPOLE_PPO
HELD_OUT_NOISE = np.linspace(1.0, 0.0, 11)
NOISE_SCHEDULE = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 1.0)


def cartpole_expert(observation) -> int:
    x, x_dot, theta, theta_dot = observation
    return int(theta + 0.5 * theta_dot + 0.1 * x + 0.1 * x_dot > 0)


def mujoco_expert(task: str, experts: Path):
    """The cached PPO expert of ``train_experts.py`` as ``obs -> action``."""
    import pickle

    import stable_baselines3 as sb3

    folder = experts / task
    if not (folder / "expert.zip").exists():
        raise SystemExit(f"{task}: no expert in {folder}; run benchmarks/train_experts.py first")
    model = sb3.PPO.load(folder / "expert.zip", device="cpu")
    with open(folder / "vecnormalize.pkl", "rb") as handle:
        normaliser = pickle.load(handle)

    def act(observation):
        return model.predict(normaliser.normalize_obs(observation), deterministic=True)[0]

    return act


def noisy(expert, space, epsilon: float, rng):
    def act(observation):
        if rng.random() < epsilon:
            return int(rng.integers(space.n)) if hasattr(space, "n") else space.sample()
        return expert(observation)

    return act


def episodes(env, expert, epsilons, per_level: int, seed: int, horizon):
    rng, out = np.random.default_rng(seed), []
    env.action_space.seed(seed)
    for epsilon in epsilons:
        act = noisy(expert, env.action_space, float(epsilon), rng)
        out += rl.data.gym_rollouts(
            env, act, per_level, horizon=horizon, rng=int(rng.integers(2**31))
        )
    return out


def correlations(predicted, truth) -> tuple[float, float]:
    return float(pearsonr(predicted, truth)[0]), float(spearmanr(predicted, truth)[0])


def run(task: str, seed: int, arguments) -> None:
    from rewardlearn.algorithms._trex_fit import predicted_returns

    cartpole = task == "CartPole-v1"
    env = gym.make(task)
    expert = cartpole_expert if cartpole else mujoco_expert(task, Path(arguments.experts))
    horizon = None if cartpole else 1000
    demos = episodes(env, expert, [arguments.demo_noise], arguments.n_demos, seed, horizon)
    held_out = episodes(env, expert, HELD_OUT_NOISE, 2, 1000 + seed, horizon)
    truth = np.array([e.rewards.sum() for e in held_out])
    demo_returns = np.array([d.rewards.sum() for d in demos])
    kind = "state" if cartpole else "state_action"
    reward = {"reward_hidden": (32, 32), "reward_epochs": 5, "reward_kind": kind}
    airl_kwargs = {"policy_reward": "softplus"}
    if cartpole:
        airl_kwargs["learner_kwargs"] = PPO_CARTPOLE
    results, seconds = {}, {}
    began = time.perf_counter()
    trex = TREX(n_pairs=2000, snippet_length=20, random_state=seed, **reward)
    trex.fit(env, demos, demo_returns)
    seconds["T-REX"] = time.perf_counter() - began
    results["T-REX"] = trex.predict_returns(held_out)
    began = time.perf_counter()
    drex = DREX(
        n_rollouts=4, bc_hidden=(32,), bc_epochs=20, n_pairs=2000, random_state=seed, **reward
    ).fit(env, demos)
    seconds["D-REX"] = time.perf_counter() - began
    results["D-REX"] = drex.predict_returns(held_out)
    began = time.perf_counter()
    ssrr = SSRR(
        airl_timesteps=arguments.airl_timesteps, airl_kwargs=airl_kwargs,
        noise_schedule=NOISE_SCHEDULE, n_rollouts=3, rollout_horizon=horizon,
        n_snippets=2000, random_state=seed, **reward,
    ).fit(env, demos)  # fmt: skip
    seconds["SSRR"] = time.perf_counter() - began
    results["SSRR"] = ssrr.predict_returns(held_out)
    results["AIRL"] = predicted_returns(ssrr.initial_reward_, held_out)
    seconds["AIRL"] = float("nan")  # fitted inside SSRR
    levels = ssrr.rollout_noise_.reshape(len(NOISE_SCHEDULE), -1)[:, 0]
    means = ssrr.noise_returns_.reshape(len(NOISE_SCHEDULE), -1).mean(axis=1)
    print(
        f"{task} seed {seed}: demonstrations' true returns {demo_returns.mean():.1f} mean, "
        f"{demo_returns.max():.1f} best; AIRL's returns of SSRR's rollouts against noise: "
        f"Spearman {spearmanr(levels, means)[0]:.3f}; sigmoid (c, k, x0, y0) = "
        f"{np.round(ssrr.curve_params_, 3).tolist()}"
    )
    print(f"{'method':>8} {'pearson':>8} {'spearman':>8} {'fit s':>7}")
    for name, predicted in results.items():
        pearson, spearman = correlations(predicted, truth)
        print(f"{name:>8} {pearson:>8.3f} {spearman:>8.3f} {seconds[name]:>7.1f}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", nargs="+", default=["CartPole-v1"])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--demo-noise", type=float, default=0.4)
    parser.add_argument("--n-demos", type=int, default=10)
    parser.add_argument("--airl-timesteps", type=int, default=20_000)
    parser.add_argument("--experts", default=".cache/experts")
    arguments = parser.parse_args()
    torch.set_num_threads(1)
    for task in arguments.tasks:
        if task not in ("CartPole-v1", "Hopper-v5", "HalfCheetah-v5"):
            parser.error(f"--tasks: expected CartPole-v1, Hopper-v5 or HalfCheetah-v5, got {task}")
        for seed in arguments.seeds:
            run(task, seed, arguments)


if __name__ == "__main__":
    main()

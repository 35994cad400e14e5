"""Deep imitation and preference learning on MuJoCo, beside the imitation library.

GAIL, AIRL, behavioural cloning (BC) and preference RL (RLHF) of rewardlearn and of
imitation (HumanCompatibleAI) on Hopper and HalfCheetah, on the same machine, from the same
experts and the same 10 demonstrations (``benchmarks/train_experts.py``, cached in
``.cache/experts/<task>/``), with the same label budget (1,000 comparisons of 25-step
segments answered by a Boltzmann teacher, beta 1, on their true returns) and the same
number of learner steps. The figure is the normalised return, ``(R - R_random) /
(R_expert - R_random)``, of the trained policy's mean true return ``R`` over 10
deterministic evaluation episodes (seeds 10000..10009), with ``R_expert`` the mean return of
the demonstrations and ``R_random`` that of 10 episodes of uniformly random actions, and the
wall time per 1,000 environment steps of each fit (the fit alone: no start-up, no
evaluation). The target is imitation's published mean normalised return on its seals
benchmark (up to 10M steps): GAIL 0.94, AIRL 0.79, BC 0.93, DAgger 0.99; the baseline is
imitation measured here in the same run.

Both sides share one setting (``SETTINGS``): PPO learners (8 envs x 256 steps a rollout,
batch 64, 10 epochs, learning rate 3e-4, no entropy bonus), discriminators of two hidden
layers of 32 with input standardisation, Adam 1e-3, 4 updates of 128 expert and 128 learner
transitions per rollout; BC on 64x64 networks, 40 epochs of batches of 64 at 3e-3; RLHF
with one reward net of the state (32x32), random pairs, 5 rounds, 30 full-batch Adam steps
a round at 3e-3, segments cut from the learner's own episodes, the reward standardised for
the learner; after the table, rewardlearn's RLHF overhead: reward training, relabelling and
query selection as a share of the SB3 learner's wall time in the same fit (target 15%).
What the libraries do differently: imitation runs on gymnasium 0.29 and
stable-baselines3 2.2, which have no ``-v5`` MuJoCo tasks, so it gets ``Hopper-v4`` and
``HalfCheetah-v4`` (the same MuJoCo models, 11- and 17-dimensional observations; the v5
demonstrations are used as they are); imitation's AIRL trains its learner on ``f`` alone
where rewardlearn's gives it ``f - log pi``; imitation's BC maximises a Gaussian likelihood
with an entropy bonus where rewardlearn's minimises the squared error of the mean action;
imitation's RLHF spreads labels by its hyperbolic schedule after 10% up front where
rewardlearn's asks ``1/(k+1)`` shares per round. imitation's algorithms are built for the
fixed-horizon tasks of seals; these gymnasium tasks end an episode when Hopper falls, so its
trainers run with ``allow_variable_horizon=True``, and its preference comparisons stop with
an error (reported in the table) when no episode of a round is as long as a segment.

imitation lives in its own environment (it pins gymnasium ~0.29), run as a subprocess
(``benchmarks/imitation_side.py``); make it with ``python -m venv /work/imitation-venv``,
then ``pip install torch==2.13.0`` (a CPU build), ``pip install imitation
"gymnasium[mujoco]==0.29.*"``. rewardlearn's side needs ``pip install "gymnasium[mujoco]"``
in its own environment. Without the imitation python that side is skipped with a message.

Run: python benchmarks/deep_imitation.py [--tasks Hopper-v5 HalfCheetah-v5]
     [--methods gail airl bc rlhf] [--timesteps 300000] [--seed 0]
     [--imitation-python /work/imitation-venv/bin/python] [--experts .cache/experts]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

import rewardlearn as rl
from rewardlearn.algorithms import AIRL, GAIL, NeuralBehavioralCloning, PreferenceRL

SETTINGS = {
    "n_envs": 8,
    "ppo": {"n_steps": 256, "batch_size": 64, "n_epochs": 10, "gamma": 0.99, "gae_lambda": 0.95,
            "learning_rate": 3e-4, "ent_coef": 0.0},
    "disc_hidden": [32, 32],
    "disc_lr": 1e-3,
    "n_disc_updates_per_round": 4,
    "demo_batch_size": 128,
    "bc": {"hidden": [64, 64], "lr": 3e-3, "epochs": 40, "batch_size": 64},
    "rlhf": {"n_labels": 1000, "segment_length": 25, "n_rounds": 5, "reward_hidden": [32, 32],
             "reward_steps": 30, "reward_lr": 3e-3, "teacher_beta": 1.0},
    "eval_episodes": 10,
}  # fmt: skip
PUBLISHED = {"gail": 0.94, "airl": 0.79, "bc": 0.93, "dagger": 0.99}  # imitation, seals
IMITATION_TASK = {"Hopper-v5": "Hopper-v4", "HalfCheetah-v5": "HalfCheetah-v4"}
METHODS = ("gail", "airl", "bc", "rlhf")


def evaluate(task: str, act, episodes: int) -> list[float]:
    """True returns of ``act(observation, env)``, one episode per seed 10000, 10001..."""
    env = gym.make(task)
    returns = []
    for i in range(episodes):
        observation, _ = env.reset(seed=10_000 + i)
        env.action_space.seed(10_000 + i)
        total, done = 0.0, False
        while not done:
            observation, reward, terminated, truncated, _ = env.step(act(observation, env))
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
    return returns


def write_demos(demos, path: Path) -> None:
    """The demonstrations as an ``.npz`` that ``imitation_side.py`` reads without rewardlearn."""
    arrays = {"terminated": np.array([d.terminated for d in demos])}
    for i, d in enumerate(demos):
        arrays[f"obs_{i}"], arrays[f"acts_{i}"] = np.asarray(d.states), np.asarray(d.actions)
    np.savez(path, **arrays)


def rewardlearn_side(method: str, task: str, demos, timesteps: int, seed: int) -> dict:
    """Fit one rewardlearn method; its evaluation returns, env steps and fit seconds."""
    s = SETTINGS
    adversarial = {
        "learner": "ppo", "learner_kwargs": s["ppo"], "total_timesteps": timesteps,
        "n_envs": s["n_envs"], "hidden": s["disc_hidden"], "disc_lr": s["disc_lr"],
        "n_disc_updates_per_round": s["n_disc_updates_per_round"],
        "demo_batch_size": s["demo_batch_size"], "random_state": seed,
    }  # fmt: skip
    start = time.perf_counter()
    if method == "bc":
        b = s["bc"]
        model = NeuralBehavioralCloning(hidden=b["hidden"], lr=b["lr"], epochs=b["epochs"],
                                        batch_size=b["batch_size"], random_state=seed)  # fmt: skip
        model.fit(gym.make(task), demos)
        steps = 0

        def act(observation, _):
            return model.act(observation)
    else:
        if method == "rlhf":
            p = s["rlhf"]
            fitted = PreferenceRL(
                learner="ppo", n_labels=p["n_labels"], segment_length=p["segment_length"],
                ensemble_size=1, query_selection="random", total_timesteps=timesteps,
                n_rounds=p["n_rounds"], segment_source="training",
                teacher_beta=p["teacher_beta"], reward_kind="state",
                reward_hidden=p["reward_hidden"], reward_steps=p["reward_steps"],
                reward_lr=p["reward_lr"], normalize_reward=True, n_envs=s["n_envs"],
                learner_kwargs=s["ppo"], random_state=seed,
            ).fit(task)  # fmt: skip
            steps = fitted.env_steps_
            t = fitted.timings_
            overhead = (t["reward_training"] + t["relabelling"] + t["queries"]) / t["policy"]
        else:
            fitted = (GAIL if method == "gail" else AIRL)(**adversarial).fit(task, demos)
            steps = fitted.policy_.num_timesteps
        policy = fitted.policy_

        def act(observation, _):
            return policy.predict(observation, deterministic=True)[0]

    seconds = time.perf_counter() - start
    returns = evaluate(task, act, s["eval_episodes"])
    result = {"return": float(np.mean(returns)), "returns": returns, "env_steps": int(steps),
              "seconds": seconds}  # fmt: skip
    if method == "rlhf":
        result["overhead"] = overhead
    return result


def imitation_side(python: str, method: str, task: str, demos: Path, timesteps: int, seed: int):
    """One method of the imitation library in its own environment; ``{"error"}`` if it failed."""
    command = [python, str(Path(__file__).with_name("imitation_side.py")), "--task",
               IMITATION_TASK[task], "--demos", str(demos), "--method", method, "--timesteps",
               str(timesteps), "--seed", str(seed), "--settings", json.dumps(SETTINGS)]  # fmt: skip
    env = dict(os.environ, OMP_NUM_THREADS="1", PYTHONWARNINGS="ignore")
    done = subprocess.run(command, capture_output=True, text=True, env=env, check=False)
    lines = [line for line in done.stdout.splitlines() if line.startswith("{")]
    if done.returncode or not lines:
        errors = [line for line in done.stderr.splitlines() if "Error" in line] or ["no result"]
        print(f"  imitation {method} failed (exit {done.returncode}): {errors[-1]}")
        return {"error": errors[-1]}
    return json.loads(lines[-1])


def normalised(value: float, random: float, expert: float) -> float:
    """``(value - random) / (expert - random)``."""
    return (value - random) / (expert - random)


def row(task, method, library, result, random, expert) -> str:
    """One line of the table (or the error of a fit that failed)."""
    if "error" in result:
        return f"{task:<15} {method:<5} {library:<11} failed: {result['error']}"
    per_k = (f"{1000 * result['seconds'] / result['env_steps']:9.3f}" if result["env_steps"]
             else f"{'-':>9}")  # fmt: skip
    score = normalised(result["return"], random, expert)
    return (f"{task:<15} {method:<5} {library:<11} {score:6.2f} {result['return']:9.1f}"
            f" {result['env_steps']:9d} {per_k} {result['seconds']:8.1f}"
            f" {PUBLISHED.get(method, '-'):>9}")  # fmt: skip


def main() -> None:
    """Fit every method of both libraries on each task and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", nargs="+", default=["Hopper-v5", "HalfCheetah-v5"],
                        choices=sorted(IMITATION_TASK))  # fmt: skip
    parser.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS)
    parser.add_argument("--timesteps", type=int, default=300_000,
                        help="learner steps of GAIL, AIRL and RLHF (both libraries)")  # fmt: skip
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--imitation-python", default="/work/imitation-venv/bin/python")
    parser.add_argument("--experts", type=Path, default=Path(".cache/experts"))
    args = parser.parse_args()
    torch.set_num_threads(1)  # small networks: one thread is fastest on a shared machine
    has_imitation = Path(args.imitation_python).exists()
    if not has_imitation:
        print(f"no imitation python at {args.imitation_python}: its side is skipped "
              "(see this script's docstring to make one)")  # fmt: skip
    lines, overheads = [], []
    for task in args.tasks:
        folder = args.experts / task
        if not (folder / "demos.json").exists():
            print(f"{task}: no demonstrations in {folder}; run benchmarks/train_experts.py "
                  f"--tasks {task}")  # fmt: skip
            continue
        demos = rl.data.load_trajectories(folder / "demos.json")
        meta = json.loads((folder / "demos.json").read_text()).get("metadata", {})
        expert = float(np.mean([d.rewards.sum() for d in demos]))
        random = float(np.mean(evaluate(task, lambda _, env: env.action_space.sample(),
                                        SETTINGS["eval_episodes"])))  # fmt: skip
        print(f"{task}: expert {expert:.1f} ({meta.get('algorithm')}, {meta.get('timesteps')} "
              f"steps), random {random:.1f}; {len(demos)} demonstrations, "
              f"{sum(len(d.actions) for d in demos)} steps")  # fmt: skip
        demo_file = Path(tempfile.mkdtemp()) / "demos.npz"
        write_demos(demos, demo_file)
        if has_imitation:
            check = imitation_side(args.imitation_python, "random", task, demo_file, 0, args.seed)
            if "error" not in check:
                print(f"  random policy on {IMITATION_TASK[task]} (imitation's env): "
                      f"{check['return']:.1f}")  # fmt: skip
        for method in args.methods:
            ours = rewardlearn_side(method, task, demos, args.timesteps, args.seed)
            lines.append(row(task, method, "rewardlearn", ours, random, expert))
            print(lines[-1], flush=True)
            if "overhead" in ours:
                overheads.append(f"{task}: {ours['overhead']:.1%}")
            if has_imitation:
                theirs = imitation_side(args.imitation_python, method, task, demo_file,
                                        args.timesteps, args.seed)  # fmt: skip
                lines.append(row(task, method, "imitation", theirs, random, expert))
                print(lines[-1], flush=True)
    print(f"\n{'task':<15} {'meth':<5} {'library':<11} {'norm':>6} {'return':>9} {'steps':>9} "
          f"{'s/1k st':>9} {'fit s':>8} {'published':>9}")  # fmt: skip
    print("\n".join(lines))
    if overheads:
        print(
            "rewardlearn RLHF overhead (reward training + relabelling + query selection, "
            f"share of the learner's wall time; target <= 15%): {', '.join(overheads)}"
        )
    names = {"gail": "GAIL", "airl": "AIRL", "bc": "BC", "dagger": "DAgger"}
    published = ", ".join(f"{names[k]} {v:.2f}" for k, v in PUBLISHED.items())
    print(f"target, imitation's published mean normalised return on seals (up to 10M steps): "
          f"{published}; here {args.timesteps} learner steps, seed {args.seed}")  # fmt: skip


if __name__ == "__main__":
    main()

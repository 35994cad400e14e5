"""The imitation library's side of ``benchmarks/deep_imitation.py``: one method, one JSON line.

Run by the python of a separate environment that holds ``imitation`` (gymnasium 0.29,
stable-baselines3 2.2), never by rewardlearn's: it imports neither rewardlearn nor
anything of this repository. ``deep_imitation.py`` starts it once per method with the
demonstrations as an ``.npz`` (``obs_i`` ``(T, d)``, ``acts_i`` ``(T, k)`` and
``terminated`` ``(n,)``, the format ``deep_imitation.write_demos`` writes) and the shared
settings as JSON, and reads the last line it prints: ``{"method", "return", "returns",
"env_steps", "seconds"}``. ``--method random`` gives the random policy's return.

Run: python benchmarks/imitation_side.py --task Hopper-v4 --demos DEMOS.npz --method gail
     --timesteps 100000 --settings '{...}' [--seed 0]

``--mce MDP.npz [--repeat N]`` instead times ``imitation``'s tabular finite-horizon planner,
``mce_partition_fh`` + ``mce_occupancy_measures``, on the MDP that ``benchmarks/planning.py``
writes (``transitions`` ``(S, A, S)``, ``reward`` ``(S,)``, ``initial``, ``horizon``) and
prints ``{"seconds", "policy"}``: the best time and the step-0 policy ``(S, A)``.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time

import gymnasium as gym
import numpy as np
import torch


class StepCounter(gym.Wrapper):
    """Counts the environment steps of all its instances (``StepCounter.steps``)."""

    steps = 0

    def step(self, action):
        """One step of the wrapped env, counted."""
        StepCounter.steps += 1
        return self.env.step(action)


def make_venv(task: str, n_envs: int, seed: int):
    """``n_envs`` counted copies of ``task`` in a ``DummyVecEnv``, seeded."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    venv = DummyVecEnv([lambda: StepCounter(gym.make(task))] * n_envs)
    venv.seed(seed)
    return venv


def trajectories(path: str) -> list:
    """The demonstrations as imitation ``Trajectory`` objects.

    A terminated episode keeps every action (its last observation repeated as the unused
    terminal one); a truncated one loses its last action, whose next observation was not
    recorded: the same transitions as rewardlearn's ``transitions``.
    """
    from imitation.data.types import Trajectory

    data = np.load(path)
    result = []
    for i, terminated in enumerate(data["terminated"]):
        obs = data[f"obs_{i}"].astype(np.float32)
        acts = data[f"acts_{i}"].astype(np.float32)
        if terminated:
            obs = np.concatenate([obs, obs[-1:]])
        else:
            acts = acts[:-1]
        result.append(Trajectory(obs=obs, acts=acts, infos=None, terminal=bool(terminated)))
    return result


def evaluate(task: str, act, episodes: int) -> list[float]:
    """True returns of ``episodes`` episodes of ``act(observation)``, seeded 10000, 10001..."""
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


def ppo(venv, settings: dict, seed: int):
    """The shared PPO learner on ``venv``."""
    from stable_baselines3 import PPO

    return PPO("MlpPolicy", venv, seed=seed, device="cpu", verbose=0, **settings["ppo"])


def adversarial(method: str, task: str, demos: list, settings: dict, timesteps: int, seed: int):
    """GAIL or AIRL of imitation with the shared discriminator settings; the learner."""
    from imitation.algorithms.adversarial.airl import AIRL
    from imitation.algorithms.adversarial.gail import GAIL
    from imitation.rewards.reward_nets import BasicRewardNet, BasicShapedRewardNet
    from imitation.util import logger
    from imitation.util.networks import RunningNorm

    venv = make_venv(task, settings["n_envs"], seed)
    learner = ppo(venv, settings, seed)
    hidden = tuple(settings["disc_hidden"])
    if method == "gail":
        net = BasicRewardNet(venv.observation_space, venv.action_space, hid_sizes=hidden,
                             normalize_input_layer=RunningNorm)  # fmt: skip
    else:  # AIRL: g(s) + gamma h(s') - h(s), state-only g as rewardlearn's default
        net = BasicShapedRewardNet(
            venv.observation_space, venv.action_space, use_action=False,
            reward_hid_sizes=hidden, potential_hid_sizes=hidden,
            discount_factor=settings["ppo"]["gamma"], normalize_input_layer=RunningNorm,
        )  # fmt: skip
    folder = tempfile.mkdtemp()
    trainer = (GAIL if method == "gail" else AIRL)(
        demonstrations=demos,
        demo_batch_size=settings["demo_batch_size"],
        n_disc_updates_per_round=settings["n_disc_updates_per_round"],
        venv=venv,
        gen_algo=learner,
        reward_net=net,
        disc_opt_kwargs={"lr": settings["disc_lr"]},
        log_dir=folder,
        custom_logger=logger.configure(folder, format_strs=[]),
        allow_variable_horizon=True,
    )
    trainer.train(timesteps)
    return learner


def behavioural_cloning(task: str, demos: list, settings: dict, seed: int):
    """The imitation library's BC, with rewardlearn's width, epochs, batch and rate."""
    from imitation.algorithms import bc
    from imitation.data import rollout
    from imitation.policies.base import NormalizeFeaturesExtractor
    from imitation.util import logger
    from stable_baselines3.common.policies import ActorCriticPolicy

    env = gym.make(task)
    s = settings["bc"]
    policy = ActorCriticPolicy(
        env.observation_space, env.action_space, lambda _: s["lr"],
        net_arch=list(s["hidden"]), features_extractor_class=NormalizeFeaturesExtractor,
    )  # fmt: skip
    trainer = bc.BC(
        observation_space=env.observation_space,
        action_space=env.action_space,
        demonstrations=rollout.flatten_trajectories(demos),
        rng=np.random.default_rng(seed),
        policy=policy,
        batch_size=s["batch_size"],
        optimizer_kwargs={"lr": s["lr"]},
        custom_logger=logger.configure(tempfile.mkdtemp(), format_strs=[]),
    )
    trainer.train(n_epochs=s["epochs"], progress_bar=False)
    return trainer.policy


def preferences(task: str, settings: dict, timesteps: int, seed: int):
    """The imitation library's preference comparisons with the shared label budget and teacher."""
    from imitation.algorithms import preference_comparisons as pc
    from imitation.rewards.reward_nets import BasicRewardNet, NormalizedRewardNet
    from imitation.util import logger
    from imitation.util.networks import RunningNorm

    s = settings["rlhf"]
    rng = np.random.default_rng(seed)
    venv = make_venv(task, settings["n_envs"], seed)
    base = BasicRewardNet(venv.observation_space, venv.action_space, use_action=False,
                          hid_sizes=tuple(s["reward_hidden"]),
                          normalize_input_layer=RunningNorm)  # fmt: skip
    net = NormalizedRewardNet(base, RunningNorm)  # the policy sees a standardised reward
    log = logger.configure(tempfile.mkdtemp(), format_strs=[])
    learner = ppo(venv, settings, seed)
    generator = pc.AgentTrainer(algorithm=learner, reward_fn=net, venv=venv, exploration_frac=0.0,
                                rng=rng, custom_logger=log)  # fmt: skip
    model = pc.PreferenceModel(net)
    # full batches of all labels so far, as rewardlearn's
    trainer = pc.BasicRewardTrainer(
        preference_model=model, loss=pc.CrossEntropyRewardLoss(), rng=rng,
        batch_size=s["n_labels"], epochs=s["reward_steps"], lr=s["reward_lr"], custom_logger=log,
    )  # fmt: skip
    comparisons = pc.PreferenceComparisons(
        generator, net, num_iterations=s["n_rounds"],
        fragmenter=pc.RandomFragmenter(rng=rng, custom_logger=log),
        preference_gatherer=pc.SyntheticGatherer(temperature=1.0 / s["teacher_beta"],
                                                 discount_factor=1.0, sample=True, rng=rng,
                                                 custom_logger=log),
        reward_trainer=trainer, fragment_length=s["segment_length"], initial_epoch_multiplier=1,
        custom_logger=log, allow_variable_horizon=True,
    )  # fmt: skip
    comparisons.train(timesteps, s["n_labels"])
    return learner


def mce_planner(path: str, repeat: int) -> dict:
    """Best time of imitation's soft backup + occupancy measures on the saved MDP."""
    from types import SimpleNamespace

    from imitation.algorithms.mce_irl import mce_occupancy_measures, mce_partition_fh

    data = np.load(path)
    P, reward = data["transitions"], data["reward"]
    S, A, _ = P.shape
    env = SimpleNamespace(
        state_dim=S, action_dim=A, horizon=int(data["horizon"]), transition_matrix=P,
        initial_state_dist=data["initial"], reward_matrix=reward,
    )  # fmt: skip
    best, policy = np.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        _, _, pi = mce_partition_fh(env, reward=reward)
        mce_occupancy_measures(env, reward=reward, pi=pi)
        best, policy = min(best, time.perf_counter() - start), pi
    return {"seconds": best, "policy": policy[0].tolist()}


def main() -> None:
    """Fit one method and print its result as one JSON line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mce")
    parser.add_argument("--repeat", type=int, default=5)
    if parser.parse_known_args()[0].mce:
        args = parser.parse_known_args()[0]
        print(json.dumps(mce_planner(args.mce, args.repeat)))
        return
    parser.add_argument("--task", required=True)
    parser.add_argument("--demos")
    parser.add_argument("--method", required=True,
                        choices=["random", "gail", "airl", "bc", "rlhf"])  # fmt: skip
    parser.add_argument("--timesteps", type=int, default=100_000)
    parser.add_argument("--settings", default="{}")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(args.seed)
    settings = json.loads(args.settings)
    episodes = settings.get("eval_episodes", 10)
    start = time.perf_counter()
    if args.method == "random":
        model = None
    elif args.method == "bc":
        model = behavioural_cloning(args.task, trajectories(args.demos), settings, args.seed)
    elif args.method == "rlhf":
        model = preferences(args.task, settings, args.timesteps, args.seed)
    else:
        demos = trajectories(args.demos)
        model = adversarial(args.method, args.task, demos, settings, args.timesteps, args.seed)
    seconds = time.perf_counter() - start
    if model is None:
        returns = evaluate(args.task, lambda _, env: env.action_space.sample(), episodes)
    else:
        returns = evaluate(
            args.task, lambda o, _: model.predict(o, deterministic=True)[0], episodes
        )
    result = {"method": args.method, "return": float(np.mean(returns)), "returns": returns,
              "env_steps": StepCounter.steps, "seconds": seconds}  # fmt: skip
    print(json.dumps(result))


if __name__ == "__main__":
    main()

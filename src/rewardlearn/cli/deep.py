"""``rewardlearn imitate``: imitation in gymnasium envs, and what ``rlhf`` shares with it.

``imitate`` learns from demonstrations (behavioural cloning, GAIL or AIRL);
:mod:`rewardlearn.cli.rlhf` learns from comparisons of segments (Christiano et al. 2017).
Both write into
``--out`` a learning curve (``curve.csv`` and ``curve.png``), the learned reward (the folder
``reward/`` of :func:`rewardlearn.rewards.save_reward_model`: GAIL's discriminator logit
``d``, whose ``softplus`` is its reward; AIRL's shaped ``f = g + gamma h' - h``, whose
``base_reward`` is ``g``; PreferenceRL's ensemble; none for bc) and the policy
(``policy.zip`` of stable-baselines3; ``policy.pt`` for bc, a ``torch.save`` of its network
and input standardisation), and print one line: the final policy's true return over
:data:`EVAL_EPISODES` episodes and the files written. They need the ``deep`` and ``cli``
extras.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import difflib
import math
from pathlib import Path

import numpy as np

from rewardlearn.algorithms.tuned import CARTPOLE_PPO
from rewardlearn.cli.common import UsageError, existing_file, progress_bar, require_cli_extra

__all__ = [
    "EVAL_EPISODES",
    "IMITATORS",
    "PPO_SETTINGS",
    "check_env",
    "check_positive_flag",
    "common_arguments",
    "finish",
    "heuristic_expert",
    "imitate",
    "imitate_arguments",
    "ppo_with_rounds",
]

IMITATORS = {"bc": "behavioural cloning", "gail": "GAIL", "airl": "AIRL"}
"""Names of the imitators of demonstrations of one quality; ``cli.imitate_ranked.RANKED``
holds those of suboptimal ones, which ``--algo`` also accepts."""
EVAL_EPISODES = 10
"""Episodes of the final policy whose mean true return the summary line reports."""
HEURISTIC_ENV = "CartPole-v1"
HEURISTIC_DEMOS = 10
DEFAULT_TIMESTEPS = 100_000
BC_CHECKPOINTS = 5
# PPO for small control tasks (rl-baselines3-zoo's CartPole-v1 settings): short rollouts, so
# a round (one rollout of every copy of the env) is a few hundred steps
PPO_SETTINGS = CARTPOLE_PPO
N_ENVS = 8


def heuristic_expert(observation) -> int:
    """The CartPole controller ``--expert heuristic`` rolls out: push towards the lean."""
    return int(observation[2] + 0.5 * observation[3] > 0)


def common_arguments(parser: argparse.ArgumentParser, timesteps: str, out: str) -> None:
    """``--env``, ``--timesteps``, ``--seed`` and ``--out``, shared by imitate and rlhf."""
    add = parser.add_argument
    add("--env", required=True, metavar="ID",
        help="a gymnasium environment id, e.g. CartPole-v1 or Pendulum-v1")  # fmt: skip
    add("--timesteps", type=int, default=None, metavar="N",
        help=f"environment steps of the learner (default: {timesteps})")  # fmt: skip
    add("--seed", type=int, default=0, help="seed of everything")
    add("--out", type=Path, default=Path(out),
        help="folder for curve.csv, curve.png, reward/ and the policy")  # fmt: skip


def imitate_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``rewardlearn imitate``."""
    from rewardlearn.cli.imitate_ranked import LADDER_NOISE, RANKED

    add = parser.add_argument
    add("--algo", required=True, choices=[*IMITATORS, *RANKED], metavar="METHOD",
        help="bc (behavioural cloning, no environment steps), gail or airl; from "
             "suboptimal demonstrations: " + ", ".join(RANKED))  # fmt: skip
    add("--demos", type=Path, default=None, metavar="FILE",
        help="demonstrations, a file of rl.data.save_trajectories")  # fmt: skip
    add("--expert", choices=("heuristic",), default=None,
        help=f"instead of --demos ({HEURISTIC_ENV} only): roll out {HEURISTIC_DEMOS} "
             "episodes of int(o[2] + 0.5 * o[3] > 0) (for the suboptimal methods, a "
             f"ladder of it with random actions at rates {LADDER_NOISE})")  # fmt: skip
    add(
        "--labelled",
        type=float,
        default=0.3,
        metavar="FRACTION",
        help="cail, 2iwil, icgail: the fraction of demonstrations with a rank or confidence",
    )
    common_arguments(parser, f"{DEFAULT_TIMESTEPS} for gail and airl; bc takes none",
                      "imitate-output")  # fmt: skip


def check_env(name: str):
    """A made gymnasium env for ``name``, or a :class:`UsageError` naming ``--env``."""
    import gymnasium as gym

    with contextlib.suppress(ImportError):  # registers the rewardlearn/ worlds
        import rewardlearn.envs.gym_registry  # noqa: F401
    if ":" not in name and name not in gym.envs.registry:
        close = difflib.get_close_matches(name, list(gym.envs.registry), n=3, cutoff=0.6)
        hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
        raise UsageError(f"--env: unknown gymnasium environment {name!r}{hint}")
    try:
        env = gym.make(name)
    except Exception as error:  # a broken or missing entry point: one line, not a traceback
        raise UsageError(f"--env: cannot make {name!r}: {' '.join(str(error).split())}") from None
    for space in ("observation_space", "action_space"):
        if not isinstance(getattr(env, space), (gym.spaces.Box, gym.spaces.Discrete)):
            raise UsageError(f"--env: {name!r} has an {space} that is not Box or Discrete")
    return env


def check_positive_flag(value: int | float, flag: str) -> None:
    """A :class:`UsageError` naming ``flag`` unless ``value`` is positive."""
    if not value > 0:
        raise UsageError(f"{flag}: expected a positive number, got {value}")


def _demonstrations(arguments, env) -> list:
    import rewardlearn as rl

    if arguments.demos is not None and arguments.expert is not None:
        raise UsageError("--expert: give --demos FILE or --expert heuristic, not both")
    if arguments.expert is not None:
        if arguments.env != HEURISTIC_ENV:
            raise UsageError(f"--expert: the heuristic expert is for {HEURISTIC_ENV} only")
        if arguments.algo not in IMITATORS:
            from rewardlearn.cli.imitate_ranked import ladder_demonstrations

            return ladder_demonstrations(env, heuristic_expert, arguments.seed)
        return rl.data.gym_rollouts(env, heuristic_expert, HEURISTIC_DEMOS, rng=arguments.seed)
    if arguments.demos is None:
        raise UsageError(f"--demos: required (or --expert heuristic for {HEURISTIC_ENV})")
    existing_file(arguments.demos, "--demos")
    try:
        demos = rl.data.load_trajectories(arguments.demos)
    except ValueError as error:
        raise UsageError(f"--demos: {' '.join(str(error).split())}") from None
    shape = env.observation_space.shape
    for i, demo in enumerate(demos):
        if np.asarray(demo.states).shape[1:] != shape:
            raise UsageError(
                f"--demos: demonstration {i} has observations of shape "
                f"{np.asarray(demo.states).shape[1:]}, {arguments.env} has {shape}"
            )
    if not demos:
        raise UsageError(f"--demos: {arguments.demos} holds no demonstrations")
    return demos


def ppo_with_rounds(on_round):
    """A PPO class whose ``learn`` calls ``on_round(model)`` after each rollout or call."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList

    class Rounds(BaseCallback):
        def _on_step(self) -> bool:
            return True

        def _on_rollout_end(self) -> None:
            on_round(self.model, "rollout")

    class ReportingPPO(PPO):
        def learn(self, total_timesteps, callback=None, **kwargs):
            callbacks = CallbackList([c for c in (callback, Rounds()) if c is not None])
            model = super().learn(total_timesteps, callback=callbacks, **kwargs)
            on_round(self, "learn")
            return model

    return ReportingPPO


def _evaluate(env, act, seed: int) -> np.ndarray:
    import rewardlearn as rl

    episodes = rl.data.gym_rollouts(env, act, EVAL_EPISODES, rng=seed + 1)
    return np.array([episode.rewards.sum() for episode in episodes])


def _sb3_act(model, env):
    discrete = hasattr(env.action_space, "n")

    def act(observation):
        action = model.predict(observation, deterministic=True)[0]
        return int(action) if discrete else action

    return act


def _write_curve(out: Path, rows: list[dict], title: str, x_axes: list[tuple[str, str]]):
    """``curve.csv`` of ``rows`` and ``curve.png``: true return against each x column."""
    from matplotlib.figure import Figure

    from rewardlearn import plotting

    out.mkdir(parents=True, exist_ok=True)
    table = out / "curve.csv"
    with open(table, "w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    figure = Figure(figsize=(5.0 * len(x_axes), 4.0), layout="constrained")
    for ax, (column, label) in zip(
        figure.subplots(1, len(x_axes), squeeze=False)[0], x_axes, strict=True
    ):
        ax.plot([r[column] for r in rows], [r["true_return"] for r in rows], marker="o")
        ax.set_xlabel(label)
        what = "the round's episodes" if column != "epochs" else f"{EVAL_EPISODES} episodes"
        ax.set_ylabel(f"true return (mean of {what})")
    figure.suptitle(title)
    return table, plotting.save_figure(figure, out / "curve.png")


def _summary(command: str, name: str, env: str, returns: np.ndarray, steps: int, files) -> None:
    """The one line a command prints: the final policy's true return and the files written."""
    print(
        f"rewardlearn {command}: {name} on {env}: final true return {returns.mean():.1f} "
        f"+- {returns.std():.1f} (mean +- sd over {len(returns)} evaluation episodes) after "
        f"{steps} environment steps; wrote {', '.join(str(path) for path in files)}"
    )


def _fit_bc(arguments, env, demos, progress, task):
    import torch

    from rewardlearn.algorithms import NeuralBehavioralCloning

    epochs = NeuralBehavioralCloning().epochs
    rows, bc = [], None
    # the same seed replays the same epochs, so each fit continues the curve of the last
    for k in range(1, BC_CHECKPOINTS + 1):
        bc = NeuralBehavioralCloning(
            epochs=round(epochs * k / BC_CHECKPOINTS), random_state=arguments.seed
        ).fit(env, demos)
        returns = _evaluate(env, bc.act, arguments.seed)
        rows.append(
            {"round": k, "env_steps": 0, "epochs": bc.epochs, "true_return": float(returns.mean())}
        )
        progress.advance(task)
    arguments.out.mkdir(parents=True, exist_ok=True)
    saved = {"state_dict": bc.network_.state_dict(), "hidden": tuple(bc.hidden),
             "kind": bc.kind_, "observation_mean": bc.observation_mean_,
             "observation_scale": bc.observation_scale_}  # fmt: skip
    torch.save(saved, arguments.out / "policy.pt")
    return rows, returns, arguments.out / "policy.pt"


def imitate(arguments: argparse.Namespace) -> int:
    """``rewardlearn imitate``: behavioural cloning, GAIL or AIRL from demonstrations."""
    require_cli_extra()
    if arguments.algo == "bc" and arguments.timesteps is not None:
        raise UsageError(
            "--timesteps: bc takes no environment steps (it learns from the "
            "demonstrations alone); drop --timesteps or use --algo gail or airl"
        )
    timesteps = DEFAULT_TIMESTEPS if arguments.timesteps is None else arguments.timesteps
    check_positive_flag(timesteps, "--timesteps")
    env = check_env(arguments.env)
    demos = _demonstrations(arguments, env)
    if arguments.algo not in IMITATORS:
        return _imitate_ranked(arguments, env, demos, timesteps)
    title = f"{IMITATORS[arguments.algo]} on {arguments.env}"
    with progress_bar() as progress:
        if arguments.algo == "bc":
            task = progress.add_task(f"{title}: checkpoints", total=BC_CHECKPOINTS)
            rows, returns, policy = _fit_bc(arguments, env, demos, progress, task)
            table, picture = _write_curve(arguments.out, rows, title, [("epochs", "epochs")])
            files = (table, picture, policy)
            _summary("imitate", IMITATORS["bc"], arguments.env, returns, 0, files)
            return 0
        from rewardlearn.algorithms import AIRL, GAIL

        per_round = PPO_SETTINGS["n_steps"] * N_ENVS
        task = progress.add_task(f"{title}: rounds", total=math.ceil(timesteps / per_round))

        def on_round(model, when):
            if when == "rollout":
                progress.advance(task)

        learner = ppo_with_rounds(on_round)
        estimator = (GAIL if arguments.algo == "gail" else AIRL)(
            learner=lambda venv, seed: learner(
                "MlpPolicy", venv, seed=seed, device="cpu", **PPO_SETTINGS
            ),
            total_timesteps=timesteps,
            n_envs=N_ENVS,
            random_state=arguments.seed,
        )
        try:
            estimator.fit(env, demos)
        except ValueError as error:
            if str(error).startswith("demonstrations"):
                raise UsageError(f"--demos: {' '.join(str(error).split())}") from None
            raise
    history = estimator.history_
    rows = [
        {"round": i + 1, "env_steps": int(steps), "true_return": float(value)}
        for i, (steps, value) in enumerate(
            zip(history["timesteps"], history["true_return"], strict=True)
        )
    ]
    return finish(
        "imitate",
        arguments,
        estimator,
        env,
        rows,
        title,
        [("env_steps", "environment steps")],
        int(estimator.policy_.num_timesteps),
    )


def _imitate_ranked(arguments, env, demos, timesteps: int) -> int:
    from rewardlearn.cli.imitate_ranked import RANKED, fit_ranked

    title = f"{RANKED[arguments.algo]} on {arguments.env}"
    settings = {"timesteps": timesteps, "n_envs": N_ENVS, "learner_kwargs": PPO_SETTINGS}
    per_round = PPO_SETTINGS["n_steps"] * N_ENVS
    with progress_bar() as progress:
        task = progress.add_task(f"{title}: rounds", total=math.ceil(timesteps / per_round))

        def factory(record):
            def on_round(model, when):
                record(model, when)
                if when == "rollout":
                    progress.advance(task)

            return ppo_with_rounds(on_round)

        try:
            estimator, rows, steps = fit_ranked(arguments, env, demos, factory, settings)
        except ValueError as error:
            if str(error).startswith(("demonstrations", "ranks", "snippet_length")):
                raise UsageError(f"--demos: {' '.join(str(error).split())}") from None
            raise
    x_axes = [("env_steps", "environment steps")]
    return finish("imitate", arguments, estimator, env, rows, title, x_axes, steps)


def finish(command, arguments, estimator, env, rows, title, x_axes, steps) -> int:
    """Write the curve, reward and policy into ``--out`` and print the summary line."""
    from rewardlearn.rewards import save_reward_model

    table, picture = _write_curve(arguments.out, rows, title, x_axes)
    # GAIL's and AIRL's reward_ wrap the saveable nets: softplus(d) of the logit d, and g of f
    model = getattr(estimator, "discriminator_", getattr(estimator, "shaped_reward_", None))
    model = estimator.reward_ if model is None else model
    reward = save_reward_model(model, arguments.out / "reward")
    policy = arguments.out / "policy.zip"
    estimator.policy_.save(policy)
    returns = _evaluate(env, _sb3_act(estimator.policy_, env), arguments.seed)
    files = (table, picture, reward, policy)
    _summary(command, title.split(" on ")[0], arguments.env, returns, steps, files)
    return 0

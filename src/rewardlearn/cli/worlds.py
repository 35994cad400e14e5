"""``rewardlearn demo``, ``rewardlearn irl`` and ``rewardlearn envs``: learning a planted reward."""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numpy as np

import rewardlearn as rl
from rewardlearn.cli.common import (
    UsageError,
    existing_file,
    flag_message,
    print_table,
    progress_bar,
    require_cli_extra,
)
from rewardlearn.cli.envnames import env_help, env_names, resolve_env
from rewardlearn.cli.figures import comparison_figure, policy_figure, values_figure

__all__ = ["ALGORITHMS", "World", "demo", "irl", "list_envs", "make_world", "world_arguments"]

ALGORITHMS = {
    "maxent": "MaxEnt IRL",
    "birl": "Bayesian IRL",
    "mmp": "max margin planning",
    "apprenticeship": "apprenticeship (projection)",
    "lp": "LP IRL",
    "deep-maxent": "deep MaxEnt IRL",
}
DEFAULT_ENV = "FeatureGrid-8x8-v0"
BIRL_SETTINGS = {"n_samples": 1000, "burn_in": 300, "n_chains": 4, "thin": 1}


def demos_value(text: str) -> int | Path:
    """``--demos``: a count of demonstrations to roll out, or a demonstrations file."""
    try:
        return int(text)
    except ValueError:
        return Path(text)


def world_arguments(parser: argparse.ArgumentParser, command: str) -> None:
    """The options of a planted-reward world (``demo`` and ``irl``)."""
    default = DEFAULT_ENV if command != "irl" else f"a --demos file's, else {DEFAULT_ENV}"
    parser.add_argument("--env", default=None, metavar="NAME", help=env_help(command, default))
    seed_default = "0" if command != "irl" else "the seed a --demos file was made with, else 0"
    parser.add_argument(
        "--seed",
        type=int,
        default=None,
        help=f"seed for the world and the rollouts (default: {seed_default})",
    )
    if command == "irl":
        parser.add_argument("--demos", type=demos_value, default=20, metavar="N|FILE",
                            help="number of demonstrations to roll out, or a demonstrations "
                                 "file (the demos.json `rewardlearn demo` writes, or any "
                                 "file of rl.data.save_trajectories)")  # fmt: skip
    else:
        parser.add_argument("--demos", type=int, default=20, help="demonstrations to roll out")
    parser.add_argument(
        "--horizon",
        type=int,
        default=30,
        help="steps per demonstration (worlds without their own horizon)",
    )
    parser.add_argument("--beta", type=float, default=10.0, help="expert rationality (on Q*)")


def list_envs() -> int:
    """``rewardlearn envs``: every name ``--env`` takes, and what each command does with it."""
    from rewardlearn.humans.domains import CHOICE_KINDS, make_domain

    kinds = {"grid": make_domain("gridworld").query_kinds,
             "driver": make_domain("driver").query_kinds,
             "mountain_car": CHOICE_KINDS}  # fmt: skip
    rows = [
        (entry.name, entry.description, ", ".join(entry.commands),
         ", ".join(kinds[entry.domain]) if entry.domain else "-")
        for entry in env_names().values()
    ]  # fmt: skip
    try:
        from rich.console import Console
        from rich.table import Table
    except ImportError:
        for row in rows:
            print("  ".join(row))
        return 0
    table = Table(title="Environments (--env NAME)")
    table.add_column("name", style="bold", no_wrap=True)
    table.add_column("description")
    table.add_column("commands")
    table.add_column("--query kinds (serve, ask)")
    for row in rows:
        table.add_row(*row)
    Console().print(table)
    print(
        "demo, irl and evaluate need a planted reward; learn needs --env only for "
        "demonstrations, critiques and E-stops; gridworld is FeatureGrid-5x5-v0"
    )
    return 0


class World(NamedTuple):
    """A registered world with its planted reward, the expert and its demonstrations."""

    env: str
    seed: int
    mdp: rl.envs.TabularMDP
    true_reward: np.ndarray
    optimal: rl.planning.PlanningResult
    expert: np.ndarray
    demos: list


def build_mdp(env: str, seed: int) -> rl.envs.TabularMDP:
    """The registered world ``env`` drawn with ``seed`` (worlds with random content)."""
    spec = rl.envs.spec(env)
    return spec.make(**({"rng": seed} if "rng" in spec.kwargs else {}))


def make_world(arguments: argparse.Namespace, command: str = "demo", progress=None) -> World:
    """The world the options name: rolled-out demonstrations, or those of a ``--demos`` file."""
    demos_file = arguments.demos if isinstance(arguments.demos, Path) else None
    metadata = {}
    if demos_file is not None:
        existing_file(demos_file, "--demos")
        metadata = trajectory_metadata(demos_file)
    elif arguments.demos < 1:
        raise UsageError(f"--demos: expected a positive number, got {arguments.demos}")
    if arguments.horizon < 1:
        raise UsageError(f"--horizon: expected a positive number, got {arguments.horizon}")
    env = arguments.env or metadata.get("env") or DEFAULT_ENV
    entry = resolve_env(str(env), command)
    recorded = metadata.get("env")
    names = env_names()
    if (arguments.env is not None and recorded in names
            and names[recorded].registry_id != entry.registry_id):  # fmt: skip
        raise UsageError(
            f"--env: {demos_file} was recorded in {recorded}, not {arguments.env}; "
            "leave out --env to use the file's"
        )
    seed = arguments.seed
    if seed is None:
        seed = metadata.get("seed", 0) if isinstance(metadata.get("seed"), int) else 0
    mdp = build_mdp(entry.registry_id, seed)
    true_reward = mdp.reward(mdp.true_weights)
    optimal = rl.planning.value_iteration(mdp, true_reward)
    expert = rl.planning.softmax_policy(optimal.Q, arguments.beta)
    if demos_file is not None:
        try:
            demos = rl.data.load_trajectories(demos_file, mdp=mdp)
        except ValueError as error:
            raise UsageError(f"--demos: {flag_message(error)} (in {entry.name})") from None
        if not demos:
            raise UsageError(f"--demos: {demos_file} holds no demonstrations")
    else:
        demos = rl.data.rollouts(
            mdp, expert, arguments.demos, mdp.horizon or arguments.horizon,
            rng=seed + 1, reward=true_reward,
        )  # fmt: skip
    return World(entry.registry_id, seed, mdp, true_reward, optimal, expert, demos)


def trajectory_metadata(path: Path) -> dict:
    """The metadata of a demonstrations file ({} where it has none or is not one)."""
    import json

    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except (ValueError, UnicodeDecodeError, RecursionError):
        return {}  # load_trajectories names the fault
    metadata = document.get("metadata") if isinstance(document, dict) else None
    return metadata if isinstance(metadata, dict) else {}


def learners(seed: int) -> dict[str, Callable[[], object]]:
    """A constructor per method."""
    from rewardlearn import algorithms

    return {
        "maxent": algorithms.MaxEntIRL,
        "birl": lambda: algorithms.BayesianIRL(**BIRL_SETTINGS, random_state=seed),
        "mmp": algorithms.MaxMarginPlanning,
        "apprenticeship": lambda: algorithms.Apprenticeship(random_state=seed),
        "lp": algorithms.LPIRL,
        "deep-maxent": lambda: algorithms.DeepMaxEntIRL(random_state=seed),
    }


def learn(world: World, algo: str, seed: int, progress=None):
    """Fit one method and the table rows that judge its reward against the truth."""
    from rewardlearn.cli.progress import advancing

    task = None if progress is None else progress.add_task(f"  fit {ALGORITHMS[algo]}", total=1)
    options = {}
    if task is not None and algo == "birl":  # the sampler reports its steps
        options["progress"] = advancing(progress, task)
    start = time.perf_counter()
    learner = learners(seed)[algo]().fit(world.mdp, world.demos, **options)
    seconds = time.perf_counter() - start
    if task is not None:
        progress.update(task, completed=1, total=1, visible=False)
    weights = getattr(learner, "weights_", None)
    rows = judge(world, ALGORITHMS[algo], learner.policy_, weights)
    rows.append((f"{ALGORITHMS[algo]} fit time", f"{seconds:.2f} s"))
    return learner, rows


def judge(world: World, name: str, policy, weights) -> list[tuple[str, str]]:
    """Rows that judge a learned policy (and weights) against the planted reward."""
    rows = [(f"{name} nEVD", f"{rl.metrics.nevd(world.mdp, policy, world.true_reward):.4f}")]
    if weights is not None and np.shape(weights) == world.mdp.true_weights.shape:
        alignment = rl.metrics.alignment(weights, world.mdp.true_weights)
        rows.append((f"{name} alignment", f"{alignment:.3f}"))
    return rows


def demo(arguments: argparse.Namespace) -> int:
    """``rewardlearn demo``: plan, demonstrate, learn the reward back, print and plot."""
    require_cli_extra()
    from rich.console import Console

    console = Console()
    with progress_bar() as progress:
        task = progress.add_task("plan the expert and roll out demonstrations", total=4)
        world = make_world(arguments, "demo")
        progress.update(task, advance=1, description="evaluate the expert")
        rows = demo_rows(world, arguments)
        learned = {}
        methods = ["maxent"] if world.mdp.horizon else ["maxent", "birl"]
        progress.update(task, advance=1, description="learn the reward back")
        for algo in methods:
            learned[algo], more = learn(world, algo, world.seed, progress)
            rows += more
        progress.update(task, advance=1, description="plot")
        written = demo_plots(world, learned, arguments.out)
        arguments.out.mkdir(parents=True, exist_ok=True)
        demo_file = arguments.out / "demos.json"
        rl.data.save_trajectories(
            demo_file, world.demos, metadata={"env": world.env, "seed": world.seed}
        )
        written.append(demo_file)
        progress.update(task, advance=1)

    print_table(console, f"rewardlearn demo: {world.mdp.name} (seed {world.seed})", rows)
    if world.mdp.grid_shape is None:
        console.print("no plots: this environment is not a grid world")
    console.print("wrote " + ", ".join(str(path) for path in written))
    return 0


def irl(arguments: argparse.Namespace) -> int:
    """``rewardlearn irl``: learn a reward with one method and judge it against the truth."""
    require_cli_extra()
    from rich.console import Console

    from rewardlearn import plotting
    from rewardlearn.cli.rewards import save_reward

    console = Console()
    if arguments.save_reward is not None and arguments.save_reward.suffix != ".npz":
        raise UsageError(f"--save-reward: expected a .npz file, got {arguments.save_reward}")
    with progress_bar() as progress:
        where = "read the demonstrations" if isinstance(arguments.demos, Path) else "roll out"
        task = progress.add_task(f"plan the expert and {where}", total=2)
        world = make_world(arguments, "irl")
        progress.update(task, advance=1, description=f"learn with {ALGORITHMS[arguments.algo]}")
        learner, rows = learn(world, arguments.algo, world.seed, progress)
        progress.update(task, advance=1)
    title = f"rewardlearn irl --algo {arguments.algo}: {world.mdp.name} (seed {world.seed})"
    source = f" from {arguments.demos}" if isinstance(arguments.demos, Path) else ""
    print_table(console, title, [(f"demonstrations{source}", str(len(world.demos))), *rows])
    if arguments.save_reward is not None:
        saved = save_reward(arguments.save_reward, learner, world, arguments.algo)
        console.print(f"wrote {saved} (rewardlearn evaluate --reward {saved} judges it again)")
    if world.mdp.grid_shape is not None:
        figure = comparison_figure(
            world.mdp,
            {"true reward": world.true_reward, ALGORITHMS[arguments.algo]: learner.reward_},
        )
        console.print(
            f"wrote {plotting.save_figure(figure, arguments.out / f'{arguments.algo}.png')}"
        )
    return 0


def demo_rows(world: World, arguments: argparse.Namespace) -> list[tuple[str, str]]:
    """The demo table: the world, the expert and what its demonstrations show."""
    _, _, mdp, true_reward, optimal, expert, demos = world
    uniform = np.full((mdp.n_states, mdp.n_actions), 1.0 / mdp.n_actions)
    horizon = mdp.horizon
    best = float(optimal.V[0] @ mdp.initial) if horizon else float(optimal.V @ mdp.initial)
    stationary_expert = expert[0] if expert.ndim == 3 else expert
    optimal_mask = rl.metrics.optimal_actions(mdp, true_reward)
    if optimal_mask.ndim == 3:
        optimal_mask = optimal_mask[0]
    states = np.concatenate([d.states for d in demos])
    actions = np.concatenate([d.actions for d in demos])
    returns = rl.data.trajectory_returns(mdp, demos, true_reward)
    lengths = [len(d) for d in demos]
    return [
        ("states x actions x features", f"{mdp.n_states} x {mdp.n_actions} x {mdp.n_features}"),
        ("gamma / horizon", f"{mdp.gamma:g} / {horizon or 'infinite'}"),
        ("true weights", np.array2string(mdp.true_weights, precision=2, separator=", ")),
        ("value iteration backups", str(optimal.n_iter)),
        ("optimal return J*", f"{best:.3f}"),
        ("uniform random return", f"{rl.metrics.expected_return(mdp, uniform, true_reward):.3f}"),
        (f"Boltzmann expert (beta {arguments.beta:g}) return",
         f"{rl.metrics.expected_return(mdp, expert, true_reward):.3f}"),
        ("Boltzmann expert nEVD", f"{rl.metrics.nevd(mdp, expert, true_reward):.4f}"),
        ("expert wrong-action mass",
         f"{rl.metrics.fraction_wrong_actions(mdp, stationary_expert, true_reward):.3f}"),
        ("demonstrations x mean length", f"{len(demos)} x {np.mean(lengths):.1f}"),
        ("demo discounted return (mean)", f"{returns.mean():.3f}"),
        ("demo actions that are optimal", f"{optimal_mask[states, actions].mean():.1%}"),
        ("states visited by demos", f"{len(np.unique(states))} of {mdp.n_states}"),
    ]  # fmt: skip


def demo_plots(world: World, learned: dict, out: Path) -> list[Path]:
    """The demo's pictures: reward, value, policy and the rewards learned back."""
    mdp = world.mdp
    if mdp.grid_shape is None:
        return []
    from rewardlearn import plotting

    true_reward = world.true_reward
    reward = true_reward if true_reward.ndim == 1 else true_reward.max(axis=1)
    V = world.optimal.V[0] if mdp.horizon else world.optimal.V
    policy = world.optimal.policy[0] if mdp.horizon else world.optimal.policy
    comparison = {"true reward": reward}
    comparison.update({ALGORITHMS[algo]: learner.reward_ for algo, learner in learned.items()})
    figures = {
        "reward.png": values_figure(mdp, reward, title="true reward", label="reward R(s)"),
        "value.png": values_figure(mdp, V, title="optimal value", label="optimal value V*(s)"),
        "policy.png": policy_figure(mdp, policy, values=V, title="optimal policy",
                                    value_label="optimal value V*(s)"),
        "learned-rewards.png": comparison_figure(mdp, comparison),
    }  # fmt: skip
    return [plotting.save_figure(figure, out / name) for name, figure in figures.items()]

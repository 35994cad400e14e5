"""``rewardlearn demo``, ``rewardlearn irl`` and ``rewardlearn envs``: learning a planted reward."""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numpy as np

import rewardlearn as rl
from rewardlearn.cli.common import print_table, progress_bar, require_cli_extra

__all__ = ["ALGORITHMS", "demo", "irl", "list_envs", "world_arguments"]

ALGORITHMS = {
    "maxent": "MaxEnt IRL",
    "birl": "Bayesian IRL",
    "mmp": "max margin planning",
    "apprenticeship": "apprenticeship (projection)",
    "lp": "LP IRL",
    "deep-maxent": "deep MaxEnt IRL",
}


def world_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of a planted-reward world (``demo`` and ``irl``)."""
    parser.add_argument("--env", default="FeatureGrid-8x8-v0", help="registered environment name")
    parser.add_argument("--seed", type=int, default=0, help="seed for the world and the rollouts")
    parser.add_argument("--demos", type=int, default=20, help="number of demonstrations")
    parser.add_argument("--horizon", type=int, default=30, help="steps per demonstration")
    parser.add_argument("--beta", type=float, default=10.0, help="expert rationality (on Q*)")


def list_envs() -> int:
    """``rewardlearn envs``: the registered environments."""
    specs = rl.envs.registered()
    try:
        from rich.console import Console
        from rich.table import Table
    except ImportError:
        for item in specs:
            print(f"{item.id:32s} {item.description}")
        return 0
    table = Table(title="Registered environments")
    table.add_column("name", style="bold")
    table.add_column("description")
    for item in specs:
        table.add_row(item.id, item.description)
    Console().print(table)
    return 0


class World(NamedTuple):
    """A registered world with its planted reward, the expert and its demonstrations."""

    mdp: rl.envs.TabularMDP
    true_reward: np.ndarray
    optimal: rl.planning.PlanningResult
    expert: np.ndarray
    demos: list


def make_world(arguments: argparse.Namespace) -> World:
    if arguments.demos < 1 or arguments.horizon < 1:
        raise ValueError("--demos and --horizon must be positive")
    spec = rl.envs.spec(arguments.env)
    mdp = spec.make(**({"rng": arguments.seed} if "rng" in spec.kwargs else {}))
    if mdp.true_weights is None:
        raise ValueError(f"--env: {arguments.env} has no planted reward to demonstrate")
    true_reward = mdp.reward(mdp.true_weights)
    optimal = rl.planning.value_iteration(mdp, true_reward)
    expert = rl.planning.softmax_policy(optimal.Q, arguments.beta)
    demos = rl.data.rollouts(
        mdp, expert, arguments.demos, mdp.horizon or arguments.horizon,
        rng=arguments.seed + 1, reward=true_reward,
    )  # fmt: skip
    return World(mdp, true_reward, optimal, expert, demos)


def learners(seed: int) -> dict[str, Callable[[], object]]:
    from rewardlearn import algorithms

    return {
        "maxent": algorithms.MaxEntIRL,
        "birl": lambda: algorithms.BayesianIRL(n_samples=1000, burn_in=300, random_state=seed),
        "mmp": algorithms.MaxMarginPlanning,
        "apprenticeship": lambda: algorithms.Apprenticeship(random_state=seed),
        "lp": algorithms.LPIRL,
        "deep-maxent": lambda: algorithms.DeepMaxEntIRL(random_state=seed),
    }


def learn(world: World, algo: str, seed: int) -> tuple[object, list[tuple[str, str]]]:
    """Fit one method and the table rows that judge its reward against the truth."""
    start = time.perf_counter()
    learner = learners(seed)[algo]().fit(world.mdp, world.demos)
    seconds = time.perf_counter() - start
    name = ALGORITHMS[algo]
    rows = [
        (
            f"{name} nEVD",
            f"{rl.metrics.nevd(world.mdp, learner.policy_, world.true_reward):.4f}",
        )
    ]
    weights = getattr(learner, "weights_", None)
    if weights is not None and weights.shape == world.mdp.true_weights.shape:
        alignment = rl.metrics.alignment(weights, world.mdp.true_weights)
        rows.append((f"{name} alignment", f"{alignment:.3f}"))
    rows.append((f"{name} fit time", f"{seconds:.2f} s"))
    return learner, rows


def demo(arguments: argparse.Namespace) -> int:
    """``rewardlearn demo``: plan, demonstrate, learn the reward back, print and plot."""
    require_cli_extra()
    from rich.console import Console

    console = Console()
    with progress_bar(console) as progress:
        task = progress.add_task("plan the expert and roll out demonstrations", total=4)
        world = make_world(arguments)
        progress.update(task, advance=1, description="evaluate the expert")
        rows = demo_rows(world, arguments)
        learned = {}
        methods = ["maxent"] if world.mdp.horizon else ["maxent", "birl"]
        progress.update(task, advance=1, description="learn the reward back")
        for algo in methods:
            learned[algo], more = learn(world, algo, arguments.seed)
            rows += more
        progress.update(task, advance=1, description="plot")
        written = demo_plots(world, learned, arguments.out)
        arguments.out.mkdir(parents=True, exist_ok=True)
        demo_file = arguments.out / "demos.json"
        rl.data.save_trajectories(
            demo_file, world.demos, metadata={"env": arguments.env, "seed": arguments.seed}
        )
        written.append(demo_file)
        progress.update(task, advance=1)

    print_table(console, f"rewardlearn demo: {world.mdp.name} (seed {arguments.seed})", rows)
    if world.mdp.grid_shape is None:
        console.print("no plots: this environment is not a grid world")
    console.print("wrote " + ", ".join(str(path) for path in written))
    return 0


def irl(arguments: argparse.Namespace) -> int:
    """``rewardlearn irl``: learn a reward with one method and judge it against the truth."""
    require_cli_extra()
    from rich.console import Console

    from rewardlearn import plotting

    console = Console()
    with progress_bar(console) as progress:
        task = progress.add_task("plan the expert and roll out demonstrations", total=2)
        world = make_world(arguments)
        progress.update(task, advance=1, description=f"learn with {ALGORITHMS[arguments.algo]}")
        learner, rows = learn(world, arguments.algo, arguments.seed)
        progress.update(task, advance=1)
    title = f"rewardlearn irl --algo {arguments.algo}: {world.mdp.name} (seed {arguments.seed})"
    print_table(console, title, [("demonstrations", str(len(world.demos))), *rows])
    if world.mdp.grid_shape is not None:
        figure = plotting.plot_reward_comparison(
            world.mdp,
            {"true reward": world.true_reward, ALGORITHMS[arguments.algo]: learner.reward_},
        )
        console.print(
            f"wrote {plotting.save_figure(figure, arguments.out / f'{arguments.algo}.png')}"
        )
    return 0


def demo_rows(world: World, arguments: argparse.Namespace) -> list[tuple[str, str]]:
    """The demo table: the world, the expert and what its demonstrations show."""
    mdp, true_reward, optimal, expert, demos = world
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
    return [
        plotting.save_figure(plotting.plot_values(mdp, reward, title="true reward"),
                             out / "reward.png"),
        plotting.save_figure(plotting.plot_values(mdp, V, title="optimal value"),
                             out / "value.png"),
        plotting.save_figure(plotting.plot_policy(mdp, policy, values=V, title="optimal policy"),
                             out / "policy.png"),
        plotting.save_figure(plotting.plot_reward_comparison(mdp, comparison),
                             out / "learned-rewards.png"),
    ]  # fmt: skip

"""The ``rewardlearn`` command line: ``rewardlearn demo`` and ``rewardlearn envs``."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

import rewardlearn as rl

_EXTRA_HINT = "this command needs the 'cli' extra: pip install 'rewardlearn[cli]'"


def _require_cli_extra() -> None:
    try:
        import matplotlib  # noqa: F401
        import rich  # noqa: F401
    except ImportError as error:
        raise SystemExit(f"rewardlearn: {_EXTRA_HINT} ({error})") from None


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="rewardlearn", description="Learn reward functions from human feedback."
    )
    parser.add_argument("--version", action="version", version=f"rewardlearn {rl.__version__}")
    commands = parser.add_subparsers(dest="command", required=True)

    demo = commands.add_parser(
        "demo", help="plan an expert, roll out demonstrations, print a table and write plots"
    )
    demo.add_argument("--env", default="FeatureGrid-8x8-v0", help="registered environment name")
    demo.add_argument("--seed", type=int, default=0, help="seed for the world and the rollouts")
    demo.add_argument(
        "--out", type=Path, default=Path("demo-output"), help="folder for the PNGs and demos.json"
    )
    demo.add_argument("--demos", type=int, default=20, help="number of demonstrations")
    demo.add_argument("--horizon", type=int, default=30, help="steps per demonstration")
    demo.add_argument("--beta", type=float, default=10.0, help="expert rationality (on Q*)")

    commands.add_parser("envs", help="list the registered environments")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``rewardlearn`` script; returns the exit status."""
    arguments = _parser().parse_args(argv)
    try:
        if arguments.command == "envs":
            return _list_envs()
        return _demo(arguments)
    except ValueError as error:
        print(f"rewardlearn {arguments.command}: {error}", file=sys.stderr)
        return 2


def _list_envs() -> int:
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


def _demo(arguments: argparse.Namespace) -> int:
    _require_cli_extra()
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
    from rich.table import Table

    if arguments.demos < 1 or arguments.horizon < 1:
        raise ValueError("--demos and --horizon must be positive")
    spec = rl.envs.spec(arguments.env)
    console = Console()
    steps = ["build the world", "plan the expert", "roll out demonstrations", "evaluate", "plot"]
    progress = Progress(
        TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn(),
        console=console, transient=True,
    )  # fmt: skip
    with progress:
        task = progress.add_task(steps[0], total=len(steps))
        seeded = {"rng": arguments.seed} if "rng" in spec.kwargs else {}
        mdp = spec.make(**seeded)
        if mdp.true_weights is None:
            raise ValueError(f"--env: {arguments.env} has no planted reward to demonstrate")
        true_reward = mdp.reward(mdp.true_weights)
        progress.update(task, advance=1, description=steps[1])
        optimal = rl.planning.value_iteration(mdp, true_reward)
        expert = rl.planning.softmax_policy(optimal.Q, arguments.beta)
        progress.update(task, advance=1, description=steps[2])
        horizon = mdp.horizon or arguments.horizon
        demos = rl.data.rollouts(
            mdp, expert, arguments.demos, horizon, rng=arguments.seed + 1, reward=true_reward
        )
        progress.update(task, advance=1, description=steps[3])
        rows = _demo_rows(mdp, true_reward, optimal, expert, demos, arguments)
        progress.update(task, advance=1, description=steps[4])
        written = _demo_plots(mdp, true_reward, optimal, arguments.out)
        arguments.out.mkdir(parents=True, exist_ok=True)
        demo_file = arguments.out / "demos.json"
        rl.data.save_trajectories(
            demo_file, demos, metadata={"env": arguments.env, "seed": arguments.seed}
        )
        written.append(demo_file)
        progress.update(task, advance=1)

    table = Table(title=f"rewardlearn demo: {mdp.name} (seed {arguments.seed})")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    for name, value in rows:
        table.add_row(name, value)
    console.print(table)
    if mdp.grid_shape is None:
        console.print("no plots: this environment is not a grid world")
    console.print("wrote " + ", ".join(str(path) for path in written))
    return 0


def _demo_rows(mdp, true_reward, optimal, expert, demos, arguments) -> list[tuple[str, str]]:
    """The demo table: the world, the expert and what its demonstrations show."""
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


def _demo_plots(mdp, true_reward, optimal, out: Path) -> list[Path]:
    if mdp.grid_shape is None:
        return []
    from rewardlearn import plotting

    reward = true_reward if true_reward.ndim == 1 else true_reward.max(axis=1)
    V = optimal.V[0] if mdp.horizon else optimal.V
    policy = optimal.policy[0] if mdp.horizon else optimal.policy
    return [
        plotting.save_figure(plotting.plot_values(mdp, reward, title="true reward"),
                             out / "reward.png"),
        plotting.save_figure(plotting.plot_values(mdp, V, title="optimal value"),
                             out / "value.png"),
        plotting.save_figure(plotting.plot_policy(mdp, policy, values=V, title="optimal policy"),
                             out / "policy.png"),
    ]  # fmt: skip


if __name__ == "__main__":
    sys.exit(main())

"""The ``rewardlearn`` command line: ``rewardlearn demo`` and ``rewardlearn envs``."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NamedTuple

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
        "demo",
        help="plan an expert, roll out demonstrations, learn the reward back, print and plot",
    )
    _world_arguments(demo)
    demo.add_argument(
        "--out", type=Path, default=Path("demo-output"), help="folder for the PNGs and demos.json"
    )

    irl = commands.add_parser(
        "irl", help="learn a reward from demonstrations and compare it with the true one"
    )
    irl.add_argument("--algo", choices=sorted(ALGORITHMS), default="maxent", help="the method")
    _world_arguments(irl)
    irl.add_argument(
        "--out", type=Path, default=Path("irl-output"), help="folder for the reward heatmaps"
    )

    learn = commands.add_parser(
        "learn", help="fit a posterior over reward weights from a saved feedback file"
    )
    learn.add_argument("--feedback", type=Path, required=True, help="a JSON-lines feedback file")
    learn.add_argument(
        "--env", default=None, help="registered environment (needed for demonstrations)"
    )
    learn.add_argument("--prior", choices=("sphere", "gaussian"), default="sphere")
    learn.add_argument("--samples", type=int, default=4000, help="posterior samples to keep")
    learn.add_argument("--seed", type=int, default=0)
    learn.add_argument(
        "--out", type=Path, default=Path("learn-output"), help="folder for the marginals plot"
    )

    experiment = commands.add_parser("experiment", help="run a reproducible experiment")
    kinds = experiment.add_subparsers(dest="experiment", required=True)
    active = kinds.add_parser("active", help="alignment against queries for acquisition functions")
    active.add_argument("--env", default="driver", choices=("driver",))
    active.add_argument(
        "--acquisition", default="mutual_information,volume_removal,volume_removal_rss17,random",
        help="comma-separated acquisition functions",
    )  # fmt: skip
    active.add_argument("--queries", type=int, default=30)
    active.add_argument("--seeds", type=int, default=10)
    active.add_argument("--out", type=Path, default=Path("experiment-output"))

    commands.add_parser("envs", help="list the registered environments")

    serve = commands.add_parser(
        "serve", help="run the web page where a person answers queries (needs the 'web' extra)"
    )
    _session_arguments(serve)
    serve.add_argument("--host", default="127.0.0.1", help="address to listen on (loopback)")
    serve.add_argument("--port", type=int, default=8000)

    ask = commands.add_parser("ask", help="answer a session's queries in the terminal")
    _session_arguments(ask)
    ask.add_argument("--session", default=None, help="token of a session to resume")
    ask.add_argument("--export", type=Path, default=None, help="write the feedback here at the end")

    export = commands.add_parser("export", help="write a stored session's feedback dataset")
    export.add_argument("--db", type=Path, default=Path(DEFAULT_DB), help="the session store")
    export.add_argument("--session", required=True, help="token of the session")
    export.add_argument("--out", type=Path, required=True, help="the JSON-lines file to write")
    return parser


DEFAULT_DB = "rewardlearn-sessions.db"


def _session_arguments(parser: argparse.ArgumentParser) -> None:
    from rewardlearn.active import ACQUISITIONS
    from rewardlearn.humans.domains import DOMAINS, QUERY_KINDS

    parser.add_argument(
        "--env", default="driver", help=f"query domain: {', '.join(DOMAINS)} or a registered grid"
    )
    parser.add_argument("--query", default="comparison", choices=QUERY_KINDS)
    parser.add_argument("--acquisition", default="mutual_information", choices=sorted(ACQUISITIONS))
    parser.add_argument("--queries", type=int, default=20, help="questions per session")
    parser.add_argument("--beta", type=float, default=None, help="rationality of the person")
    parser.add_argument("--db", type=Path, default=Path(DEFAULT_DB), help="the session store")


def _session_settings(arguments: argparse.Namespace) -> dict:
    settings = {"env": arguments.env, "query": arguments.query,
                "acquisition": arguments.acquisition, "queries": arguments.queries}  # fmt: skip
    if arguments.beta is not None:
        settings["beta"] = arguments.beta
    return settings


def _world_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", default="FeatureGrid-8x8-v0", help="registered environment name")
    parser.add_argument("--seed", type=int, default=0, help="seed for the world and the rollouts")
    parser.add_argument("--demos", type=int, default=20, help="number of demonstrations")
    parser.add_argument("--horizon", type=int, default=30, help="steps per demonstration")
    parser.add_argument("--beta", type=float, default=10.0, help="expert rationality (on Q*)")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``rewardlearn`` script; returns the exit status."""
    arguments = _parser().parse_args(argv)
    try:
        if arguments.command == "envs":
            return _list_envs()
        if arguments.command == "irl":
            return _irl(arguments)
        if arguments.command == "learn":
            return _learn_posterior(arguments)
        if arguments.command == "experiment":
            return _experiment_active(arguments)
        if arguments.command == "serve":
            return _serve(arguments)
        if arguments.command == "ask":
            return _ask(arguments)
        if arguments.command == "export":
            return _export(arguments)
        return _demo(arguments)
    except (ValueError, ImportError, OSError) as error:
        print(f"rewardlearn {arguments.command}: {error}", file=sys.stderr)
        return 2
    except KeyError as error:  # an unknown session token or query id
        from rewardlearn.humans.store import UnknownQueryError, UnknownSessionError

        if isinstance(error, UnknownSessionError):
            print(f"rewardlearn {arguments.command}: no session has this token", file=sys.stderr)
            return 2
        if isinstance(error, UnknownQueryError):
            print(f"rewardlearn {arguments.command}: no query {error.args[0]!r}", file=sys.stderr)
            return 2
        raise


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


def _learn_posterior(arguments: argparse.Namespace) -> int:
    _require_cli_extra()
    from rich.console import Console

    from rewardlearn import feedback as fb
    from rewardlearn import inference

    console = Console()
    metadata = fb.feedback_metadata(arguments.feedback)
    env = arguments.env
    if env is None and metadata.get("env") in {spec.id for spec in rl.envs.registered()}:
        env = metadata["env"]  # the environment a session's answers were given in
    mdp = rl.envs.make(env) if env else None
    items = fb.load_feedback(arguments.feedback, mdp=mdp)
    if not items:
        raise ValueError(f"--feedback: {arguments.feedback} holds no feedback")
    d = items[0].n_features
    prior = inference.unit_sphere(d) if arguments.prior == "sphere" else inference.gaussian(d)
    with _progress(console) as progress:
        progress.add_task(f"sampling the posterior from {len(items)} feedback item(s)", total=None)
        belief = inference.posterior(items, prior, n_samples=arguments.samples, rng=arguments.seed)
        try:
            diagnostics = belief.diagnostics()
        except ImportError:  # arviz comes with the 'bayes' extra
            diagnostics = {"rhat": np.full(d, np.nan), "ess": np.full(d, np.nan)}
            console.print("R-hat and ESS need arviz: pip install 'rewardlearn[bayes]'")
    low, high = np.quantile(belief.samples, [0.025, 0.975], axis=0)
    names = metadata.get("features")
    if not (isinstance(names, list) and len(names) == d):
        names = [f"w[{i}]" for i in range(d)]
    rows = [
        (str(names[i]), f"{m:+.3f}  [{lo:+.3f}, {hi:+.3f}]  R-hat {r:.3f}  ESS {e:.0f}")
        for i, (m, lo, hi, r, e) in enumerate(
            zip(belief.mean(), low, high, diagnostics["rhat"], diagnostics["ess"], strict=True)
        )
    ]
    rows.append(("acceptance rate", f"{belief.acceptance_rate:.2f}"))
    _print_table(console, f"posterior mean and 95% interval ({arguments.feedback.name})", rows)
    from matplotlib.figure import Figure

    from rewardlearn import plotting

    figure = Figure(figsize=(2.6 * d, 2.4), layout="constrained")
    for i, ax in enumerate(figure.subplots(1, d, squeeze=False)[0]):
        ax.hist(belief.samples[:, i], bins=40, color="tab:blue")
        ax.set_title(str(names[i]))
        ax.set_yticks([])
    console.print(f"wrote {plotting.save_figure(figure, arguments.out / 'marginals.png')}")
    return 0


def _experiment_active(arguments: argparse.Namespace) -> int:
    _require_cli_extra()
    import csv

    from matplotlib.figure import Figure
    from rich.console import Console

    from rewardlearn import plotting
    from rewardlearn.active.experiment import alignment_curves

    names = [name.strip() for name in arguments.acquisition.split(",") if name.strip()]
    if arguments.queries < 2 or arguments.seeds < 1:
        raise ValueError("--queries must be at least 2 and --seeds at least 1")
    console = Console()
    with _progress(console) as progress:
        task = progress.add_task(
            "asking queries", total=len(names) * arguments.seeds * (arguments.queries - 1)
        )
        rows = alignment_curves(
            names, env=arguments.env, queries=arguments.queries, seeds=arguments.seeds,
            progress=lambda: progress.advance(task),
        )  # fmt: skip
    arguments.out.mkdir(parents=True, exist_ok=True)
    table = arguments.out / "alignment.csv"
    with open(table, "w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=["acquisition", "seed", "queries", "alignment"])
        writer.writeheader()
        writer.writerows(rows)
    figure = Figure(figsize=(6.0, 4.0), layout="constrained")
    ax = figure.add_subplot()
    summary = []
    for name in names:
        mine = [r for r in rows if r["acquisition"] == name]
        curve = np.array([r["alignment"] for r in mine]).reshape(arguments.seeds, -1)
        mean = curve.mean(axis=0)
        error = curve.std(axis=0, ddof=1) / np.sqrt(len(curve)) if len(curve) > 1 else 0 * mean
        steps = np.arange(1, arguments.queries + 1)
        ax.plot(steps, mean, label=name)
        ax.fill_between(steps, mean - error, mean + error, alpha=0.2)
        summary.append((name, f"{mean[-1]:.3f} +- {error[-1]:.3f}"))
    ax.set_xlabel("queries")
    ax.set_ylabel("alignment (mean cosine with the truth)")
    ax.set_title(f"{arguments.env}: {arguments.seeds} seeds")
    ax.legend()
    picture = plotting.save_figure(figure, arguments.out / "alignment.png")
    _print_table(console, f"alignment after {arguments.queries} queries (mean +- s.e.)", summary)
    console.print(f"wrote {table}, {picture}")
    return 0


class _World(NamedTuple):
    """A registered world with its planted reward, the expert and its demonstrations."""

    mdp: rl.envs.TabularMDP
    true_reward: np.ndarray
    optimal: rl.planning.PlanningResult
    expert: np.ndarray
    demos: list


def _make_world(arguments: argparse.Namespace) -> _World:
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
    return _World(mdp, true_reward, optimal, expert, demos)


def _learners(seed: int) -> dict[str, Callable[[], object]]:
    from rewardlearn import algorithms

    return {
        "maxent": algorithms.MaxEntIRL,
        "birl": lambda: algorithms.BayesianIRL(n_samples=1000, burn_in=300, random_state=seed),
        "mmp": algorithms.MaxMarginPlanning,
        "apprenticeship": lambda: algorithms.Apprenticeship(random_state=seed),
        "lp": algorithms.LPIRL,
        "deep-maxent": lambda: algorithms.DeepMaxEntIRL(random_state=seed),
    }


ALGORITHMS = {
    "maxent": "MaxEnt IRL",
    "birl": "Bayesian IRL",
    "mmp": "max margin planning",
    "apprenticeship": "apprenticeship (projection)",
    "lp": "LP IRL",
    "deep-maxent": "deep MaxEnt IRL",
}


def _learn(world: _World, algo: str, seed: int) -> tuple[object, list[tuple[str, str]]]:
    """Fit one method and the table rows that judge its reward against the truth."""
    start = time.perf_counter()
    learner = _learners(seed)[algo]().fit(world.mdp, world.demos)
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


def _print_table(console, title: str, rows: list[tuple[str, str]]) -> None:
    from rich.table import Table

    table = Table(title=title)
    table.add_column("quantity")
    table.add_column("value", justify="right")
    for name, value in rows:
        table.add_row(name, value)
    console.print(table)


def _progress(console):
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    return Progress(
        TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn(),
        console=console, transient=True,
    )  # fmt: skip


def _demo(arguments: argparse.Namespace) -> int:
    _require_cli_extra()
    from rich.console import Console

    console = Console()
    with _progress(console) as progress:
        task = progress.add_task("plan the expert and roll out demonstrations", total=4)
        world = _make_world(arguments)
        progress.update(task, advance=1, description="evaluate the expert")
        rows = _demo_rows(world, arguments)
        learned = {}
        methods = ["maxent"] if world.mdp.horizon else ["maxent", "birl"]
        progress.update(task, advance=1, description="learn the reward back")
        for algo in methods:
            learned[algo], more = _learn(world, algo, arguments.seed)
            rows += more
        progress.update(task, advance=1, description="plot")
        written = _demo_plots(world, learned, arguments.out)
        arguments.out.mkdir(parents=True, exist_ok=True)
        demo_file = arguments.out / "demos.json"
        rl.data.save_trajectories(
            demo_file, world.demos, metadata={"env": arguments.env, "seed": arguments.seed}
        )
        written.append(demo_file)
        progress.update(task, advance=1)

    _print_table(console, f"rewardlearn demo: {world.mdp.name} (seed {arguments.seed})", rows)
    if world.mdp.grid_shape is None:
        console.print("no plots: this environment is not a grid world")
    console.print("wrote " + ", ".join(str(path) for path in written))
    return 0


def _irl(arguments: argparse.Namespace) -> int:
    _require_cli_extra()
    from rich.console import Console

    from rewardlearn import plotting

    console = Console()
    with _progress(console) as progress:
        task = progress.add_task("plan the expert and roll out demonstrations", total=2)
        world = _make_world(arguments)
        progress.update(task, advance=1, description=f"learn with {ALGORITHMS[arguments.algo]}")
        learner, rows = _learn(world, arguments.algo, arguments.seed)
        progress.update(task, advance=1)
    title = f"rewardlearn irl --algo {arguments.algo}: {world.mdp.name} (seed {arguments.seed})"
    _print_table(console, title, [("demonstrations", str(len(world.demos))), *rows])
    if world.mdp.grid_shape is not None:
        figure = plotting.plot_reward_comparison(
            world.mdp,
            {"true reward": world.true_reward, ALGORITHMS[arguments.algo]: learner.reward_},
        )
        console.print(
            f"wrote {plotting.save_figure(figure, arguments.out / f'{arguments.algo}.png')}"
        )
    return 0


def _demo_rows(world: _World, arguments: argparse.Namespace) -> list[tuple[str, str]]:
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


def _demo_plots(world: _World, learned: dict, out: Path) -> list[Path]:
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


def _serve(arguments: argparse.Namespace) -> int:
    from rewardlearn.humans import SessionManager
    from rewardlearn.web import serve

    settings = _session_settings(arguments)
    SessionManager(arguments.db, settings)  # bad settings fail here, before listening
    where = f"http://{arguments.host}:{arguments.port}/"
    if arguments.host not in ("127.0.0.1", "localhost", "::1"):
        print(f"warning: listening on {arguments.host}, reachable from other machines")
    print(f"rewardlearn serve: {where} (sessions in {arguments.db}); Ctrl-C stops", flush=True)
    serve(arguments.db, settings, host=arguments.host, port=arguments.port)
    return 0


def _ask(arguments: argparse.Namespace) -> int:
    from rewardlearn.humans import SessionManager
    from rewardlearn.humans.interactive import InvalidAnswerError
    from rewardlearn.humans.store import AlreadyAnsweredError
    from rewardlearn.humans.terminal import parse, render, render_estimate

    manager = SessionManager(arguments.db, _session_settings(arguments))
    if arguments.session is not None:
        manager.store.settings(arguments.session)  # an unknown token stops here
    token = arguments.session or manager.create()
    resume = f"rewardlearn ask --db {arguments.db} --session {token}"
    print(f"session {token}\n(resume later with: {resume})\n")
    state = manager.state(token)
    domain = manager.domain(token)
    while state["query"] is not None:
        print(render(state, domain))
        try:
            text = input("> ")
        except (EOFError, KeyboardInterrupt):
            print(f"\nStopped; every answer given is saved. Resume with: {resume}")
            return 0
        try:
            answer = parse(text, state["query"], domain)
        except ValueError as error:
            print(f"  not an answer: {error}")
            continue
        try:
            state = manager.answer(token, state["query"]["id"], answer)
        except AlreadyAnsweredError:
            print("  this question was answered elsewhere (the web page, say); moving on")
            state = manager.state(token)
            continue
        except InvalidAnswerError as error:
            print(f"  not an answer: {error}")
            continue
        print("saved. Current estimate (mean [95% interval]):")
        print(render_estimate(state) + "\n")
    print(render(state, domain))
    if arguments.export is not None:
        arguments.export.parent.mkdir(parents=True, exist_ok=True)
        from rewardlearn.data.io import atomic_write_text

        atomic_write_text(arguments.export, manager.export(token))
        print(f"wrote {arguments.export}")
    return 0


def _export(arguments: argparse.Namespace) -> int:
    from rewardlearn.data.io import atomic_write_text
    from rewardlearn.humans import SessionManager, SessionStore

    if not arguments.db.exists():
        raise ValueError(f"--db: no session store at {arguments.db}")
    store = SessionStore(arguments.db)
    try:
        settings = store.settings(arguments.session)
    except KeyError:
        raise ValueError(f"--session: {arguments.db} has no session with this token") from None
    manager = SessionManager(store, {k: settings[k] for k in ("env", "query")})
    arguments.out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(arguments.out, manager.export(arguments.session))
    print(f"wrote {arguments.out} ({len(manager.feedback(arguments.session))} feedback items)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

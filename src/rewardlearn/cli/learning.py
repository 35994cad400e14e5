"""``rewardlearn learn`` and ``rewardlearn experiment``: posteriors from files, experiments."""

from __future__ import annotations

import argparse

import numpy as np

import rewardlearn as rl
from rewardlearn.cli.common import print_table, progress_bar, require_cli_extra

__all__ = ["experiment_active", "learn_posterior"]


def learn_posterior(arguments: argparse.Namespace) -> int:
    """``rewardlearn learn``: the posterior of a saved feedback file, as a table and a plot."""
    require_cli_extra()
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
    with progress_bar(console) as progress:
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
    print_table(console, f"posterior mean and 95% interval ({arguments.feedback.name})", rows)
    from matplotlib.figure import Figure

    from rewardlearn import plotting

    figure = Figure(figsize=(2.6 * d, 2.4), layout="constrained")
    for i, ax in enumerate(figure.subplots(1, d, squeeze=False)[0]):
        ax.hist(belief.samples[:, i], bins=40, color="tab:blue")
        ax.set_title(str(names[i]))
        ax.set_yticks([])
    console.print(f"wrote {plotting.save_figure(figure, arguments.out / 'marginals.png')}")
    return 0


def experiment_active(arguments: argparse.Namespace) -> int:
    """``rewardlearn experiment active``: alignment against queries, as CSV and PNG."""
    require_cli_extra()
    import csv

    from matplotlib.figure import Figure
    from rich.console import Console

    from rewardlearn import plotting
    from rewardlearn.active.experiment import alignment_curves

    names = [name.strip() for name in arguments.acquisition.split(",") if name.strip()]
    if arguments.queries < 2 or arguments.seeds < 1:
        raise ValueError("--queries must be at least 2 and --seeds at least 1")
    console = Console()
    with progress_bar(console) as progress:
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
    print_table(console, f"alignment after {arguments.queries} queries (mean +- s.e.)", summary)
    console.print(f"wrote {table}, {picture}")
    return 0

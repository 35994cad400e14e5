"""``rewardlearn learn`` and ``rewardlearn experiment``: posteriors from files, experiments."""

from __future__ import annotations

import argparse
import sys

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
from rewardlearn.cli.envnames import env_names, resolve_env
from rewardlearn.cli.progress import advancing, posterior_steps

__all__ = ["experiment_active", "learn_posterior"]


ESS_LOW = 100
"""Effective sample sizes below this are too few to trust the intervals."""
RHAT_HIGH = 1.01
"""R-hat above this says the chains disagree (Vehtari et al. 2021)."""


def learn_posterior(arguments: argparse.Namespace) -> int:
    """``rewardlearn learn``: the posterior of a saved feedback file, as a table and a plot."""
    require_cli_extra()
    from rich.console import Console

    from rewardlearn import feedback as fb
    from rewardlearn import inference

    console = Console()
    existing_file(arguments.feedback, "--feedback")
    for flag, value in (("--samples", arguments.samples), ("--chains", arguments.chains),
                        ("--thin", arguments.thin)):  # fmt: skip
        if value < 1:
            raise UsageError(f"{flag}: expected a positive integer, got {value}")
    if arguments.burn_in < 0:
        raise UsageError(f"--burn-in: expected 0 or more steps, got {arguments.burn_in}")
    metadata = fb.feedback_metadata(arguments.feedback)
    env = arguments.env
    if env is None and metadata.get("env") in env_names():
        env = metadata["env"]  # the environment a session's answers were given in
    entry = resolve_env(env, "learn") if env is not None else None
    mdp = rl.envs.make(entry.registry_id) if entry and entry.registry_id else None
    try:
        items = fb.load_feedback(arguments.feedback, mdp=mdp)
    except ValueError as error:
        hint = ""
        if mdp is None:
            hint = " (demonstrations, critiques and E-stops need a grid --env, e.g. gridworld)"
        raise UsageError(f"--feedback: {flag_message(error)}{hint}") from None
    if not items:
        raise UsageError(f"--feedback: {arguments.feedback} holds no feedback")
    d = items[0].n_features
    prior = inference.unit_sphere(d) if arguments.prior == "sphere" else inference.gaussian(d)
    settings = {"n_samples": arguments.samples, "n_chains": arguments.chains,
                "burn_in": arguments.burn_in, "thin": arguments.thin}  # fmt: skip
    with progress_bar() as progress:
        task = progress.add_task(
            f"sampling the posterior of {len(items)} feedback item(s)",
            total=posterior_steps(**settings),
        )
        belief = inference.posterior(
            items, prior, rng=arguments.seed, progress=advancing(progress, task), **settings
        )
    try:
        diagnostics = belief.diagnostics()
    except ImportError:  # arviz comes with the 'bayes' extra
        diagnostics = {"rhat": np.full(d, np.nan), "ess": np.full(d, np.nan)}
        print("R-hat and ESS need arviz: pip install 'rewardlearn[bayes]'", file=sys.stderr)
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
    warning = mixing_warning(diagnostics["rhat"], diagnostics["ess"], arguments)
    if warning is not None:
        print(warning, file=sys.stderr)
    from rewardlearn import plotting

    picture = plotting.save_figure(
        marginals_figure(belief.samples, names), arguments.out / "marginals.png"
    )
    console.print(f"wrote {picture}")
    return 0


def mixing_warning(rhat, ess, arguments: argparse.Namespace) -> str | None:
    """One line saying the chains have not mixed and what to change, or None if they have."""
    rhat, ess = np.asarray(rhat, dtype=float), np.asarray(ess, dtype=float)
    problems = []
    if np.any(rhat > RHAT_HIGH):
        problems.append(f"R-hat up to {np.nanmax(rhat):.2f} > {RHAT_HIGH}")
    if np.any(ess < ESS_LOW):
        problems.append(f"effective sample size as low as {np.nanmin(ess):.0f} < {ESS_LOW}")
    if not problems:
        return None
    return (
        f"warning: the chains have not mixed ({', '.join(problems)}), so the means and "
        f"intervals are unreliable (the posterior may have several modes); run longer: more "
        f"--samples (now {arguments.samples}), --burn-in (now {arguments.burn_in}), "
        f"--chains (now {arguments.chains}) or --thin (now {arguments.thin})"
    )


def marginals_figure(samples: np.ndarray, names: list):
    """Histograms of each weight's posterior samples, one panel per weight."""
    from matplotlib.figure import Figure

    d = samples.shape[1]
    figure = Figure(figsize=(2.6 * d, 2.6), layout="constrained")
    for i, ax in enumerate(figure.subplots(1, d, squeeze=False)[0]):
        ax.hist(samples[:, i], bins=40, color="tab:blue")
        ax.set_title(str(names[i]))
        ax.set_xlabel("weight")
        ax.set_yticks([])
    figure.axes[0].set_ylabel("posterior samples")
    return figure


def experiment_active(arguments: argparse.Namespace) -> int:
    """``rewardlearn experiment active``: alignment against queries, as CSV and PNG."""
    require_cli_extra()
    import csv

    from matplotlib.figure import Figure
    from rich.console import Console

    from rewardlearn import plotting
    from rewardlearn.active.experiment import alignment_curves

    names = [name.strip() for name in arguments.acquisition.split(",") if name.strip()]
    if arguments.queries < 2:
        raise UsageError(f"--queries: expected at least 2, got {arguments.queries}")
    if arguments.seeds < 1:
        raise UsageError(f"--seeds: expected at least 1, got {arguments.seeds}")
    resolve_env(arguments.env, "experiment active")
    from rewardlearn.active.selection import acquisition_function

    for name in names:
        try:
            acquisition_function(name)
        except ValueError as error:
            raise UsageError(flag_message(error)) from None
    console = Console()
    with progress_bar() as progress:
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

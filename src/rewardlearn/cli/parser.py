"""The options of every command, with their defaults and valid choices in ``--help``."""

from __future__ import annotations

import argparse
from pathlib import Path

import rewardlearn as rl
from rewardlearn.cli.common import DEFAULT_DB
from rewardlearn.cli.envnames import env_help

__all__ = ["build_parser"]


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Help that shows each option's default and, for a fixed set, every valid choice."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if action.choices is not None and action.metavar is not None and "one of" not in text:
            text += f" (one of: {', '.join(str(choice) for choice in action.choices)})"
        if (
            action.default is None
            or action.default is argparse.SUPPRESS
            or isinstance(action.default, bool)
            or "default" in text
            or not action.option_strings
        ):
            return text.replace("%", "%%")
        return text.replace("%", "%%") + " (default: %(default)s)"


def _command(commands, name: str, description: str) -> argparse.ArgumentParser:
    return commands.add_parser(
        name, help=description, description=description, formatter_class=HelpFormatter
    )


def build_parser() -> argparse.ArgumentParser:
    """The ``rewardlearn`` argument parser."""
    from rewardlearn.active import ACQUISITIONS
    from rewardlearn.cli.deep import imitate_arguments
    from rewardlearn.cli.rlhf import rlhf_arguments
    from rewardlearn.cli.sessions import session_arguments
    from rewardlearn.cli.sweep import add_sweep_parser
    from rewardlearn.cli.teach import add_teach_parser
    from rewardlearn.cli.worlds import ALGORITHMS, world_arguments

    parser = argparse.ArgumentParser(
        prog="rewardlearn", description="Learn reward functions from human feedback.",
        formatter_class=HelpFormatter,
    )  # fmt: skip
    parser.add_argument("--version", action="version", version=f"rewardlearn {rl.__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    demo = _command(commands, "demo", "plan an expert, roll out demonstrations, learn the "
                    "reward back, print and plot")  # fmt: skip
    world_arguments(demo, "demo")
    demo.add_argument("--out", type=Path, default=Path("demo-output"),
                      help="folder for the PNGs and demos.json")  # fmt: skip

    irl = _command(commands, "irl", "learn a reward from demonstrations and compare it with "
                   "the true one")  # fmt: skip
    irl.add_argument("--algo", choices=list(ALGORITHMS), default="maxent", metavar="METHOD",
                     help="the IRL method")  # fmt: skip
    world_arguments(irl, "irl")
    irl.add_argument("--out", type=Path, default=Path("irl-output"),
                     help="folder for the reward heatmaps")  # fmt: skip
    irl.add_argument(
        "--save-reward",
        type=Path,
        default=None,
        metavar="FILE.npz",
        help="also write the learned reward (weights, reward array, env name)",
    )

    evaluate = _command(commands, "evaluate", "plan with a reward saved by `irl "
                        "--save-reward` and judge it against the true one")  # fmt: skip
    evaluate.add_argument(
        "--reward",
        type=Path,
        required=True,
        metavar="FILE.npz",
        help="a reward file written by `rewardlearn irl --save-reward`",
    )
    evaluate.add_argument("--env", default=None, metavar="NAME",
                          help=env_help("evaluate", "the file's"))  # fmt: skip
    evaluate.add_argument(
        "--seed", type=int, default=None, help="seed of the world (default: the file's)"
    )
    evaluate.add_argument("--out", type=Path, default=Path("irl-output"),
                          help="folder for the heatmap")  # fmt: skip

    learn = _command(commands, "learn", "fit a posterior over reward weights from a saved "
                     "feedback file")  # fmt: skip
    learn.add_argument(
        "--feedback",
        type=Path,
        required=True,
        metavar="FILE",
        help="a JSON-lines feedback file (`rewardlearn export` writes one)",
    )
    learn.add_argument(
        "--env",
        default=None,
        metavar="NAME",
        help=env_help("learn", "the file's, needed for demonstrations"),
    )
    learn.add_argument("--prior", choices=("sphere", "gaussian"), default="sphere",
                       help="prior over the weights")  # fmt: skip
    learn.add_argument("--samples", type=int, default=4000, help="posterior samples to keep")
    learn.add_argument("--chains", type=int, default=4, help="Markov chains run together")
    learn.add_argument("--burn-in", type=int, default=500,
                       help="steps per chain discarded first")  # fmt: skip
    learn.add_argument("--thin", type=int, default=4, help="keep every THIN-th step")
    learn.add_argument("--seed", type=int, default=0, help="seed of the sampler")
    learn.add_argument("--out", type=Path, default=Path("learn-output"),
                       help="folder for the marginals plot")  # fmt: skip

    experiment = _command(commands, "experiment", "run a reproducible experiment")
    kinds = experiment.add_subparsers(dest="experiment", required=True, metavar="EXPERIMENT")
    active = kinds.add_parser(
        "active", help="alignment against queries for acquisition functions",
        description="alignment against queries for acquisition functions",
        formatter_class=HelpFormatter,
    )  # fmt: skip
    from rewardlearn.active.experiment import DEFAULT_PAIRS, DEFAULT_TRAJECTORIES

    active.add_argument(
        "--env", default="driver", metavar="NAME",
        help="environment: driver, gridworld or a FeatureGrid-*/LavaWorld-v0 registry id "
        "(`rewardlearn envs` describes each)",
    )  # fmt: skip
    active.add_argument(
        "--query", default="comparison", metavar="KIND",
        choices=("comparison", "optimised", "state", "critique"),
        help="what is asked: comparison (a pool of pairs), optimised (Driver: both "
        "trajectories' controls optimised), state (grids: the action in a state), critique "
        "(grids: good and bad marks on a trajectory)",
    )  # fmt: skip
    active.add_argument(
        "--acquisition", default=None, metavar="NAME[,NAME...]",
        help=f"comma-separated acquisition functions, of: {', '.join(sorted(ACQUISITIONS))} "
        "(default: mutual_information,volume_removal,volume_removal_rss17,random; for "
        "optimised pairs mutual_information,volume_removal_rss17,random); for state queries "
        "active_var, max_entropy, random (default: active_var,random); for critiques "
        "max_entropy, random (default: max_entropy,random)",
    )  # fmt: skip
    active.add_argument("--queries", type=int, default=30, help="answers per run")
    active.add_argument("--seeds", type=int, default=10, help="runs per acquisition function")
    active.add_argument(
        "--n-trajectories", type=int, default=DEFAULT_TRAJECTORIES,
        help="random trajectories per pool (paired, or shown for critiques)",
    )  # fmt: skip
    active.add_argument(
        "--n-pairs", type=int, default=None,
        help=f"pairs drawn from them (default: {DEFAULT_PAIRS:,} or every pair, if fewer)",
    )  # fmt: skip
    active.add_argument("--samples", type=int, default=1000, help="posterior samples")
    active.add_argument("--out", type=Path, default=Path("experiment-output"),
                        help="folder for the CSV and PNG")  # fmt: skip

    imitate_arguments(_command(commands, "imitate", "imitate demonstrations in a gymnasium "
                               "env (bc, gail, airl): curve, reward, policy"))  # fmt: skip
    rlhf_arguments(_command(commands, "rlhf", "learn a reward and policy from a simulated "
                            "teacher's or a person's comparisons in a gymnasium env"))  # fmt: skip
    add_teach_parser(commands)
    add_sweep_parser(commands)

    _command(commands, "envs", "list every --env name and what each command can do with it")

    serve = _command(commands, "serve", "run the web page where a person answers queries "
                     "(needs the 'web' extra)")  # fmt: skip
    session_arguments(serve, "serve")
    serve.add_argument("--host", default="127.0.0.1", help="address to listen on (loopback)")
    serve.add_argument("--port", type=int, default=8000, help="port; 0 picks a free one")
    serve.add_argument("--study", type=Path, default=None, metavar="FILE",
                       help="a study file: conditions and an experimenter page")  # fmt: skip

    ask = _command(commands, "ask", "answer a session's queries in the terminal")
    session_arguments(ask, "ask")
    ask.add_argument("--session", default=None, metavar="TOKEN",
                     help="token of a session to resume")  # fmt: skip
    ask.add_argument("--export", type=Path, default=None, metavar="FILE",
                     help="write the feedback here at the end")  # fmt: skip

    export = _command(commands, "export", "write a stored session's feedback dataset")
    export.add_argument("--db", type=Path, default=Path(DEFAULT_DB), help="the session store")
    export.add_argument("--session", required=True, metavar="TOKEN",
                        help="token of the session")  # fmt: skip
    export.add_argument("--out", type=Path, required=True, metavar="FILE",
                        help="the JSON-lines file to write")  # fmt: skip
    return parser

"""Learned rewards as files, which ``irl --save-reward`` writes and ``evaluate`` reads.

A reward file is a NumPy ``.npz`` archive holding ``format`` (``"rewardlearn.reward"``),
``version`` (1), ``env`` (the registered environment), ``seed`` (the world's seed),
``method`` (the IRL method), ``reward`` (the learned reward, ``(S,)`` or ``(S, A)``) and,
for linear rewards, ``weights`` (``(d,)``). It loads with ``numpy.load(path)``; no pickles.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import NamedTuple

import numpy as np

from rewardlearn.cli.common import UsageError, existing_file

__all__ = ["FORMAT", "SavedReward", "evaluate", "load_reward", "save_reward"]

FORMAT = "rewardlearn.reward"
VERSION = 1


class SavedReward(NamedTuple):
    """What a reward file holds."""

    env: str
    seed: int
    method: str
    reward: np.ndarray
    weights: np.ndarray | None


def save_reward(path: Path, learner, world, method: str) -> Path:
    """Write ``learner``'s reward (and weights, if linear) with the world's name and seed.

    Args:
        path: The ``.npz`` file to write (its folder is created).
        learner: A fitted estimator with ``reward_`` and possibly ``weights_``.
        world: The :class:`rewardlearn.cli.worlds.World` it was fitted in.
        method: The ``--algo`` name.

    Returns:
        The path written.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {
        "format": np.array(FORMAT), "version": np.array(VERSION), "env": np.array(world.env),
        "seed": np.array(world.seed), "method": np.array(method),
        "reward": np.asarray(learner.reward_, dtype=float),
    }  # fmt: skip
    weights = getattr(learner, "weights_", None)
    if weights is not None:
        arrays["weights"] = np.asarray(weights, dtype=float)
    temporary = path.with_name(f".{path.name}.tmp.npz")
    try:
        with open(temporary, "wb") as handle:
            np.savez(handle, **arrays)
        os.replace(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)
    return path


def load_reward(path: Path, flag: str = "--reward") -> SavedReward:
    """Read a reward file written by :func:`save_reward`.

    Raises:
        UsageError: Naming ``flag`` where the file is missing or not a reward file.
    """
    existing_file(path, flag)
    try:
        with np.load(path, allow_pickle=False) as archive:
            contents = {name: archive[name] for name in archive.files}
    except (OSError, ValueError):
        raise UsageError(
            f"{flag}: {path} is not a reward file (expected the .npz `irl --save-reward` writes)"
        ) from None
    if str(contents.get("format", "")) != FORMAT:
        raise UsageError(f"{flag}: {path} is not a reward file (`irl --save-reward` writes one)")
    if int(contents.get("version", -1)) != VERSION:
        raise UsageError(f"{flag}: {path} has version {contents.get('version')}, not {VERSION}")
    missing = {"env", "seed", "method", "reward"} - set(contents)
    if missing:
        raise UsageError(f"{flag}: {path} lacks {', '.join(sorted(missing))}")
    return SavedReward(
        str(contents["env"]), int(contents["seed"]), str(contents["method"]),
        contents["reward"], contents.get("weights"),
    )  # fmt: skip


def evaluate(arguments: argparse.Namespace) -> int:
    """``rewardlearn evaluate``: plan with a saved reward and judge it against the truth."""
    from rich.console import Console

    import rewardlearn as rl
    from rewardlearn import plotting
    from rewardlearn.cli.common import print_table, require_cli_extra
    from rewardlearn.cli.envnames import resolve_env
    from rewardlearn.cli.figures import comparison_figure
    from rewardlearn.cli.worlds import World, build_mdp, judge
    from rewardlearn.envs.shapes import batch_of_one

    require_cli_extra()
    saved = load_reward(arguments.reward)
    entry = resolve_env(arguments.env or saved.env, "evaluate")
    seed = saved.seed if arguments.seed is None else arguments.seed
    mdp = build_mdp(entry.registry_id, seed)
    if saved.reward.shape[0] != mdp.n_states:
        raise UsageError(
            f"--reward: a reward over {saved.reward.shape[0]} states does not fit "
            f"{entry.name} ({mdp.n_states} states)"
        )
    true_reward = mdp.reward(mdp.true_weights)
    world = World(entry.registry_id, seed, mdp, true_reward, None, None, [])
    policy = rl.planning.value_iteration(mdp, batch_of_one(mdp, saved.reward)).policy[0]
    name = f"saved {saved.method}"
    console = Console()
    rows = [("reward file", str(arguments.reward)), *judge(world, name, policy, saved.weights)]
    print_table(console, f"rewardlearn evaluate: {mdp.name} (seed {seed})", rows)
    if mdp.grid_shape is not None and saved.reward.ndim == 1:
        figure = comparison_figure(mdp, {"true reward": true_reward, name: saved.reward})
        console.print(f"wrote {plotting.save_figure(figure, arguments.out / 'evaluate.png')}")
    return 0

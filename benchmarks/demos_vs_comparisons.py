"""5 demonstrations against 1 demonstration + 15 comparisons, as Biyik et al. compare.

The measure (after Biyik et al., IJRR 2021) is the alignment of the posterior mean with the
planted weights.

Run: python benchmarks/demos_vs_comparisons.py [--seeds N]

The task is fixed in advance and not tuned: a 6x6 grid world (gamma 0.9) whose 4 features
are Gaussian (so every weight matters), demonstrations of 12 steps from the soft-optimal
policy of the true reward, and comparisons between pairs of 12-step trajectories of the
uniform random policy, answered by a Boltzmann teacher with beta 1. Both posteriors use the
uniform prior on the sphere and the same sampler settings.
"""

from __future__ import annotations

import argparse

import numpy as np

import rewardlearn as rl
from rewardlearn.feedback import Comparison, Demonstration
from rewardlearn.humans import BoltzmannTeacher
from rewardlearn.inference import posterior


def task(seed: int):
    rng = np.random.default_rng(seed)
    grid = rl.envs.feature_gridworld(6, 4, gamma=0.9, rng=seed)
    features = rng.normal(size=(grid.n_states, 4))
    weights = rng.normal(size=4)
    weights /= np.linalg.norm(weights)
    mdp = grid.replace(features=features, true_weights=weights)
    expert = rl.planning.soft_value_iteration(mdp, mdp.reward(weights)).policy
    return mdp, expert


def run(seed: int) -> tuple[float, float]:
    mdp, expert = task(seed)
    demos = rl.data.rollouts(mdp, expert, 5, 12, rng=seed + 1)
    random_trajectories = rl.data.rollouts(mdp, np.full((36, 5), 0.2), 30, 12, rng=seed + 2)
    pairs = rl.data.trajectory_features(mdp, random_trajectories).reshape(15, 2, 4)
    answers = BoltzmannTeacher(mdp.true_weights, beta=1.0, rng=seed + 3).answer(Comparison(pairs))
    options = {"n_samples": 1000, "burn_in": 300, "thin": 1, "rng": seed}
    demos_only = posterior(Demonstration(mdp, demos), **options)
    mixed = posterior([Demonstration(mdp, demos[:1]), answers], **options)
    return (
        float(rl.metrics.alignment(demos_only.mean(), mdp.true_weights)),
        float(rl.metrics.alignment(mixed.mean(), mdp.true_weights)),
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    results = np.array([run(seed) for seed in range(parser.parse_args().seeds)])
    for name, column in (("5 demonstrations", 0), ("1 demonstration + 15 comparisons", 1)):
        values = results[:, column]
        error = values.std(ddof=1) / np.sqrt(len(values))
        print(
            f"{name}: alignment {values.mean():.3f} +- {error:.3f} (mean +- s.e. over "
            f"{len(values)} seeds; per seed {np.round(values, 3).tolist()})"
        )


if __name__ == "__main__":
    main()

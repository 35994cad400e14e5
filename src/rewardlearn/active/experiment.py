"""The alignment-versus-queries experiment of the active reward learning literature.

For each seed: true weights uniform on the sphere, a Boltzmann teacher with beta 1, a pool
of pairwise queries between random trajectories (never a trajectory with itself), one
random first answer, then one query per step chosen by each acquisition function. After
every answer the alignment is the mean over posterior samples of ``cos(w_true, w)``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from rewardlearn._validation import check_positive_int
from rewardlearn.active.selection import ActiveLearner, acquisition_function
from rewardlearn.envs.driver import DriverTask
from rewardlearn.feedback.choices import Comparison
from rewardlearn.inference.belief import posterior
from rewardlearn.teachers import BoltzmannTeacher

__all__ = ["ENVIRONMENTS", "alignment_curves"]

ENVIRONMENTS = ("driver",)


def _mean_cosine(samples: np.ndarray, truth: np.ndarray) -> float:
    unit = samples / np.linalg.norm(samples, axis=1, keepdims=True)
    return float(np.mean(unit @ truth))


def alignment_curves(
    acquisitions: Sequence[str],
    *,
    env: str = "driver",
    queries: int = 30,
    seeds: int = 10,
    n_trajectories: int = 40,
    n_pairs: int = 780,
    n_samples: int = 1000,
    progress: Callable[[], None] | None = None,
) -> list[dict]:
    """Run the experiment; returns rows ``{acquisition, seed, queries, alignment}``.

    Args:
        acquisitions: Names from :data:`rewardlearn.active.ACQUISITIONS`.
        env: Query domain (``"driver"``).
        queries: Answers per run, the random first one included.
        seeds: Runs per acquisition; seed s uses the same truth and pool for every method.
        n_trajectories: Random trajectories per pool.
        n_pairs: Pairs drawn from them.
        n_samples: Posterior samples.
        progress: Called once per answered query (for a progress bar).
    """
    if not isinstance(env, str) or env not in ENVIRONMENTS:
        raise ValueError(f"env: expected one of {ENVIRONMENTS}, got {env!r}")
    if isinstance(acquisitions, (str, bytes)) or not hasattr(acquisitions, "__iter__"):
        raise TypeError(
            f"acquisitions: expected a sequence of acquisition names, got "
            f"{type(acquisitions).__name__}"
        )
    acquisitions = list(acquisitions)
    for name in acquisitions:
        acquisition_function(name)
    queries, seeds = check_positive_int(queries, "queries"), check_positive_int(seeds, "seeds")
    n_trajectories = check_positive_int(n_trajectories, "n_trajectories")
    if n_trajectories < 2:
        raise ValueError(f"n_trajectories: expected at least 2 to pair, got {n_trajectories}")
    n_pairs = check_positive_int(n_pairs, "n_pairs")
    n_samples = check_positive_int(n_samples, "n_samples")
    if progress is not None and not callable(progress):
        raise TypeError(f"progress: expected a callable or None, got {type(progress).__name__}")
    rows = []
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        truth = rng.normal(size=DriverTask.n_features)
        truth /= np.linalg.norm(truth)
        task = DriverTask(rng=seed)
        pool = Comparison(task.candidate_pairs(n_trajectories, n_pairs))
        first_query = Comparison(task.candidate_pairs(2, 1))
        for name in acquisitions:
            teacher = BoltzmannTeacher(truth, beta=1.0, rng=seed)
            belief = posterior(
                teacher.answer(first_query), n_samples=n_samples, burn_in=300, thin=1, rng=seed
            )  # every step kept, in the updates too: the published curves were made so
            learner = ActiveLearner(belief, pool, name, teacher, rng=seed)
            rows.append({"acquisition": name, "seed": seed, "queries": 1,
                         "alignment": _mean_cosine(learner.belief.samples, truth)})  # fmt: skip
            for asked in range(2, queries + 1):
                learner.step()
                rows.append({"acquisition": name, "seed": seed, "queries": asked,
                             "alignment": _mean_cosine(learner.belief.samples, truth)})  # fmt: skip
                if progress is not None:
                    progress()
    return rows

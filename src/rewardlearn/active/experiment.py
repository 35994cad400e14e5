"""The alignment-versus-queries experiment of the active reward learning literature.

For each seed: true weights uniform on the sphere, a Boltzmann teacher, one random first
answer, then one query per step chosen by each acquisition function. After every answer the
alignment is the mean over posterior samples of ``cos(w_true, w)``, and on the grid worlds
also the policy loss of the posterior mean's optimal policy.

- Driver (Sadigh et al., RSS 2017; Biyik & Sadigh, CoRL 2018), teacher beta 1:
  ``"comparison"`` picks from a pool of pairs of random trajectories (never a trajectory
  with itself); ``"optimised"`` optimises both trajectories' controls for the acquisition
  (:func:`rewardlearn.active.optimise_pair`; ``random`` draws random controls).
- Feature grid worlds: comparisons of random trajectories, state queries (ActiveVaR, Brown,
  Cui & Niekum CoRL 2018) and critiques (Cui & Niekum ICRA 2018); see
  :mod:`rewardlearn.active.experiment_grid`.

The posterior is sampled by Metropolis-Hastings with every step kept (``thin=1``), in the
updates too: the published Driver curves were made so.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from rewardlearn._validation import check_positive_int
from rewardlearn.active.continuous import optimise_pair
from rewardlearn.active.experiment_grid import (
    CRITIQUE_ACQUISITIONS,
    STATE_ACQUISITIONS,
    grid_environments,
    grid_run,
)
from rewardlearn.active.selection import ActiveLearner, acquisition_function
from rewardlearn.envs.driver import DriverTask
from rewardlearn.feedback.choices import Comparison
from rewardlearn.inference.belief import posterior
from rewardlearn.teachers import BoltzmannTeacher

__all__ = [
    "DEFAULT_PAIRS",
    "DEFAULT_TRAJECTORIES",
    "QUERY_KINDS",
    "alignment_curves",
    "check_settings",
    "driver_run",
    "environments",
    "query_acquisitions",
]

DEFAULT_TRAJECTORIES = 400
"""Random trajectories per pool. With 40 (and 780 pairs) Driver's curves fell short of the
published ones (Sadigh et al. RSS 2017; Biyik & Sadigh CoRL 2018); over 10 seeds, after 20
queries, 200 and 5,000 pairs gave mutual information 0.82, RSS 2017 volume removal 0.85 and
random 0.56, and 400 and 10,000 pairs 0.89, 0.87 and 0.57, against the published 0.87, 0.85
and 0.58 (see the README)."""
DEFAULT_PAIRS = 10_000
"""Pairs drawn from the pool's trajectories (at most all of them)."""
QUERY_KINDS = {
    "driver": ("comparison", "optimised"),
    "grid": ("comparison", "state", "critique"),
}
"""The query kinds of each kind of environment."""
OPTIMISER_RESTARTS = 3
"""Random starts of L-BFGS-B per optimised query."""


def environments() -> tuple[str, ...]:
    """Every ``env`` the experiment accepts: ``"driver"`` and the registered grid worlds."""
    return ("driver", *grid_environments())


def query_acquisitions(query: str) -> tuple[str, ...]:
    """The acquisition names that can choose queries of kind ``query``."""
    if query == "state":
        return STATE_ACQUISITIONS
    if query == "critique":
        return tuple(CRITIQUE_ACQUISITIONS)
    from rewardlearn.active.acquisition import ACQUISITIONS

    return tuple(ACQUISITIONS)


def _mean_cosine(samples: np.ndarray, truth: np.ndarray) -> float:
    unit = samples / np.linalg.norm(samples, axis=1, keepdims=True)
    return float(np.mean(unit @ truth))


def _check_acquisitions(acquisitions, query: str) -> list[str]:
    if isinstance(acquisitions, (str, bytes)) or not hasattr(acquisitions, "__iter__"):
        raise TypeError(
            f"acquisitions: expected a sequence of acquisition names, got "
            f"{type(acquisitions).__name__}"
        )
    acquisitions = list(acquisitions)
    if not acquisitions:
        raise ValueError("acquisitions: expected at least one acquisition name")
    allowed = query_acquisitions(query)
    for name in acquisitions:
        if query in ("comparison", "optimised"):
            acquisition_function(name)  # "acquisition: unknown ..." naming the choices
        elif not isinstance(name, str) or name not in allowed:
            raise ValueError(
                f"acquisition: {name!r} cannot choose {query} queries; expected one of "
                f"{', '.join(allowed)}"
            )
    return acquisitions


def _check_pool(n_trajectories, n_pairs, query: str) -> tuple[int, int]:
    n_trajectories = check_positive_int(n_trajectories, "n_trajectories")
    if query == "comparison" and n_trajectories < 2:
        raise ValueError(f"n_trajectories: expected at least 2 to pair, got {n_trajectories}")
    most = n_trajectories * (n_trajectories - 1) // 2
    if n_pairs is None:
        return n_trajectories, min(DEFAULT_PAIRS, max(most, 1))
    n_pairs = check_positive_int(n_pairs, "n_pairs")
    if query == "comparison" and n_pairs > most:
        raise ValueError(
            f"n_pairs: at most {most} distinct pairs of {n_trajectories} trajectories, got "
            f"{n_pairs}"
        )
    return n_trajectories, n_pairs


def check_settings(
    acquisitions: Sequence[str],
    *,
    env: str = "driver",
    query: str = "comparison",
    queries: int = 30,
    seeds: int = 10,
    n_trajectories: int = DEFAULT_TRAJECTORIES,
    n_pairs: int | None = None,
    n_samples: int = 1000,
) -> tuple[list[str], dict]:
    """The checked arguments of :func:`alignment_curves`, without running anything.

    Returns:
        The acquisition names, and a dict of the settings (``n_pairs`` resolved, and
        ``family``: ``"driver"`` or ``"grid"``).

    Raises:
        TypeError, ValueError: As :func:`alignment_curves`.
    """
    if not isinstance(env, str) or env not in environments():
        raise ValueError(f"env: expected one of {', '.join(environments())}, got {env!r}")
    family = "driver" if env == "driver" else "grid"
    if not isinstance(query, str) or query not in QUERY_KINDS[family]:
        raise ValueError(
            f"query: {env} takes the query kinds {', '.join(QUERY_KINDS[family])}, got {query!r}"
        )
    acquisitions = _check_acquisitions(acquisitions, query)
    queries, seeds = check_positive_int(queries, "queries"), check_positive_int(seeds, "seeds")
    n_trajectories, n_pairs = _check_pool(n_trajectories, n_pairs, query)
    if query == "critique" and n_trajectories < queries:
        raise ValueError(
            f"n_trajectories: {queries} critiques need at least as many trajectories to show, "
            f"got {n_trajectories}"
        )
    n_samples = check_positive_int(n_samples, "n_samples")
    return acquisitions, {"env": env, "query": query, "family": family, "queries": queries,
                          "seeds": seeds, "n_trajectories": n_trajectories, "n_pairs": n_pairs,
                          "n_samples": n_samples}  # fmt: skip


def alignment_curves(
    acquisitions: Sequence[str],
    *,
    env: str = "driver",
    query: str = "comparison",
    queries: int = 30,
    seeds: int = 10,
    n_trajectories: int = DEFAULT_TRAJECTORIES,
    n_pairs: int | None = None,
    n_samples: int = 1000,
    progress: Callable[[], None] | None = None,
) -> list[dict]:
    """Run the experiment; returns rows ``{acquisition, seed, queries, alignment}``.

    On a grid world every row has ``policy_loss`` too.

    Args:
        acquisitions: Names from :data:`rewardlearn.active.ACQUISITIONS` for comparisons
            (pools or optimised); ``active_var``, ``max_entropy`` or ``random`` for state
            queries; ``max_entropy`` or ``random`` for critiques (see
            :func:`query_acquisitions`).
        env: ``"driver"`` or a registered grid world (see :func:`environments`).
        query: The query kind: ``"comparison"`` or ``"optimised"`` on Driver;
            ``"comparison"``, ``"state"`` or ``"critique"`` on a grid.
        queries: Answers per run, the random first one included.
        seeds: Runs per acquisition; seed s uses the same truth and pool for every method.
        n_trajectories: Random trajectories per pool (paired for comparisons, shown for
            critiques; unused by state and optimised queries).
        n_pairs: Pairs drawn from them, at most ``n_trajectories * (n_trajectories - 1) / 2``
            (default: 10,000 or all of them, whichever is fewer).
        n_samples: Posterior samples.
        progress: Called once per answered query after the first (for a progress bar).

    Raises:
        TypeError: If ``acquisitions`` is not a sequence of names or ``progress`` is not
            callable.
        ValueError: Naming the argument: an unknown environment, query kind or
            acquisition (or one that cannot choose that kind), a count below 1, more pairs
            than the trajectories make, or fewer trajectories than critiques.
    """
    acquisitions, settings = check_settings(
        acquisitions, env=env, query=query, queries=queries, seeds=seeds,
        n_trajectories=n_trajectories, n_pairs=n_pairs, n_samples=n_samples,
    )  # fmt: skip
    if progress is not None and not callable(progress):
        raise TypeError(f"progress: expected a callable or None, got {type(progress).__name__}")
    family, seeds = settings.pop("family"), settings.pop("seeds")
    env, query = settings.pop("env"), settings.pop("query")
    settings["progress"] = progress
    rows = []
    for seed in range(seeds):
        for name in acquisitions:
            if family == "grid":
                rows += grid_run(env, query, name, seed, **settings)
            else:
                rows += _driver_run(query, name, seed, **settings)
    return rows


def _driver_run(query, name, seed, *, queries, n_trajectories, n_pairs, n_samples, progress):
    """One acquisition's rows on one Driver seed (the same truth and pool for every method)."""
    rng = np.random.default_rng(seed)
    truth = rng.normal(size=DriverTask.n_features)
    truth /= np.linalg.norm(truth)
    task = DriverTask(rng=seed)
    if query == "comparison":
        pool = Comparison(task.candidate_pairs(n_trajectories, n_pairs))
    first_query = Comparison(task.candidate_pairs(2, 1))
    teacher = BoltzmannTeacher(truth, beta=1.0, rng=seed)
    belief = posterior(
        teacher.answer(first_query), n_samples=n_samples, burn_in=300, thin=1, rng=seed
    )
    rows = [{"acquisition": name, "seed": seed, "queries": 1,
             "alignment": _mean_cosine(belief.samples, truth)}]  # fmt: skip
    if query == "comparison":
        learner = ActiveLearner(belief, pool, name, teacher, rng=seed)
    generator = np.random.default_rng([seed, 3])
    for asked in range(2, queries + 1):
        if query == "comparison":
            learner.step()
            belief = learner.belief
        else:
            if name == "random":
                controls = generator.uniform(-1.0, 1.0, size=(2, task.n_controls))
                shown = Comparison(task.features(controls)[None])
            else:
                _, shown = optimise_pair(
                    task, belief, acquisition=name, restarts=OPTIMISER_RESTARTS, rng=generator
                )
            belief = belief.update(teacher.answer(shown), rng=generator)
        rows.append({"acquisition": name, "seed": seed, "queries": asked,
                     "alignment": _mean_cosine(belief.samples, truth)})  # fmt: skip
        if progress is not None:
            progress()
    return rows


driver_run = _driver_run
"""One acquisition's rows on one Driver seed, as :func:`alignment_curves` makes them
(arguments checked there, or by :func:`check_settings`)."""

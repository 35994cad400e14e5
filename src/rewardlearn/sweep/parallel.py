"""Independent MCMC posteriors and policy rollouts as Ray tasks, equal to their serial runs.

What is identical, and why:

- :func:`posteriors` runs :func:`rewardlearn.inference.posterior` once per seed on the
  same feedback and settings. Each run draws only from its own generator
  (``numpy.random.default_rng(seed)``) and the sampler is plain numpy on one process, so
  the Ray path returns, seed for seed, beliefs whose ``samples``, ``chains``,
  ``log_density``, ``betas`` and ``acceptance_rate`` are bitwise equal to those of the
  serial path (``engine="serial"``) for the same seeds, in the order of the seeds;
  :func:`pooled_samples` concatenates them in that order, so the pooled draws are
  identical too. This is *not* the same as one ``posterior(..., n_chains=k * c)`` call:
  the chains of one call share one generator and step together, so splitting one call's
  chains into groups changes every draw. Parallelism is over independent runs (seeds),
  each with its own ``n_chains`` chains.
- :func:`rollouts` samples episodes in groups, one seed per group
  (:func:`rewardlearn.data.rollouts` with ``rng=seed``, ``episodes`` episodes each).
  The Ray path returns, group by group in the order of the seeds, trajectories whose
  states, actions, rewards and ``terminated`` flags are equal to the serial path's. It is
  not equal to one ``rollouts(mdp, policy, n)`` call: that steps all ``n`` episodes
  together from one generator, so the i-th episode's draws depend on ``n``. With
  ``episodes=1`` every episode has its own seed, which is what lets one episode be
  replayed alone.

Float results may differ in the last bits only if the machines' numpy builds differ (BLAS
kernels); on one machine and one environment they are bitwise equal, which the tests check.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rewardlearn.sweep.runner import require_ray

__all__ = ["pooled_samples", "posteriors", "rollouts"]


def _check_seeds(seeds) -> list[int]:
    if isinstance(seeds, (str, bytes)) or not isinstance(seeds, Sequence):
        raise TypeError(f"seeds: expected a sequence of ints, got {type(seeds).__name__}")
    seeds = list(seeds)
    if not seeds:
        raise ValueError("seeds: expected at least one seed")
    for seed in seeds:
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seeds: expected non-negative integers, got {seed!r}")
    return [int(seed) for seed in seeds]


def _check_engine(engine: str) -> None:
    if engine not in ("serial", "ray"):
        raise ValueError(f"engine: expected 'serial' or 'ray', got {engine!r}")


def _map(function, shared, seeds: list[int], engine: str) -> list:
    """``[function(shared, seed) for seed in seeds]``, here or as Ray tasks (one per seed)."""
    if engine == "serial":
        return [function(shared, seed) for seed in seeds]
    ray = require_ray()
    if not ray.is_initialized():
        raise RuntimeError("engine: 'ray' needs ray.init() first (a local or joined cluster)")
    task = ray.remote(num_cpus=1)(function)
    reference = ray.put(shared)  # sent to the object store once, not once per task
    return ray.get([task.remote(reference, seed) for seed in seeds])


def _one_posterior(shared, seed: int):
    from rewardlearn.inference import posterior

    feedback, prior, settings = shared
    return posterior(feedback, prior, rng=seed, **settings)


def posteriors(feedback, seeds, prior=None, *, engine: str = "serial", **settings) -> list:
    """One :func:`rewardlearn.inference.posterior` per seed, here or as Ray tasks.

    Args:
        feedback: A Feedback or a sequence of them (as ``posterior`` takes).
        seeds: The seeds, one run each (each with ``n_chains`` chains of its own).
        prior: The prior (``posterior``'s default for None).
        engine: ``"serial"`` or ``"ray"`` (``ray.init()`` must have been called).
        **settings: Further arguments of ``posterior`` (``n_samples``, ``n_chains``,
            ``burn_in``, ``thin``, ...), not ``rng`` or ``progress``.

    Returns:
        The :class:`~rewardlearn.inference.SampleBelief` of each seed, in order; equal
        draw for draw whichever the engine (see the module docstring).

    Raises:
        TypeError, ValueError: Naming the argument; ``posterior``'s own checks run first.
        RuntimeError: For ``engine="ray"`` before ``ray.init()``.
        ImportError: For ``engine="ray"`` without Ray (``pip install 'rewardlearn[ray]'``).
    """
    seeds = _check_seeds(seeds)
    _check_engine(engine)
    for name in ("rng", "progress"):
        if name in settings:
            raise ValueError(f"{name}: set by posteriors itself (the seeds); leave it out")
    from rewardlearn.inference import posterior

    # posterior's own checks here, on one cheap draw, rather than in a worker
    posterior(feedback, prior, rng=0, **{**settings, "n_samples": 1, "n_chains": 1, "burn_in": 0})
    return _map(_one_posterior, (feedback, prior, settings), seeds, engine)


def pooled_samples(beliefs) -> np.ndarray:
    """The samples of several beliefs, concatenated in order: ``(sum of n, d)``."""
    if isinstance(beliefs, (str, bytes)) or not isinstance(beliefs, Sequence) or not beliefs:
        raise TypeError("beliefs: expected a non-empty sequence of SampleBelief")
    for belief in beliefs:
        if not hasattr(belief, "samples"):
            raise TypeError(f"beliefs: expected beliefs with samples, got "
                            f"{type(belief).__name__}")  # fmt: skip
    return np.concatenate([belief.samples for belief in beliefs])


def _one_group(shared, seed: int):
    from rewardlearn.data import rollouts as sample_rollouts

    mdp, policy, episodes, horizon, reward = shared
    return sample_rollouts(mdp, policy, episodes, horizon, rng=seed, reward=reward)


def rollouts(
    mdp,
    policy,
    seeds,
    *,
    episodes: int = 1,
    horizon: int | None = None,
    reward=None,
    engine: str = "serial",
) -> list:
    """Episodes of ``policy``, ``episodes`` per seed, here or as Ray tasks (one per seed).

    Args:
        mdp: The :class:`~rewardlearn.envs.TabularMDP`.
        policy: ``(S, A)`` or ``(H, S, A)`` action probabilities.
        seeds: One seed per group of episodes.
        episodes: Episodes per seed (1: a seed per episode).
        horizon: Steps per episode (default: ``mdp.horizon``).
        reward: Optional reward recorded in the trajectories.
        engine: ``"serial"`` or ``"ray"`` (``ray.init()`` must have been called).

    Returns:
        ``len(seeds) * episodes`` trajectories, group by group in the order of the seeds;
        equal whichever the engine (see the module docstring).

    Raises:
        TypeError, ValueError: Naming the argument (the rollout's own checks included).
        RuntimeError: For ``engine="ray"`` before ``ray.init()``.
        ImportError: For ``engine="ray"`` without Ray.
    """
    seeds = _check_seeds(seeds)
    _check_engine(engine)
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes: expected a positive int, got {episodes!r}")
    shared = (mdp, policy, episodes, horizon, reward)
    _one_group(shared, 0)  # the rollout's own checks, here rather than in a worker
    groups = _map(_one_group, shared, seeds, engine)
    return [trajectory for group in groups for trajectory in group]

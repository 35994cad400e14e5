"""One driver loop for batched Markov chains: adaptive burn-in, then thinned draws.

A kernel is a pair of functions in the init/step shape of BlackJAX: ``step(rng, state,
iteration)`` moves every chain once (adapting its scales when ``iteration`` is an int, the
burn-in step's index, and leaving them alone when it is None) and returns the new state with
which chains accepted; ``read(state)`` gives the chains' positions and log densities.
:func:`sample` runs any kernel; :func:`run_chains` runs random-walk Metropolis-Hastings
(:mod:`rewardlearn.inference.mh`) on a log density and a proposal. Adapting during burn-in
only keeps the kept draws a reversible chain (Andrieu & Thoms 2008, section 2).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from rewardlearn._validation import check_positive_int
from rewardlearn.inference import mh

__all__ = ["Chains", "Kernel", "mh_kernel", "run_chains", "sample", "stateless"]


class Kernel(NamedTuple):
    """How to move a batch of chains and read where they are.

    Attributes:
        step: ``step(rng, state, iteration) -> (state, accepted (n,))``; ``iteration`` is
            the burn-in step's index (adapt) or None (do not adapt).
        read: ``read(state) -> (positions (n, w), log densities (n,))``.
    """

    step: Callable[[np.random.Generator, Any, int | None], tuple[Any, np.ndarray]]
    read: Callable[[Any], tuple[np.ndarray, np.ndarray]]


class Chains(NamedTuple):
    """What a run kept.

    Attributes:
        positions: ``(n_chains, n_keep, w)`` positions after every ``thin``-th step.
        log_density: ``(n_chains, n_keep)`` unnormalised log density there.
        acceptance_rate: Fraction of proposals accepted after burn-in.
        state: The kernel's state at the end, to continue from.
    """

    positions: np.ndarray
    log_density: np.ndarray
    acceptance_rate: float
    state: Any

    @property
    def step_size(self) -> np.ndarray:
        """``(n_chains,)`` final proposal scales (of a state that has them)."""
        return self.state.step_size


def check_progress(progress) -> None:
    """Raise TypeError unless ``progress`` is None or callable."""
    if progress is not None and not callable(progress):
        raise TypeError(
            f"progress: expected None or a function progress(done, total), got "
            f"{type(progress).__name__}"
        )


def sample(
    kernel: Kernel,
    state,
    *,
    burn_in: int,
    n_keep: int,
    thin: int,
    rng: np.random.Generator,
    progress=None,
) -> Chains:
    """Run ``burn_in`` adapting steps, then keep every ``thin``-th of ``n_keep * thin`` more.

    Args:
        kernel: The :class:`Kernel`.
        state: Where the chains start.
        burn_in: Steps discarded first (0 allowed).
        n_keep: Positions kept per chain, a positive integer.
        thin: Steps per kept position, a positive integer.
        rng: ``numpy.random.Generator``, drawn from in the order the steps run.
        progress: None, or ``progress(done, total)`` called after every step (of all
            chains together), with ``total = burn_in + n_keep * thin``; for progress bars.

    Returns:
        The :class:`Chains`.

    Raises:
        TypeError: If a count is not an integer.
        ValueError: If a count is out of range.
    """
    burn_in = mh.check_count(burn_in, "burn_in")
    n_keep, thin = check_positive_int(n_keep, "n_keep"), check_positive_int(thin, "thin")
    check_progress(progress)
    total = burn_in + n_keep * thin
    report = (lambda done: None) if progress is None else (lambda done: progress(done, total))
    step, read = kernel
    for iteration in range(burn_in):
        state, _ = step(rng, state, iteration)
        report(iteration + 1)
    positions, density = read(state)
    n = len(density)
    draws = np.empty((n, n_keep, positions.shape[1]))
    densities = np.empty((n, n_keep))
    accepted = 0
    for kept in range(n_keep):
        for substep in range(thin):
            state, moved = step(rng, state, None)
            accepted += int(np.sum(moved))
            report(burn_in + kept * thin + substep + 1)
        draws[:, kept], densities[:, kept] = read(state)
    return Chains(draws, densities, accepted / (n_keep * thin * n), state)


def mh_kernel(
    log_density: mh.LogDensity, proposal: mh.Proposal, target_acceptance: float | None = None
) -> Kernel:
    """Random-walk Metropolis-Hastings (Metropolis et al. 1953) as a :class:`Kernel`.

    Args:
        log_density: Batched, with per-chain auxiliary data (:data:`mh.LogDensity`).
        proposal: A symmetric proposal (:data:`mh.Proposal`).
        target_acceptance: Acceptance rate in (0, 1) each chain's step size adapts towards
            during burn-in (Robbins-Monro, :func:`mh.adapted_step_size`); None keeps the
            step sizes fixed (PolicyWalk, Ramachandran & Amir 2007).

    Raises:
        TypeError: If ``proposal`` is not callable.
        ValueError: If ``target_acceptance`` is not in (0, 1).
    """
    if not callable(proposal):
        raise TypeError(f"proposal: expected a callable, got {type(proposal).__name__}")
    if target_acceptance is not None:
        target_acceptance = mh.check_target(target_acceptance, "target_acceptance")

    def step(rng, state: mh.MHState, iteration: int | None):
        state, info = mh.step(rng, state, log_density, proposal)
        if iteration is not None and target_acceptance is not None:
            size = mh.adapted_step_size(state.step_size, info.acceptance_probability,
                                        iteration, target_acceptance)  # fmt: skip
            state = state._replace(step_size=size)
        return state, info.accepted

    return Kernel(step, lambda state: (state.position, state.log_density))


def run_chains(
    log_density: mh.LogDensity,
    proposal: mh.Proposal,
    start,
    *,
    burn_in: int,
    n_keep: int,
    thin: int = 1,
    step_size: float = 0.1,
    target_acceptance: float | None = None,
    rng: np.random.Generator,
    progress=None,
) -> Chains:
    """Batched random-walk Metropolis-Hastings chains from ``start`` ``(n, d)``.

    Args:
        log_density: Batched log density with auxiliary data (:data:`mh.LogDensity`);
            wrap a plain ``W -> (n,)`` function with :func:`stateless`.
        proposal: A symmetric proposal (:data:`mh.Proposal`).
        start: ``(n, d)`` starting positions, one chain each.
        burn_in: Steps discarded first; the step sizes adapt during them.
        n_keep: Positions kept per chain.
        thin: Steps per kept position.
        step_size: Initial proposal scale of every chain.
        target_acceptance: Rate the step sizes adapt towards, or None to keep them fixed.
        rng: ``numpy.random.Generator``.
        progress: None, or ``progress(done, total)`` after every step (see :func:`sample`).

    Returns:
        The :class:`Chains`; ``chains.step_size`` holds the final step sizes and
        ``chains.state`` the final :class:`mh.MHState`.
    """
    kernel = mh_kernel(log_density, proposal, target_acceptance)
    state = mh.init(start, log_density, step_size=step_size)
    return sample(
        kernel, state, burn_in=burn_in, n_keep=n_keep, thin=thin, rng=rng, progress=progress
    )


def stateless(log_density: Callable[[np.ndarray], np.ndarray]) -> mh.LogDensity:
    """A plain batched log density ``W (n, d) -> (n,)`` as an :data:`mh.LogDensity`."""
    if not callable(log_density):
        raise TypeError(f"log_density: expected a callable, got {type(log_density).__name__}")

    def with_aux(W: np.ndarray, aux):
        return log_density(W), aux

    return with_aux

"""Random-walk Metropolis-Hastings over a batch of chains, in the init/step shape of BlackJAX.

``init(position, log_density)`` builds the state of n chains; ``step(rng, state,
log_density, proposal)`` advances every chain once. The log density is evaluated for all
chains in one call and may carry per-chain auxiliary data (for Bayesian IRL, the value
function of the current reward, which warm-starts the next solve).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

__all__ = [
    "LogDensity",
    "MHInfo",
    "MHState",
    "adapt_step_size",
    "box_coordinate_proposal",
    "gaussian_proposal",
    "init",
    "sphere_proposal",
    "step",
]

LogDensity = Callable[[np.ndarray, Any], tuple[np.ndarray, Any]]
"""``log_density(positions (n, d), aux) -> (log densities (n,), aux for those positions)``.
``aux`` is None, an array with the chains on the first axis, or a tuple of such arrays."""

Proposal = Callable[[np.random.Generator, np.ndarray, np.ndarray], np.ndarray]
"""``proposal(rng, positions (n, d), step_sizes (n,)) -> proposed positions (n, d)``; it must
be symmetric, q(x' | x) = q(x | x'). Positions outside the support may be returned with a
log density of -inf."""


class MHState(NamedTuple):
    """State of n chains.

    Attributes:
        position: ``(n, d)`` current positions.
        log_density: ``(n,)`` log densities there.
        aux: Per-chain auxiliary data returned by the log density (or None).
        step_size: ``(n,)`` proposal scales.
    """

    position: np.ndarray
    log_density: np.ndarray
    aux: Any
    step_size: np.ndarray


class MHInfo(NamedTuple):
    """What one step did: ``accepted`` ``(n,)`` and ``acceptance_probability`` ``(n,)``."""

    accepted: np.ndarray
    acceptance_probability: np.ndarray


def init(position, log_density: LogDensity, *, step_size: float = 0.1) -> MHState:
    """The state of chains starting at ``position`` ``(n, d)``."""
    position = np.atleast_2d(np.asarray(position, dtype=np.float64))
    value, aux = log_density(position, None)
    return MHState(position, np.asarray(value, dtype=np.float64), aux,
                   np.full(len(position), float(step_size)))  # fmt: skip


def _select(mask: np.ndarray, new, old):
    """Per-chain choice between two arrays, or tuples of arrays, with chains first."""
    if new is None:
        return None
    if isinstance(new, tuple):
        return tuple(_select(mask, n, o) for n, o in zip(new, old, strict=True))
    shape = (len(mask),) + (1,) * (np.ndim(new) - 1)
    return np.where(mask.reshape(shape), new, old)


def step(
    rng: np.random.Generator, state: MHState, log_density: LogDensity, proposal: Proposal
) -> tuple[MHState, MHInfo]:
    """One Metropolis-Hastings step of every chain (Metropolis et al. 1953)."""
    proposed = proposal(rng, state.position, state.step_size)
    value, aux = log_density(proposed, state.aux)
    with np.errstate(invalid="ignore", over="ignore"):
        log_ratio = np.where(np.isfinite(value), value - state.log_density, -np.inf)
    acceptance = np.exp(np.minimum(log_ratio, 0.0))
    accepted = np.log(rng.random(len(acceptance))) < log_ratio
    new_state = MHState(
        _select(accepted, proposed, state.position),
        np.where(accepted, value, state.log_density),
        _select(accepted, aux, state.aux),
        state.step_size,
    )
    return new_state, MHInfo(accepted, acceptance)


def adapt_step_size(
    state: MHState, info: MHInfo, iteration: int, *, target: float = 0.4
) -> MHState:
    """Robbins-Monro update of each chain's log step size towards a target acceptance rate.

    Use during burn-in only: adapting while sampling breaks detailed balance.
    """
    rate = 1.0 / np.sqrt(iteration + 1.0)
    log_step = np.log(state.step_size) + rate * (info.acceptance_probability - target)
    return state._replace(step_size=np.exp(np.clip(log_step, np.log(1e-4), np.log(10.0))))


def sphere_proposal(rng: np.random.Generator, position: np.ndarray, step_size: np.ndarray):
    """Gaussian step, then back onto the unit sphere; symmetric by rotational invariance."""
    moved = position + step_size[:, None] * rng.standard_normal(position.shape)
    return moved / np.linalg.norm(moved, axis=1, keepdims=True)


def gaussian_proposal(rng: np.random.Generator, position: np.ndarray, step_size: np.ndarray):
    """Gaussian random walk in R^d, ``x + step * N(0, I)``; symmetric."""
    return position + step_size[:, None] * rng.standard_normal(position.shape)


def box_coordinate_proposal() -> Proposal:
    """The PolicyWalk move (Ramachandran & Amir 2007): one coordinate by +-step.

    Moves leaving the prior's box are proposed as they are; the log density gives them
    -inf, so the chain stays put.
    """

    def proposal(rng: np.random.Generator, position: np.ndarray, step_size: np.ndarray):
        n, d = position.shape
        moved = position.copy()
        coordinate = rng.integers(d, size=n)
        sign = rng.choice((-1.0, 1.0), size=n)
        moved[np.arange(n), coordinate] += sign * step_size
        return moved

    return proposal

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

from rewardlearn._validation import as_float_array, check_number, check_positive

__all__ = [
    "LogDensity",
    "MHInfo",
    "MHState",
    "adapt_step_size",
    "adapted_step_size",
    "box_coordinate_proposal",
    "check_count",
    "check_real",
    "check_target",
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
    """The state of chains starting at ``position`` ``(n, d)``.

    Raises:
        ValueError: If ``position`` is not finite or ``step_size`` is not a positive number.
        TypeError: If ``log_density`` is not callable or ``position`` is not numeric.
    """
    position = np.atleast_2d(as_float_array(position, "position", ndim=(1, 2)))
    if not callable(log_density):
        raise TypeError(f"log_density: expected a callable, got {type(log_density).__name__}")
    step_size = check_real(step_size, "step_size", "proposal scale", positive=True)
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


def adapted_step_size(
    step_size: np.ndarray, acceptance_probability: np.ndarray, iteration: int, target: float
) -> np.ndarray:
    """One Robbins-Monro step of log step sizes towards a target acceptance rate.

    ``log s += (a - target) / sqrt(iteration + 1)``, with ``a`` the acceptance probability
    of the last proposal (Robbins & Monro 1951; Andrieu & Thoms 2008, section 5), clipped
    to ``[1e-4, 10]``. Shapes broadcast, so it serves one scale per chain or per coordinate.
    """
    rate = 1.0 / np.sqrt(iteration + 1.0)
    log_step = np.log(step_size) + rate * (acceptance_probability - target)
    return np.exp(np.clip(log_step, np.log(1e-4), np.log(10.0)))


def check_real(value, name: str, what: str, *, positive: bool = False) -> float:
    """``value`` as a finite (and, with ``positive``, positive) float.

    Raises:
        TypeError: If it is not a real number; bools and strings are refused, not cast.
        ValueError: If it is NaN, infinite, or not positive when it must be.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        raise TypeError(
            f"{name}: expected {'a positive ' if positive else ''}{what}, got {value!r}"
        )
    return (check_positive if positive else check_number)(value, name, what)


MAX_STEP_SIZE = 10.0
"""The largest proposal scale, in units of the prior's scale (adaptation stays below it)."""


def check_step_size(value, name: str = "step_size") -> float:
    """``value`` as a positive proposal scale of at most :data:`MAX_STEP_SIZE`."""
    step = check_real(value, name, "proposal scale", positive=True)
    if step > MAX_STEP_SIZE:
        raise ValueError(
            f"{name}: expected a positive proposal scale at most {MAX_STEP_SIZE:g} (in units "
            f"of the prior's scale), got {step}"
        )
    return step


def check_count(value, name: str) -> int:
    """``value`` as a non-negative int (0 allowed); floats, strings and bools are refused."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name}: expected a non-negative integer, got {value!r}")
    if value < 0:
        raise ValueError(f"{name}: expected a non-negative integer, got {value}")
    return int(value)


def check_target(target, name: str = "target") -> float:
    """``target`` as an acceptance rate strictly between 0 and 1 (TypeError, ValueError)."""
    target = check_real(target, name, "an acceptance rate in (0, 1)")
    if not 0.0 < target < 1.0:
        raise ValueError(f"{name}: expected an acceptance rate in (0, 1), got {target}")
    return target


def adapt_step_size(
    state: MHState, info: MHInfo, iteration: int, *, target: float = 0.4
) -> MHState:
    """Robbins-Monro update of each chain's log step size towards a target acceptance rate.

    Use during burn-in only: adapting while sampling breaks detailed balance.

    Raises:
        ValueError: If ``target`` is not in (0, 1) or ``iteration`` is negative.
    """
    target, iteration = check_target(target), check_count(iteration, "iteration")
    step = adapted_step_size(state.step_size, info.acceptance_probability, iteration, target)
    return state._replace(step_size=step)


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


LOG_BETA_BOUND = 100.0
"""Log-rationalities are kept in ``[-100, 100]`` (beta from 4e-44 to 3e43), so that
``exp(log beta)`` stays finite; no usable prior puts mass beyond."""


class GibbsState(NamedTuple):
    """Where chains stopped and their proposal scales, to continue from.

    Attributes:
        position: ``(n, d + K)`` weights, then each source's log-rationality (K = 0 when
            the rationalities are fixed).
        step_size: ``(n,)`` scales of the weights' proposal.
        beta_step: ``(n, K)`` scales of each log-rationality's step (None when fixed).
        ridge_step: ``(n,)`` scales of the ridge move (None when fixed).
    """

    position: np.ndarray
    step_size: np.ndarray
    beta_step: np.ndarray | None = None
    ridge_step: np.ndarray | None = None


class RationalityGibbs:
    """Metropolis-within-Gibbs over reward weights and each source's rationality.

    The target is ``log prior(w) + sum_k [log N(log beta_k; mean, sd) + log L_k(beta_k w /
    b_k)]`` with ``b_k`` the beta item k carries (every likelihood depends on the
    rationality only through ``beta w``). One sweep (Tierney 1994; Roberts & Rosenthal
    2009) moves

    1. the weights given the rationalities, by the prior's proposal;
    2. every log-rationality given the weights, each by its own one-dimensional Gaussian
       step whose scale adapts on its own, so log beta moves on its own scale however
       sharply the data pin the weights down; the conditionals factorise over sources, so
       all of them move at once, each accepted on its own;
    3. with ``ridge``, for a Gaussian prior, weights and rationalities together along the
       ridge ``beta w = const`` that no likelihood sees: ``w -> w e^-t`` and ``log beta ->
       log beta + t``, accepted with the Jacobian ``e^(-d t)`` (a group move, Liu &
       Sabatti 2000).

    Without ``log_beta_prior`` it is random-walk Metropolis-Hastings on the weights alone,
    each item at its own beta. ``per`` ``(n, K)`` caches each item's log-likelihood at the
    current position, so a sweep evaluates the feedback once per block.

    Args:
        feedback: Items with ``log_likelihood(W)`` and ``beta``.
        prior: With ``log_density(W)`` and ``proposal()``.
        state: Where the chains start, with their scales.
        target: Acceptance rate every scale adapts towards during burn-in.
        log_beta_prior: ``(mean, sd)`` of each log-rationality, or None when fixed.
        ridge: Add the ridge move (only for a prior whose support is closed under scaling).
    """

    def __init__(self, feedback, prior, state: GibbsState, *, target: float,
                 log_beta_prior=None, ridge: bool = False):  # fmt: skip
        self.feedback, self.prior, self.target = tuple(feedback), prior, check_target(target)
        self.infer = log_beta_prior is not None
        self.mean, self.sd = log_beta_prior if self.infer else (0.0, 1.0)
        self.nominal = np.array([item.beta for item in self.feedback], dtype=float)
        self.propose, self.ridge = prior.proposal(), bool(ridge) and self.infer
        d = state.position.shape[1] - (len(self.feedback) if self.infer else 0)
        self.W, self.LB = state.position[:, :d], state.position[:, d:]
        self.step, self.beta_step, self.ridge_step = state[1:]
        self.per = self._per_source(self.W, self.LB)

    def _per_source(self, W: np.ndarray, LB: np.ndarray) -> np.ndarray:
        if not self.infer:
            return np.stack([item.log_likelihood(W) for item in self.feedback], axis=1)
        scales = np.exp(LB) / self.nominal
        return np.stack(
            [item.log_likelihood(W * scales[:, k, None]) for k, item in enumerate(self.feedback)],
            axis=1,
        )

    def _log_prior_beta(self, LB: np.ndarray) -> np.ndarray:
        return -0.5 * ((LB - self.mean) / self.sd) ** 2

    def log_density(self) -> np.ndarray:
        """Unnormalised log posterior ``(n,)`` at the current positions."""
        beta_term = self._log_prior_beta(self.LB).sum(axis=1)
        return self.prior.log_density(self.W) + beta_term + self.per.sum(axis=1)

    def state(self) -> GibbsState:
        """Where the chains are now, with their scales."""
        position = np.concatenate([self.W, self.LB], axis=1)
        return GibbsState(position, self.step, self.beta_step, self.ridge_step)

    def sweep(self, rng: np.random.Generator, iteration: int | None = None) -> np.ndarray:
        """Move every block once, adapting the scales when ``iteration`` is given.

        Returns:
            ``(n,)`` whether each chain's weight proposal was accepted.
        """
        LB = self.LB

        def weights_density(W, aux):
            per = self._per_source(W, LB)
            return self.prior.log_density(W) + per.sum(axis=1), per

        current = self.prior.log_density(self.W) + self.per.sum(axis=1)
        state, info = step(rng, MHState(self.W, current, self.per, self.step), weights_density,
                           self.propose)  # fmt: skip
        self.W, self.per = state.position, state.aux
        if iteration is not None:
            self.step = adapted_step_size(self.step, info.acceptance_probability, iteration,
                                          self.target)  # fmt: skip
        if self.infer:
            self._move_rationalities(rng, iteration)
        if self.ridge:
            self._move_along_ridge(rng, iteration)
        return info.accepted

    def _move_rationalities(self, rng: np.random.Generator, iteration: int | None) -> None:
        W, shape = self.W, self.LB.shape

        def density(X, aux):
            lb = X.reshape(shape)
            inside = np.abs(lb) <= LOG_BETA_BOUND
            per = self._per_source(W, np.where(inside, lb, 0.0))
            value = np.where(inside, self._log_prior_beta(lb) + per, -np.inf)
            return value.ravel(), per.ravel()

        current = (self._log_prior_beta(self.LB) + self.per).ravel()
        chains = MHState(self.LB.reshape(-1, 1), current, self.per.ravel(), self.beta_step.ravel())
        chains, info = step(rng, chains, density, gaussian_proposal)
        self.LB, self.per = chains.position.reshape(shape), chains.aux.reshape(shape)
        if iteration is not None:
            probability = info.acceptance_probability.reshape(shape)
            self.beta_step = adapted_step_size(self.beta_step, probability, iteration,
                                               self.target)  # fmt: skip

    def _move_along_ridge(self, rng: np.random.Generator, iteration: int | None) -> None:
        t = self.ridge_step * rng.standard_normal(len(self.W))
        W, LB = self.W * np.exp(-t)[:, None], self.LB + t[:, None]
        log_ratio = (
            self.prior.log_density(W) - self.prior.log_density(self.W)
            + (self._log_prior_beta(LB) - self._log_prior_beta(self.LB)).sum(axis=1)
            - self.W.shape[1] * t
        )  # fmt: skip
        log_ratio = np.where(np.all(np.abs(LB) <= LOG_BETA_BOUND, axis=1), log_ratio, -np.inf)
        accepted = np.log(rng.random(len(t))) < log_ratio
        self.W = np.where(accepted[:, None], W, self.W)
        self.LB = np.where(accepted[:, None], LB, self.LB)
        if iteration is not None:
            probability = np.exp(np.minimum(log_ratio, 0.0))
            self.ridge_step = adapted_step_size(self.ridge_step, probability, iteration,
                                                self.target)  # fmt: skip

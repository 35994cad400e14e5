"""BIO-IRL, Bayesian IRL that assumes an information-optimal teacher (Brown & Niekum 2019).

Brown & Niekum, "Machine teaching for inverse reinforcement learning: algorithms and
applications" (AAAI 2019). Bayesian IRL (:class:`~rewardlearn.algorithms.BayesianIRL`)
treats the demonstrated state-action pairs as independent Boltzmann-rational choices. A
learner taught by an information-optimal teacher (SCOT, :func:`rewardlearn.teaching.scot`)
knows more: the teacher picked the demonstrations whose behavioural equivalence class is
that of the optimal policy, and no more. BIO-IRL puts that into the likelihood,

    P(D | R) ∝ P_info(D | R) · Π_(s, a) in D P((s, a) | R),
    P_info(D | R) ∝ exp(-lam · infoGap(D, R)),

with ``P((s, a) | R)`` BIRL's ``softmax(beta Q*_R(s, .))_a`` (Ramachandran & Amir 2007,
Eq. 2). The ideal infoGap compares the volumes of BEC(D | pi*_R) and BEC(pi*_R); the paper
approximates it by matching hyperplanes greedily and measuring angles, which is what
:class:`InfoGap` computes for a hypothesis ``w`` with greedy optimal policy ``pi``:

1. ``mu (S, A, d)``: features of taking a in s, then following pi (successor features).
2. ``C_R``: the half-space normals ``mu(s, pi(s)) - mu(s, b)`` of every state and action
   (Theorem 1), ``C_D``: the normals ``mu(s, a) - mu(s, b)`` of every demonstrated pair
   (s, a) (Corollary 1, with a the demonstrated action, optimal under w or not); each
   set scaled to unit length, zero rows dropped, duplicates merged and redundant
   half-spaces removed by LP (:func:`rewardlearn.teaching.bec.remove_redundant`).
3. Greedy matching by angle: each normal of one set is matched to the closest normal of
   the other, ``theta(c, C) = min_(c' in C) arccos(c . c')``, and

       infoGap(D, w) = 1/2 [mean_(c in C_R) theta(c, C_D) + mean_(c in C_D) theta(c, C_R)],

   in radians, in ``[0, pi]``; a side with no normals counts ``pi / 2`` for its term.
The first mean is the paper's matching of each of R's constraints to its closest shown
one: it grows when D leaves facets of BEC(pi*_R) unshown, which an information-optimal
teacher would have shown. The second, its mirror, grows when D shows constraints that do
not bind under R, on which such a teacher would not have spent a demonstration (the
notes' ideal, the overlap of the two volumes over their sum, is symmetric too). Both
vanish when the two polytopes have the same facets, so SCOT's demonstrations have
infoGap 0 at the taught reward; averages keep ``lam`` on one scale.

infoGap depends on w only through pi, and a linear reward's greedy policy rarely changes
between neighbouring samples, so the gap is cached by policy: a chain step runs BIRL's
batched value iteration for every chain, reads the greedy policies off ``Q``, and solves
the redundancy LPs only for policies not seen before (``n_policies_`` counts them), and
only for proposals whose BIRL term alone leaves them a chance of acceptance above
``exp(-PRUNE_NATS)``. With ``lam = 0`` the log density is BIRL's, step for step.
Sampling: the posterior is sharply multimodal (the gap is constant across each policy's
region), so a fraction ``jump`` of the proposals are independent draws from the uniform
prior (:func:`mixture_proposal`) that carry chains out of regions of wrong policies.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rewardlearn._validation import as_float_array, as_rng, check_nonnegative, check_tol
from rewardlearn.algorithms._base import check_positive, linear_reward
from rewardlearn.algorithms.birl import BayesianIRL
from rewardlearn.data.trajectory import Trajectory
from rewardlearn.envs.mdp import TabularMDP, check_tabular_mdp
from rewardlearn.envs.shapes import batch_of_one, unambiguous_batch
from rewardlearn.feedback.checks import reward_range
from rewardlearn.feedback.demonstrations import (
    StateActionDemonstration,
    action_counts,
    boltzmann_log_likelihood,
)
from rewardlearn.inference import mh, run_chains, unit_sphere
from rewardlearn.inference.driver import check_progress
from rewardlearn.planning import value_iteration
from rewardlearn.teaching.bec import (
    demonstrated_pairs,
    remove_redundant,
    successor_features,
    unit_normals,
    unit_rows,
)

__all__ = ["BIOIRL", "InfoGap", "bio_irl_log_likelihood", "info_gap", "mixture_proposal"]

EMPTY_SIDE = np.pi / 2
"""The term of a side with no constraint normal (no direction is closer than orthogonal)."""

PRUNE_NATS = 50.0
"""Proposals this far below their chain's density (before the gap) are rejected unscored."""


def _check_discounted(mdp: TabularMDP, name: str = "BIOIRL") -> None:
    if check_tabular_mdp(mdp).horizon is not None:
        raise ValueError(
            f"mdp: {name} works on discounted infinite-horizon MDPs; this one has a horizon "
            "(use mdp.replace(horizon=None) with gamma < 1)"
        )


class InfoGap:
    """infoGap(D, pi) of the demonstrations for greedy policies, cached by policy.

    Args:
        mdp: A discounted, infinite-horizon :class:`TabularMDP` with linear features.
        demonstrations: The demonstrations D.
        tol: Tolerance for zero rows, duplicates and the LPs (as in ``teaching.bec``).

    Raises:
        TypeError, ValueError: For a bad argument, named in the message (as ``info_gap``).
    """

    def __init__(self, mdp: TabularMDP, demonstrations: Sequence[Trajectory], *, tol=1e-7):
        _check_discounted(mdp, "InfoGap")
        self.demonstrations, pairs = demonstrated_pairs(mdp, demonstrations)
        self.mdp, self.tol = mdp, check_tol(tol)
        self.pairs = np.unique(np.c_[pairs.states, pairs.actions], axis=0)  # (k, 2)
        self._cache: dict[bytes, float] = {}

    @property
    def n_policies(self) -> int:
        """Number of distinct policies whose constraints have been computed."""
        return len(self._cache)

    def _normals(self, rows: np.ndarray, scale: float) -> np.ndarray:
        """Unit, de-duplicated, non-redundant normals ``(m, d)`` of ``rows`` ``(k, d)``."""
        units, _ = unit_rows(rows, self.tol, scale)
        return units[remove_redundant(units, tol=self.tol)] if len(units) else units

    def _policies(self, policies) -> np.ndarray:
        """``policies`` as ``(n, S)`` int64 action indices, else a ValueError naming them."""
        P, (S, A) = np.asarray(policies), (self.mdp.n_states, self.mdp.n_actions)
        if P.ndim != 2 or P.shape[1] != S or P.dtype.kind not in "iu" or not np.all(P < A):
            raise ValueError(f"policies: expected (n, {S}) action indices below {A}, got {P!r}")
        if np.any(P < 0):
            raise ValueError(f"policies: expected non-negative action indices, got {P.min()}")
        return P.astype(np.int64)

    def constraints(self, actions) -> tuple[np.ndarray, np.ndarray]:
        """``(C_R (m, d), C_D (k, d))`` of the deterministic policy ``actions`` ``(S,)``."""
        actions, S, d = self._policies([actions])[0], self.mdp.n_states, self.mdp.n_features
        mu = successor_features(self.mdp, actions)  # (S, A, d)
        scale = 1.0 + float(np.max(np.abs(mu)))
        every = (mu[np.arange(S), actions][:, None, :] - mu).reshape(-1, d)
        s, a = self.pairs[:, 0], self.pairs[:, 1]
        shown = (mu[s, a][:, None, :] - mu[s]).reshape(-1, d)
        return self._normals(every, scale), self._normals(shown, scale)

    def gap(self, actions) -> float:
        """The gap of one policy ``actions`` ``(S,)`` (see the module docstring), cached."""
        actions = np.ascontiguousarray(self._policies([actions])[0])
        if (key := actions.tobytes()) not in self._cache:
            self._cache[key] = matched_angle(*self.constraints(actions))
        return self._cache[key]

    def __call__(self, policies) -> np.ndarray:
        """``(n,)`` infoGap of each greedy policy in ``policies`` ``(n, S)``."""
        unique, inverse = np.unique(self._policies(policies), axis=0, return_inverse=True)
        gaps = np.array([self.gap(row) for row in unique])
        return gaps[inverse.ravel()]


def matched_angle(first: np.ndarray, second: np.ndarray) -> float:
    """Symmetric greedy-matching angle between two sets of unit normals ``(m, d)``, ``(k, d)``.

    ``1/2 [mean_i min_j angle(first_i, second_j) + mean_j min_i angle(first_i, second_j)]``
    in radians; an empty set makes its term :data:`EMPTY_SIDE` (0 when both are empty).

    Raises:
        ValueError: Naming ``first`` or ``second`` unless they are unit normals of one width.
    """
    first, second = unit_normals(first, "first"), unit_normals(second, "second")
    if first.shape[1] != second.shape[1]:
        raise ValueError(f"second: expected {first.shape[1]} columns, as first, got {second.shape}")
    if len(first) == 0 and len(second) == 0:
        return 0.0
    if len(first) == 0 or len(second) == 0:
        return float(EMPTY_SIDE)
    angles = np.arccos(np.clip(first @ second.T, -1.0, 1.0))  # (m, k)
    return float(0.5 * (angles.min(axis=1).mean() + angles.min(axis=0).mean()))


def _greedy_policies(mdp: TabularMDP, W: np.ndarray, tol: float):
    """Value iteration of the rewards ``phi . W`` for ``W (n, d)``: its result and policies."""
    rewards = unambiguous_batch(mdp, linear_reward(mdp.features, W))
    with reward_range("weights"):
        result = value_iteration(mdp, rewards, tol=tol)
    return result, np.argmax(result.Q, axis=-1)


def _weights_batch(mdp: TabularMDP, weights) -> tuple[np.ndarray, bool]:
    W = as_float_array(weights, "weights", ndim=(1, 2))
    if W.shape[-1] != mdp.n_features:
        raise ValueError(
            f"weights: expected {mdp.n_features} weights (one per feature), got shape {W.shape}"
        )
    return np.atleast_2d(W), W.ndim == 1


def info_gap(mdp: TabularMDP, demonstrations: Sequence[Trajectory], weights, *, tol=1e-7):
    """infoGap(D, w) of the greedy optimal policy of ``phi . weights``.

    Args:
        mdp: A discounted, infinite-horizon :class:`TabularMDP`.
        demonstrations: The demonstrations D.
        weights: ``(d,)`` or ``(n, d)`` reward weights.
        tol: Tolerance of the constraints (see :class:`InfoGap`); value iteration runs to 1e-8.

    Returns:
        A float in ``[0, pi]``, or ``(n,)`` for a batch of weights.

    Raises:
        TypeError: Naming ``mdp``, ``demonstrations`` or ``weights`` (not numbers).
        ValueError: Naming ``weights`` (wrong dimension, not finite) or ``mdp`` (a horizon).
    """
    gaps = InfoGap(mdp, demonstrations, tol=tol)
    W, single = _weights_batch(mdp, weights)
    values = gaps(_greedy_policies(mdp, W, 1e-8)[1])
    return float(values[0]) if single else values


def bio_irl_log_likelihood(
    mdp: TabularMDP, demonstrations: Sequence[Trajectory], weights, *, beta=10.0, lam=1.0, tol=1e-6
):
    """Unnormalised ``log P(D | w) = sum n_sa log softmax(beta Q*_w(s, .))_a - lam infoGap``.

    Args:
        mdp: A discounted, infinite-horizon :class:`TabularMDP`.
        demonstrations: The demonstrations D.
        weights: ``(d,)`` or ``(n, d)`` reward weights.
        beta: Boltzmann rationality, positive.
        lam: Weight of the information-optimality term, >= 0 (0 gives BIRL's likelihood).
        tol: Value-iteration tolerance.

    Returns:
        A float, or ``(n,)`` for a batch of weights.

    Raises:
        TypeError: If ``mdp`` is not a TabularMDP or ``demonstrations`` not trajectories.
        ValueError: Naming ``weights``, ``lam < 0``, ``beta <= 0`` or ``mdp`` (a horizon).
    """
    _check_discounted(mdp, "bio_irl_log_likelihood")
    lam = check_nonnegative(lam, "lam", "weight")
    beta, tol = check_positive(beta, "beta"), check_tol(tol)
    gaps = InfoGap(mdp, demonstrations)  # checks them, naming demonstrations
    W, single = _weights_batch(mdp, weights)
    result, policies = _greedy_policies(mdp, W, tol)
    value = boltzmann_log_likelihood(result.Q, action_counts(mdp, gaps.demonstrations), beta)
    if lam > 0:
        value = value - lam * gaps(policies)
    return float(value[0]) if single else value


def mixture_proposal(local: mh.Proposal, draw, jump: float) -> mh.Proposal:
    """``local`` moves, replaced with probability ``jump`` by a fresh draw from the prior.

    The prior is uniform, so the draw is symmetric, and so is the mixture (exact MH). A
    ``local`` or ``draw`` that cannot be called, or a ``jump`` outside [0, 1], is refused.
    """
    for name, function in (("local", local), ("draw", draw)):
        if not callable(function):
            raise TypeError(f"{name}: expected a callable, got {type(function).__name__}")
    if check_nonnegative(jump, "jump", "probability") > 1:
        raise ValueError(f"jump: expected a probability in [0, 1], got {jump!r}")

    def proposal(rng: np.random.Generator, position: np.ndarray, step_size: np.ndarray):
        moved = local(rng, position, step_size)
        if jump == 0:
            return moved
        fresh = draw(rng, len(position))
        return np.where((rng.random(len(position)) < jump)[:, None], fresh, moved)

    return proposal


class BIOIRL(BayesianIRL):
    """Bayesian IRL that assumes an information-optimal teacher (Brown & Niekum 2019).

    BIRL's posterior with the likelihood times ``exp(-lam infoGap(D, w))`` (see the module
    docstring), sampled by the same batched chains with BIRL's settings and attributes;
    with ``lam = 0`` and ``jump = 0`` the samples are BIRL's.

    Args:
        lam: Weight of the information-optimality term (nats per radian of matched
            angle), >= 0; 0 is BIRL's likelihood.
        jump: Probability in [0, 1) that a proposal is drawn afresh from the prior.
        bec_tol: Tolerance of the constraints (zero rows, duplicates, LP minima).
        beta: As in :class:`~rewardlearn.algorithms.BayesianIRL`, by default SCOT's
            learner's 1000, for a near-optimal teacher.
        n_samples, burn_in, thin, n_chains, proposal, step_size: As in BayesianIRL.
        target_acceptance, bound, tol, warm_start, random_state: As in
            :class:`~rewardlearn.algorithms.BayesianIRL` (linear rewards only).

    Attributes:
        samples_, chains_, log_posterior_, mean_weights_, map_weights_: As BIRL's:
            ``samples_ (n_samples, d)``, ``map_weights_ (d,)`` the sample of highest density.
        weights_, reward_, policy_, acceptance_rate_, feedback_: As BIRL's: ``weights_
            (d,)`` the posterior mean, ``policy_ (S, A)`` greedy in the mean's reward.
        info_gap_: infoGap of the MAP sample's greedy policy (radians).
        n_policies_: Distinct greedy policies whose constraints were computed.
    """

    def __init__(
        self, *, lam: float = 100.0, jump: float = 0.1, beta: float = 1000.0,
        n_samples: int = 2000, burn_in: int = 500, thin: int = 1, n_chains: int = 4,
        proposal: str = "sphere", step_size: float = 0.2, target_acceptance: float = 0.4,
        bound: float = 1.0, tol: float = 1e-6, bec_tol: float = 1e-7, warm_start: bool = True,
        random_state=None,
    ) -> None:  # fmt: skip
        super().__init__(
            beta=beta, n_samples=n_samples, burn_in=burn_in, thin=thin, n_chains=n_chains,
            proposal=proposal, step_size=step_size, target_acceptance=target_acceptance,
            bound=bound, reward="linear", tol=tol, warm_start=warm_start,
            random_state=random_state,
        )  # fmt: skip
        self.lam = lam
        self.jump = jump
        self.bec_tol = bec_tol

    def _check(self) -> None:
        check_nonnegative(self.lam, "lam", "weight")
        if check_nonnegative(self.jump, "jump", "probability") >= 1:
            raise ValueError(f"jump: expected a probability in [0, 1), got {self.jump!r}")
        check_tol(self.bec_tol, "bec_tol")
        if self.reward != "linear":  # the constraints live in the MDP's feature space
            raise ValueError(f"reward: BIOIRL learns linear rewards only, got {self.reward!r}")
        super()._check()

    def fit(
        self, mdp: TabularMDP, demonstrations: Sequence[Trajectory], *, progress=None
    ) -> BIOIRL:
        """Sample the posterior over reward weights; returns self (``progress`` as BIRL's).

        Raises:
            TypeError: If ``mdp`` is not a TabularMDP or ``demonstrations`` not trajectories.
            ValueError: Naming a bad setting (``lam < 0``, ...), ``mdp`` or ``demonstrations``.
        """
        self._check()
        check_progress(progress)
        _check_discounted(mdp)
        rng = as_rng(self.random_state, "random_state")
        gaps = InfoGap(mdp, demonstrations, tol=self.bec_tol)
        demonstration = StateActionDemonstration(mdp, demonstrations, beta=self.beta, tol=self.tol)
        d, bound = mdp.n_features, float(self.bound)
        if self.proposal == "sphere":
            prior = unit_sphere(d)
            start, local, draw = prior.sample(rng, self.n_chains), prior.proposal(), prior.sample
        else:
            start = rng.uniform(-bound, bound, size=(self.n_chains, d))
            local = mh.box_coordinate_proposal()

            def draw(generator, n):
                return generator.uniform(-bound, bound, size=(n, d))

        with reward_range("mdp" if self.proposal == "sphere" else "bound"):  # a box too wide
            run = run_chains(
                self._info_log_density(demonstration, gaps),
                mixture_proposal(local, draw, float(self.jump)), start, burn_in=self.burn_in,
                n_keep=-(-self.n_samples // self.n_chains), thin=self.thin,
                step_size=self.step_size, rng=rng, progress=progress,
                target_acceptance=self.target_acceptance if self.proposal == "sphere" else None,
            )  # fmt: skip
        chains, log_posterior = run.positions, run.log_density
        self.chains_, self.log_posterior_ = chains, log_posterior
        self.samples_ = chains.reshape(-1, d)[: self.n_samples]
        self.mean_weights_ = self.samples_.mean(axis=0)
        self.map_weights_ = chains[np.unravel_index(np.argmax(log_posterior), log_posterior.shape)]
        self.weights_ = self.mean_weights_
        self.reward_ = linear_reward(mdp.features, self.mean_weights_)
        self.policy_ = value_iteration(mdp, batch_of_one(mdp, self.reward_)).policy[0]
        _, best = _greedy_policies(mdp, self.map_weights_[None], self.tol)
        self.info_gap_ = gaps.gap(best[0])
        self.n_policies_ = gaps.n_policies
        self.acceptance_rate_ = run.acceptance_rate
        self.feedback_ = demonstration
        return self

    def _info_log_density(self, demonstration, gaps: InfoGap) -> mh.LogDensity:
        """BIRL's log density less ``lam`` infoGap; chains carry ``(values, log density)``.

        A proposal whose BIRL term alone is :data:`PRUNE_NATS` below its chain's current
        density would be accepted with probability below ``exp(-PRUNE_NATS)``; it is
        rejected (-inf) without computing its gap.
        """
        mdp, counts, beta, tol = (demonstration.mdp, demonstration.counts,
                                  demonstration.beta, demonstration.tol)  # fmt: skip
        phi, warm, box = mdp.features, self.warm_start, self.proposal != "sphere"
        lam, bound = float(self.lam), float(self.bound)

        def log_density(W: np.ndarray, aux):
            values, current = (None, None) if aux is None else aux
            rewards = unambiguous_batch(mdp, linear_reward(phi, W))
            result = value_iteration(mdp, rewards, tol=tol, V0=values if warm else None)
            value = boltzmann_log_likelihood(result.Q, counts, beta)
            if box:
                value = np.where(np.all(np.abs(W) <= bound, axis=1), value, -np.inf)
            if lam > 0:
                live = np.isfinite(value)
                if current is not None:
                    live &= value > current - PRUNE_NATS
                policies = np.argmax(result.Q[live], axis=-1)
                value = np.where(live, value, -np.inf)
                value[live] -= lam * gaps(policies)
            return value, (result.V, value)

        return log_density

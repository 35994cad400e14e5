"""Bayesian IRL by MCMC (Ramachandran & Amir 2007).

The demonstrator picks actions Boltzmann-rationally over the optimal action values of the
true reward, ``P(a | s, w) = exp(beta Q*_w(s, a)) / sum_b exp(beta Q*_w(s, b))`` (Eq. 2),
and the posterior over weights is sampled by Metropolis-Hastings: on the unit sphere
(uniform prior; Gaussian step then renormalise) or by PolicyWalk (one coordinate by a
fixed step inside a box). Several chains run as one batch: each step solves value
iteration for every chain's proposal at once, warm-started from the chain's current
values. All bookkeeping is in log space.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rewardlearn._validation import (
    as_rng,
    check_bool,
    check_choice,
    check_nonnegative_int,
    check_positive_int,
    check_size,
    check_tabular_mdp,
    check_tol,
)
from rewardlearn.algorithms._base import (
    EstimatorMixin,
    check_positive,
    linear_reward,
    reward_features,
)
from rewardlearn.data.trajectory import Trajectory
from rewardlearn.envs.mdp import TabularMDP
from rewardlearn.feedback.demonstrations import action_counts, boltzmann_log_likelihood
from rewardlearn.inference import mh
from rewardlearn.planning import value_iteration
from rewardlearn.planning._arrays import unambiguous_batch

__all__ = ["BayesianIRL", "boltzmann_log_likelihood"]

PROPOSALS = ("sphere", "policy_walk")


MAX_STEP_SIZE = 1e100
"""Largest proposal scale accepted: far beyond any useful step (on the unit sphere, or in
a box, proposals are uniform long before), and small enough that squared steps stay finite."""


class BayesianIRL(EstimatorMixin):
    """Posterior sampling of linear reward weights from demonstrations.

    Args:
        beta: Demonstrator rationality (inverse temperature on ``Q*``).
        n_samples: Samples kept, pooled over chains (after burn-in and thinning).
        burn_in: Steps per chain discarded first; the step size adapts during them.
        thin: Keep every ``thin``-th step.
        n_chains: Chains run together as one batch.
        proposal: ``"sphere"`` (unit-norm weights, uniform prior) or ``"policy_walk"``
            (weights in ``[-bound, bound]^d``, uniform prior, one coordinate moves by
            ``step_size``).
        step_size: Initial proposal scale (fixed for PolicyWalk), at most
            :data:`MAX_STEP_SIZE`.
        target_acceptance: Acceptance rate the sphere sampler adapts towards.
        bound: Box half-width for PolicyWalk.
        reward: ``"linear"`` in the MDP's features or ``"tabular"``.
        tol: Value-iteration tolerance for each likelihood evaluation.
        warm_start: Start each proposal's value iteration from the chain's current values.
        random_state: Seed or ``numpy.random.Generator``.

    Attributes:
        samples_: ``(n_samples, d)`` posterior samples.
        chains_: ``(n_chains, per_chain, d)`` the same, chain by chain.
        log_posterior_: ``(n_chains, per_chain)`` unnormalised log posterior of each sample.
        mean_weights_: Posterior mean of the weights.
        map_weights_: The sample with the highest posterior density.
        weights_: Same as ``mean_weights_``.
        reward_: Reward of the mean weights.
        policy_: Optimal (greedy) policy of ``reward_``.
        acceptance_rate_: Fraction of accepted proposals after burn-in.
    """

    def __init__(
        self,
        *,
        beta: float = 10.0,
        n_samples: int = 2000,
        burn_in: int = 500,
        thin: int = 1,
        n_chains: int = 4,
        proposal: str = "sphere",
        step_size: float = 0.2,
        target_acceptance: float = 0.4,
        bound: float = 1.0,
        reward: str = "linear",
        tol: float = 1e-6,
        warm_start: bool = True,
        random_state=None,
    ) -> None:
        self.beta = beta
        self.n_samples = n_samples
        self.burn_in = burn_in
        self.thin = thin
        self.n_chains = n_chains
        self.proposal = proposal
        self.step_size = step_size
        self.target_acceptance = target_acceptance
        self.bound = bound
        self.reward = reward
        self.tol = tol
        self.warm_start = warm_start
        self.random_state = random_state

    def _check(self) -> None:
        check_positive(self.beta, "beta")
        if check_positive(self.step_size, "step_size") > MAX_STEP_SIZE:
            raise ValueError(
                f"step_size: expected a proposal scale at most {MAX_STEP_SIZE:g}, got "
                f"{self.step_size!r}"
            )
        chains = check_size(self.n_chains, "n_chains")
        check_size(self.n_samples, "n_samples", per_unit=chains)  # draws are (chains, samples)
        check_positive_int(self.thin, "thin")
        check_nonnegative_int(self.burn_in, "burn_in")
        check_choice(self.proposal, "proposal", PROPOSALS)
        check_choice(self.reward, "reward", ("linear", "tabular"))
        target = check_positive(self.target_acceptance, "target_acceptance", "rate")
        if target >= 1.0:
            raise ValueError(f"target_acceptance: expected a rate in (0, 1), got {target}")
        check_positive(self.bound, "bound", "finite box half-width")
        check_tol(self.tol)
        check_bool(self.warm_start, "warm_start")
        as_rng(self.random_state, "random_state")  # checked here; the stream is drawn in fit

    def fit(self, mdp: TabularMDP, demonstrations: Sequence[Trajectory]) -> BayesianIRL:
        """Sample the posterior over reward weights; returns self."""
        self._check()
        check_tabular_mdp(mdp)
        if mdp.horizon is not None:
            raise ValueError(
                "mdp: BayesianIRL works on discounted infinite-horizon MDPs; this one has a "
                "horizon (use mdp.replace(horizon=None) with gamma < 1)"
            )
        rng = as_rng(self.random_state, "random_state")
        counts = action_counts(mdp, demonstrations)
        phi = reward_features(mdp, self.reward)
        d = phi.shape[-1]

        def log_density(W, values):
            inside = np.all(np.abs(W) <= self.bound, axis=1) if self.proposal != "sphere" else None
            warm = values if self.warm_start else None
            rewards = unambiguous_batch(mdp, linear_reward(phi, W))
            result = value_iteration(mdp, rewards, tol=self.tol, V0=warm)
            log_likelihood = boltzmann_log_likelihood(result.Q, counts, self.beta)
            if inside is not None:
                log_likelihood = np.where(inside, log_likelihood, -np.inf)
            return log_likelihood, result.V

        if self.proposal == "sphere":
            start = rng.standard_normal((self.n_chains, d))
            start /= np.linalg.norm(start, axis=1, keepdims=True)
            propose = mh.sphere_proposal
        else:
            start = rng.uniform(-self.bound, self.bound, size=(self.n_chains, d))
            propose = mh.box_coordinate_proposal()
        state = mh.init(start, log_density, step_size=self.step_size)
        for iteration in range(self.burn_in):
            state, info = mh.step(rng, state, log_density, propose)
            if self.proposal == "sphere":
                state = mh.adapt_step_size(state, info, iteration, target=self.target_acceptance)

        per_chain = -(-self.n_samples // self.n_chains)
        chains = np.empty((self.n_chains, per_chain, d))
        log_posterior = np.empty((self.n_chains, per_chain))
        accepted = 0
        for kept in range(per_chain):
            for _ in range(self.thin):
                state, info = mh.step(rng, state, log_density, propose)
                accepted += int(info.accepted.sum())
            chains[:, kept] = state.position
            log_posterior[:, kept] = state.log_density

        self.chains_ = chains
        self.log_posterior_ = log_posterior
        self.samples_ = chains.reshape(-1, d)[: self.n_samples]
        self.mean_weights_ = self.samples_.mean(axis=0)
        best = np.unravel_index(np.argmax(log_posterior), log_posterior.shape)
        self.map_weights_ = chains[best]
        self.weights_ = self.mean_weights_
        self.reward_ = linear_reward(phi, self.mean_weights_)
        self.policy_ = value_iteration(mdp, self.reward_).policy
        self.acceptance_rate_ = accepted / (per_chain * self.thin * self.n_chains)
        return self

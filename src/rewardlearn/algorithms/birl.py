"""Bayesian IRL by MCMC (Ramachandran & Amir 2007).

The demonstrator picks actions Boltzmann-rationally over the optimal action values of the
true reward, ``P(a | s, w) = exp(beta Q*_w(s, a)) / sum_b exp(beta Q*_w(s, b))`` (Eq. 2):
the demonstrations are one
:class:`~rewardlearn.feedback.demonstrations.StateActionDemonstration`, and the estimator
samples its posterior with the chains of :func:`rewardlearn.inference.run_chains`: on the
unit sphere (uniform prior; Gaussian step then renormalise, the step size adapted during
burn-in) or by PolicyWalk (one coordinate by a fixed step inside a box). What the
estimator adds is the planning: every step solves value iteration for every chain's
proposal at once, warm-started from the values of the chain's current reward, which the
chains carry as auxiliary data. With ``planner="policy_iteration"`` each proposal is solved
exactly instead, by policy iteration (Howard 1960) started from the greedy policy of a few
Bellman backups of the chain's current values: a linear reward's optimal policy changes
little between neighbouring weights, so one or two exact solves suffice. All bookkeeping is
in log space.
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
    check_tol,
)
from rewardlearn.algorithms._base import (
    EstimatorMixin,
    check_positive,
    linear_reward,
    reward_features,
)
from rewardlearn.data.trajectory import Trajectory
from rewardlearn.envs.mdp import TabularMDP, check_tabular_mdp
from rewardlearn.envs.shapes import batch_of_one, unambiguous_batch
from rewardlearn.feedback.demonstrations import StateActionDemonstration, boltzmann_log_likelihood
from rewardlearn.inference import mh, run_chains, unit_sphere
from rewardlearn.inference.driver import check_progress
from rewardlearn.planning import value_iteration
from rewardlearn.planning.policy_iteration import PolicyIteration

__all__ = ["BayesianIRL", "boltzmann_log_likelihood"]

PROPOSALS = ("sphere", "policy_walk")
PLANNERS = ("value_iteration", "policy_iteration")


MAX_STEP_SIZE = 1e100
"""Largest proposal scale accepted: far beyond any useful step (on the unit sphere, or in
a box, proposals are uniform long before), and small enough that squared steps stay finite."""


SWEEPS = 5
"""Bellman backups of the chain's current values before policy iteration takes their greedy
policy as its start."""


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
        warm_start: Start each proposal's planning from the chain's current values.
        planner: ``"value_iteration"`` (to ``tol``) or ``"policy_iteration"`` (exact; the
            draws agree with value iteration's to the value error ``tol / (1 - gamma)``).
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
        planner: str = "value_iteration",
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
        self.planner = planner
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
        check_choice(self.planner, "planner", PLANNERS)
        as_rng(self.random_state, "random_state")  # checked here; the stream is drawn in fit

    def fit(
        self, mdp: TabularMDP, demonstrations: Sequence[Trajectory], *, progress=None
    ) -> BayesianIRL:
        """Sample the posterior over reward weights; returns self.

        ``progress``: None, or ``progress(done, total)`` after every step of the chains
        (``total = burn_in + ceil(n_samples / n_chains) * thin``), for a progress bar.
        """
        self._check()
        check_progress(progress)
        check_tabular_mdp(mdp)
        if mdp.horizon is not None:
            raise ValueError(
                "mdp: BayesianIRL works on discounted infinite-horizon MDPs; this one has a "
                "horizon (use mdp.replace(horizon=None) with gamma < 1)"
            )
        rng = as_rng(self.random_state, "random_state")
        if self.reward == "tabular":
            mdp = mdp.replace(features=reward_features(mdp, "tabular"), true_weights=None)
        demonstration = StateActionDemonstration(mdp, demonstrations, beta=self.beta, tol=self.tol)
        on_sphere = self.proposal == "sphere"
        d = mdp.n_features
        if on_sphere:
            prior = unit_sphere(d)
            start, propose = prior.sample(rng, self.n_chains), prior.proposal()
        else:
            start = rng.uniform(-self.bound, self.bound, size=(self.n_chains, d))
            propose = mh.box_coordinate_proposal()
        per_chain = -(-self.n_samples // self.n_chains)
        run = run_chains(
            self._log_density(demonstration), propose, start, burn_in=self.burn_in,
            n_keep=per_chain, thin=self.thin, step_size=self.step_size,
            target_acceptance=self.target_acceptance if on_sphere else None, rng=rng,
            progress=progress,
        )  # fmt: skip
        chains, log_posterior = run.positions, run.log_density
        phi = mdp.features
        self.chains_ = chains
        self.log_posterior_ = log_posterior
        self.samples_ = chains.reshape(-1, d)[: self.n_samples]
        self.mean_weights_ = self.samples_.mean(axis=0)
        best = np.unravel_index(np.argmax(log_posterior), log_posterior.shape)
        self.map_weights_ = chains[best]
        self.weights_ = self.mean_weights_
        self.reward_ = linear_reward(phi, self.mean_weights_)
        self.policy_ = value_iteration(mdp, batch_of_one(mdp, self.reward_)).policy[0]
        self.acceptance_rate_ = run.acceptance_rate
        self.feedback_ = demonstration
        return self

    def _log_density(self, demonstration: StateActionDemonstration) -> mh.LogDensity:
        """The log posterior of the demonstrations, planned from each chain's last values.

        ``Q*`` of ``beta r`` is ``beta Q*`` of ``r``, so the reward is planned unscaled and
        the likelihood is the demonstration's own, ``sum_(s, a) n_sa log softmax(beta
        Q*(s, .))_a`` (Eq. 2); the uniform prior adds a constant inside its support.
        """
        mdp, counts, beta, tol = (demonstration.mdp, demonstration.counts,
                                  demonstration.beta, demonstration.tol)  # fmt: skip
        phi, warm, box = mdp.features, self.warm_start, self.proposal != "sphere"
        if self.planner == "value_iteration":

            def log_density(W: np.ndarray, values):
                rewards = unambiguous_batch(mdp, linear_reward(phi, W))
                result = value_iteration(mdp, rewards, tol=tol, V0=values if warm else None)
                value = boltzmann_log_likelihood(result.Q, counts, beta)
                if box:
                    value = np.where(np.all(np.abs(W) <= self.bound, axis=1), value, -np.inf)
                return value, result.V

            return log_density
        planner = PolicyIteration(mdp)
        boltzmann_log_likelihood(np.zeros((1, *counts.shape)), counts, beta)  # checks counts
        visited = np.flatnonzero(counts.sum(axis=1) > 0)
        visits, pairs = counts[visited].sum(axis=1), counts.T[:, visited, None]

        def log_density(W: np.ndarray, values):
            R = np.asarray(linear_reward(phi, W))  # (n, S) or (n, S, A)
            R = R.T[None] if R.ndim == 2 else R.transpose(2, 1, 0)
            start = values.T if warm and values is not None else None
            Q, V, _ = planner.solve(R, V0=start, sweeps=SWEEPS)
            value = _log_likelihood(Q[:, visited], V[visited], pairs, visits, beta)
            if box:
                value = np.where(np.all(np.abs(W) <= self.bound, axis=1), value, -np.inf)
            return value, np.ascontiguousarray(V.T)

        return log_density


def _log_likelihood(Q, V, pairs, visits, beta: float) -> np.ndarray:
    """:func:`boltzmann_log_likelihood` on the visited states, from ``Q`` ``(A, S', n)``.

    ``V = max_a Q`` shifts the log-sum-exp, so ``sum n_sa beta (Q - V) - n_s log sum_b
    exp(beta (Q(s, b) - V(s)))`` is the same sum without overflow (Eq. 2).
    """
    gap = Q - V
    gap *= beta
    linear = np.einsum("asn,asn->n", gap, np.broadcast_to(pairs, gap.shape))
    np.exp(gap, out=gap)
    return linear - visits @ np.log(gap.sum(axis=0))

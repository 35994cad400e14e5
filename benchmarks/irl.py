"""IRL speed on this machine; prints one line per figure.

Run: python benchmarks/irl.py

Targets (2-core machine): MaxEnt IRL on a 1000-state random MDP (10 actions, branching 10,
horizon 50) <= 10 ms per objective and exact gradient, printed beside the previous
implementation (``previous_objective``, on the previous planners of ``benchmarks/planning.py``)
timed in the same run, with both peaks of traced memory; Bayesian IRL on an 8x8 grid with 8 features
(gamma 0.95, value tolerance 1e-6) >= 1,000 MCMC steps per second; 16x16 and 32x32 reported.
"""

from __future__ import annotations

import time

import numpy as np

import rewardlearn as rl
from planning import peak_memory_mb, previous_occupancy_fh, previous_soft_fh
from rewardlearn.algorithms import BayesianIRL, MaxEntIRL, maxent_log_likelihood
from rewardlearn.algorithms.maxent import _adjoint_start
from rewardlearn.data.trajectory import demonstration_pairs


def previous_objective(mdp, demos, w):
    """The previous MaxEnt objective and gradient (state features, finite horizon)."""
    pairs, H = demonstration_pairs(mdp, demos), mdp.horizon
    V, Q, policy = previous_soft_fh(mdp, mdp.features @ w, H)
    log_policy = Q - V[..., None]
    discount = mdp.gamma**pairs.steps
    value = float(discount @ log_policy[pairs.steps, pairs.states, pairs.actions]) / pairs.n_demos
    visits = previous_occupancy_fh(mdp, policy, H, _adjoint_start(mdp, pairs, H))[1]
    np.add.at(visits, (pairs.states, pairs.actions), discount)
    by_reward = visits / pairs.n_demos
    return value, np.tensordot(by_reward.sum(axis=1), mdp.features, axes=(0, 0))


def maxent_iteration() -> None:
    mdp = rl.envs.random_mdp(1000, 10, 8, branching=10, gamma=1.0, horizon=50, rng=0)
    expert = rl.planning.soft_value_iteration(mdp, mdp.reward(mdp.true_weights)).policy
    demos = rl.data.rollouts(mdp, expert, 100, 50, rng=1)
    w = np.random.default_rng(2).normal(size=8)
    objective = maxent_log_likelihood(mdp, demos, w)  # warm caches
    value, gradient = previous_objective(mdp, demos, w)
    assert np.isclose(objective.value, value, rtol=1e-12)
    assert np.allclose(objective.gradient, gradient, rtol=1e-10, atol=1e-12)
    times = {"new": [], "previous": []}
    for _ in range(20):  # interleaved: the machine's load hits both alike
        start = time.perf_counter()
        maxent_log_likelihood(mdp, demos, w)
        times["new"].append(time.perf_counter() - start)
        start = time.perf_counter()
        previous_objective(mdp, demos, w)
        times["previous"].append(time.perf_counter() - start)
    per_iteration, previous = min(times["new"]), min(times["previous"])
    peaks = (
        peak_memory_mb(lambda: maxent_log_likelihood(mdp, demos, w)),
        peak_memory_mb(lambda: previous_objective(mdp, demos, w)),
    )
    start = time.perf_counter()
    fitted = MaxEntIRL().fit(mdp, demos)
    fit_seconds = time.perf_counter() - start
    alignment = rl.metrics.alignment(fitted.weights_, mdp.true_weights)
    print(
        f"MaxEnt IRL, random MDP (1000 states, 10 actions, branching 10, horizon 50, 100 demos): "
        f"{per_iteration * 1e3:.1f} ms per objective and exact gradient (goal <= 10 ms; "
        f"previous implementation {previous * 1e3:.1f} ms, {previous / per_iteration:.2f}x; "
        f"peak memory {peaks[0]:.1f} MB, previous {peaks[1]:.1f} MB); "
        f"full fit {fit_seconds:.2f} s, {fitted.n_iter_} L-BFGS iterations, alignment "
        f"{alignment:.3f}"
    )


def birl_throughput(size: int, n_chains: int, steps: int) -> None:
    mdp = rl.envs.feature_gridworld(size, 8, gamma=0.95, rng=0)
    reward = mdp.reward(mdp.true_weights)
    expert = rl.planning.boltzmann_policy(mdp, reward, beta=10)
    demos = rl.data.rollouts(mdp, expert, 20, 30, rng=1)
    per_chain = steps // n_chains
    sampler = BayesianIRL(
        n_samples=per_chain * n_chains // 2, burn_in=per_chain // 2, n_chains=n_chains,
        tol=1e-6, random_state=0,
    )  # fmt: skip
    start = time.perf_counter()
    sampler.fit(mdp, demos)
    seconds = time.perf_counter() - start
    total = per_chain * n_chains
    print(
        f"Bayesian IRL {size}x{size} grid, {n_chains} chain(s): {total / seconds:,.0f} MCMC "
        f"steps per second ({total} steps in {seconds:.2f} s, acceptance "
        f"{sampler.acceptance_rate_:.2f})"
    )


def main() -> None:
    maxent_iteration()
    for size, steps in ((8, 4000), (16, 2000), (32, 1000)):
        for chains in (1, 8):
            birl_throughput(size, chains, steps)


if __name__ == "__main__":
    main()

"""Bayesian IRL speed: MCMC steps per second beside the goals and a plain baseline.

Run: python benchmarks/birl_speed.py [--repeats N]

Both planners of :class:`~rewardlearn.algorithms.BayesianIRL` are timed: value iteration
(the default) and exact policy iteration (``planner="policy_iteration"``).

Goals (2-core machine, 8 features, gamma 0.95): 8x8 grid >= 5,000 steps/s on one chain and
>= 20,000 on 8; 32x32 grid >= 1,000 and >= 2,000. The baseline is Bayesian IRL as it is
usually written (Ramachandran & Amir 2007): every chain's proposal planned by value
iteration to 1e-6, warm-started from the chain's current values, batched over chains; it is
measured in the same run. Peak memory is tracemalloc's, over one fit.
"""

from __future__ import annotations

import argparse
import time
import tracemalloc

import numpy as np

import rewardlearn as rl
from rewardlearn.algorithms import BayesianIRL

GOALS = {(8, 1): 5000, (8, 8): 20000, (32, 1): 1000, (32, 8): 2000}
STEPS = {8: 4000, 32: 1000}


def world(size: int):
    mdp = rl.envs.feature_gridworld(size, 8, gamma=0.95, rng=0)
    expert = rl.planning.boltzmann_policy(mdp, mdp.reward(mdp.true_weights), beta=10)
    return mdp, rl.data.rollouts(mdp, expert, 20, 30, rng=1)


def ours(mdp, demos, n_chains: int, steps: int, planner: str = "value_iteration") -> None:
    per_chain = steps // n_chains
    BayesianIRL(
        n_samples=per_chain * n_chains // 2, burn_in=per_chain // 2, n_chains=n_chains,
        tol=1e-6, planner=planner, random_state=0,
    ).fit(mdp, demos)  # fmt: skip


def exact(mdp, demos, n_chains: int, steps: int) -> None:
    ours(mdp, demos, n_chains, steps, "policy_iteration")


def baseline(mdp, demos, n_chains: int, steps: int, beta=10.0, tol=1e-6, step=0.2) -> None:
    """Plain warm-started value-iteration BIRL on the unit sphere, chains batched."""
    rng = np.random.default_rng(0)
    S, A, gamma, phi = mdp.n_states, mdp.n_actions, mdp.gamma, mdp.features
    B = mdp.backup_matrix * gamma
    counts = rl.feedback.demonstrations.action_counts(mdp, demos)  # (S, A)

    def plan(W, V):
        R = phi @ W.T  # (S, n)
        while True:
            Q = (B @ V).reshape(A, S, -1) + R
            new = Q.max(axis=0)
            if np.max(np.abs(new - V)) < tol:
                return Q, new
            V = new

    def log_likelihood(Q):
        z = beta * Q
        top = z.max(axis=0)
        lse = top + np.log(np.exp(z - top).sum(axis=0))  # (S, n)
        return np.einsum("asn,sa->n", z, counts) - counts.sum(axis=1) @ lse

    W = rng.standard_normal((n_chains, phi.shape[1]))
    W /= np.linalg.norm(W, axis=1, keepdims=True)
    Q, V = plan(W, np.zeros((S, n_chains)))
    L = log_likelihood(Q)
    for _ in range(steps // n_chains):
        P = W + step * rng.standard_normal(W.shape)
        P /= np.linalg.norm(P, axis=1, keepdims=True)
        Qp, Vp = plan(P, V)
        Lp = log_likelihood(Qp)
        accept = np.log(rng.random(n_chains)) < Lp - L
        W[accept], V[:, accept], L[accept] = P[accept], Vp[:, accept], Lp[accept]


def best_rate(run, mdp, demos, n_chains, steps, repeats):
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        run(mdp, demos, n_chains, steps)
        best = min(best, time.perf_counter() - start)
    return (steps // n_chains) * n_chains / best


def peak(run, mdp, demos, n_chains, steps) -> float:
    tracemalloc.start()
    run(mdp, demos, n_chains, steps)
    _, top = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return top / 2**20


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="best of this many runs")
    repeats = parser.parse_args().repeats
    for size in (8, 32):
        mdp, demos = world(size)
        steps = STEPS[size]
        for n_chains in (1, 8):
            plain = best_rate(baseline, mdp, demos, n_chains, steps, repeats)
            for label, run in (("value iteration", ours), ("policy iteration", exact)):
                rate = best_rate(run, mdp, demos, n_chains, steps, repeats)
                memory = peak(run, mdp, demos, n_chains, steps)
                print(
                    f"Bayesian IRL {size}x{size} grid, {n_chains} chain(s), {label}: "
                    f"{rate:,.0f} steps/s (goal {GOALS[size, n_chains]:,}); plain warm-started "
                    f"value-iteration BIRL {plain:,.0f} steps/s, ratio {rate / plain:.1f}x; "
                    f"peak memory {memory:.2f} MiB"
                )


if __name__ == "__main__":
    main()

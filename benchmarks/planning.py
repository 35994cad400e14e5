"""Planner speed and memory on this machine; prints one line per figure.

Run: python benchmarks/planning.py [--repeat N]

Targets (2-core machine): value iteration on a 100x100 gridworld <= 1 s and <= 100 MB peak;
soft value iteration for 1,000 rewards on 16x16 <= 2 s; finite-horizon soft backup plus
occupancy on a 1000-state random MDP <= 30 ms, with the same policy as a dense reference.
"""

from __future__ import annotations

import argparse
import time
import tracemalloc

import numpy as np
from scipy.special import logsumexp

import rewardlearn as rl


def best_time(function, repeat: int) -> tuple[float, object]:
    """Smallest wall time over ``repeat`` calls, and the last result."""
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return min(times), result


def peak_memory_mb(function) -> float:
    """Peak memory allocated by ``function`` (numpy and Python allocations), in MB."""
    tracemalloc.start()
    tracemalloc.reset_peak()
    function()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak / 1e6


def dense_reference_soft_fh(mdp, reward, horizon):
    """Textbook finite-horizon soft backup and forward pass on dense arrays."""
    P = mdp.dense_transitions()  # (S, A, S)
    V = np.zeros(mdp.n_states)
    policies = []
    for _ in range(horizon):
        Q = reward[:, None] + mdp.gamma * P @ V
        V = logsumexp(Q, axis=1)
        policies.append(np.exp(Q - V[:, None]))
    policies = policies[::-1]
    D, total = mdp.initial.copy(), np.zeros(mdp.n_states)
    for t in range(horizon):
        total += D
        D = np.einsum("s,sa,sap->p", D, policies[t], P)
    return np.array(policies), total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    repeat = parser.parse_args().repeat

    grid = rl.envs.feature_gridworld(100, 8, gamma=0.99, rng=0)
    reward = grid.reward(grid.true_weights)
    rl.planning.value_iteration(grid, reward, tol=1e-6)  # warm caches (continuation matrix)
    seconds, result = best_time(lambda: rl.planning.value_iteration(grid, reward, tol=1e-6), repeat)
    memory = peak_memory_mb(lambda: rl.planning.value_iteration(grid, reward, tol=1e-6))
    print(
        f"value_iteration 100x100 grid (10000 states, 5 actions, gamma 0.99, tol 1e-6): "
        f"{seconds:.3f} s, {result.n_iter} iterations, peak memory {memory:.1f} MB "
        f"(targets 1 s, 100 MB)"
    )
    classic = lambda: rl.planning.value_iteration(grid, reward, tol=1e-6, extrapolate=False)  # noqa: E731
    seconds, result = best_time(classic, max(1, repeat // 2))
    print(f"  the same with classic sup-norm stopping: {seconds:.3f} s, {result.n_iter} iterations")

    small = rl.envs.feature_gridworld(16, 8, gamma=0.95, rng=0)
    weights = np.random.default_rng(0).normal(size=(1000, 8))
    rewards = small.reward(weights / np.linalg.norm(weights, axis=1, keepdims=True))
    rl.planning.soft_value_iteration(small, rewards[:2])
    seconds, result = best_time(
        lambda: rl.planning.soft_value_iteration(small, rewards, tol=1e-8), max(1, repeat // 2)
    )
    print(
        f"soft_value_iteration 1000 rewards at once, 16x16 grid (gamma 0.95, tol 1e-8): "
        f"{seconds:.3f} s, {result.n_iter} iterations (target 2 s)"
    )

    garnet = rl.envs.random_mdp(1000, 10, 8, branching=10, gamma=1.0, horizon=50, rng=0)
    reward = garnet.reward(garnet.true_weights)

    def backup_and_occupancy():
        soft = rl.planning.soft_value_iteration(garnet, reward)
        return soft.policy, rl.planning.occupancy(garnet, soft.policy)

    backup_and_occupancy()
    seconds, (policy, occ) = best_time(backup_and_occupancy, repeat * 4)
    reference_seconds, (reference_policy, reference_state) = best_time(
        lambda: dense_reference_soft_fh(garnet, reward, 50), 2
    )
    policy_gap = float(np.max(np.abs(policy - reference_policy)))
    occupancy_gap = float(np.max(np.abs(occ.state - reference_state)))
    print(
        f"finite-horizon soft backup + occupancy, random MDP (1000 states, 10 actions, "
        f"branching 10, horizon 50): {seconds * 1e3:.1f} ms (target 30 ms); dense reference "
        f"{reference_seconds * 1e3:.0f} ms; max policy difference {policy_gap:.1e}, max "
        f"occupancy difference {occupancy_gap:.1e} (must be <= 1e-6)"
    )


if __name__ == "__main__":
    main()

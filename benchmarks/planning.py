"""Planner speed and memory on this machine; prints one line per figure.

Run: python benchmarks/planning.py [--repeat N] [--imitation-python PATH]

Targets (2-core machine): value iteration on a 100x100 gridworld <= 1 s and <= 100 MB peak;
soft value iteration for 1,000 rewards on 16x16 <= 0.5 s; finite-horizon soft backup plus
occupancy on a 1000-state random MDP <= 6 ms, with the same policy as a dense reference.
Each of the last two is printed beside the previous implementation (kept below as plain
functions) timed in the same run, with both peaks of traced memory; the backup and
occupancy also beside the ``imitation`` library's ``mce_partition_fh`` +
``mce_occupancy_measures`` on the same MDP, run by the python of a separate environment
holding ``imitation`` (``benchmarks/imitation_side.py --mce``; skipped when there is none).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import tempfile
import time
import tracemalloc
from functools import partial
from pathlib import Path

import numpy as np
from scipy.special import logsumexp

import rewardlearn as rl
from rewardlearn.envs.shapes import policy_to_internal, reward_to_internal, to_public
from rewardlearn.planning._arrays import column_chunks, discounted_backup_matrix
from rewardlearn.planning._iterate import iterate

IMITATION_PYTHON = "/tmp/imitation-venv/bin/python"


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


def previous_soft_fh(mdp, reward, horizon):
    """The previous finite-horizon soft backup: internal arrays, then public copies."""
    R, _ = reward_to_internal(mdp, reward)
    S, A = mdp.n_states, mdp.n_actions
    matrix = discounted_backup_matrix(mdp)
    U, Z, policy = (
        np.empty((horizon, S, 1)),
        np.empty((horizon, A, S, 1)),
        np.empty((horizon, A, S, 1)),
    )
    U_next = np.zeros((S, 1))
    with np.errstate(under="ignore"):
        for t in range(horizon - 1, -1, -1):
            np.add((matrix @ U_next[:, 0]).reshape(A, S, 1), R, out=Z[t])
            peak = Z[t].max(axis=0)
            np.subtract(Z[t], peak, out=policy[t])
            np.exp(policy[t], out=policy[t])
            total = policy[t].sum(axis=0)
            policy[t] /= total
            U_next = peak + np.log(total)
            U[t] = U_next
    return (
        to_public(U / 1.0, False),
        to_public(Z / 1.0, False, actions=True),
        to_public(policy, False, actions=True),
    )


def previous_occupancy_fh(mdp, policy, horizon, start=None):
    """The previous finite-horizon forward pass, one allocation per product.

    ``start`` ``(H, S)`` is mass entering at each step (by default ``mdp.initial`` at 0).
    """
    pi, _ = policy_to_internal(mdp, policy, horizon)
    S, A = mdp.n_states, mdp.n_actions
    start = mdp.initial[None] if start is None else start
    D, state_action = start[0][:, None].copy(), np.zeros((A, S, 1))
    for t in range(horizon):
        joint = D * pi[t]
        state_action += 1.0 * joint
        if t + 1 < horizon:
            D = (mdp.forward_matrix @ joint.reshape(A * S, 1)[:, 0]).reshape(S, 1)
            if len(start) > 1:
                D += start[t + 1][:, None]
    return to_public(state_action.sum(axis=0), False), to_public(state_action, False, actions=True)


def previous_soft_step(matrix, scaled_reward, work, U):
    """The previous infinite-horizon soft backup step (element-wise range test)."""
    shifted = (matrix @ U).reshape(work.shape[0], *U.shape)
    shifted += scaled_reward - U
    with np.errstate(over="ignore", under="ignore"):
        np.exp(shifted, out=work)
        total = work.sum(axis=0)
        if np.all((total > 1e-280) & (total < 1e280)):
            return np.log(total), (shifted, total)
        peak = shifted.max(axis=0)
        np.exp(shifted - peak, out=work)
        total = work.sum(axis=0)
        return peak + np.log(total), (shifted, total)


def previous_soft_vi_batch(mdp, rewards, tol):
    """The previous batched soft value iteration (beta 1): one chunk after another."""
    R, _ = reward_to_internal(mdp, rewards)
    gamma, S, A, n = mdp.gamma, mdp.n_states, mdp.n_actions, R.shape[-1]
    U = np.zeros((S, n))
    scale = np.max(np.abs(R)) + np.log(A)
    max_iter = rl.planning._arrays.iteration_bound(gamma, tol, scale / (1.0 - gamma))
    matrix = discounted_backup_matrix(mdp)
    options = {"gamma": gamma, "tol": tol, "max_iter": max_iter, "extrapolate": True}
    Z, policy, iterations = np.empty((A, S, n)), np.empty((A, S, n)), 0
    for cols in column_chunks(n, A * S):
        work = np.empty((A, S, cols.stop - cols.start))
        done = iterate(
            partial(previous_soft_step, matrix, R[..., cols], work), U[:, cols], **options
        )
        shifted, total = done.extras
        U[:, cols] = done.source + done.change
        Z[..., cols] = shifted + done.source
        policy[..., cols] = work / total
        iterations = max(iterations, done.n_iter)
    return to_public(U, True), to_public(policy, True, actions=True), iterations


def imitation_seconds(python: str, mdp, reward, horizon: int, repeat: int):
    """Best time of imitation's ``mce_partition_fh`` + ``mce_occupancy_measures``, or None."""
    if not Path(python).exists():
        return None, f"no imitation python at {python}"
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "mdp.npz"
        np.savez(path, transitions=mdp.dense_transitions(), reward=reward, initial=mdp.initial,
                 horizon=horizon)  # fmt: skip
        side = Path(__file__).with_name("imitation_side.py")
        run = subprocess.run(
            [python, str(side), "--mce", str(path), "--repeat", str(repeat)],
            capture_output=True, text=True, check=False,
        )  # fmt: skip
    if run.returncode != 0:
        return None, run.stderr.strip().splitlines()[-1] if run.stderr else "failed"
    return json.loads(run.stdout.strip().splitlines()[-1]), ""


def line(name, seconds, goal, previous, unit="ms", peaks=None) -> str:
    """One figure beside its goal and the previous implementation timed in the same run."""
    scale = 1e3 if unit == "ms" else 1.0
    text = (
        f"{name}: {seconds * scale:.{1 if unit == 'ms' else 3}f} {unit} (goal <= {goal} {unit}; "
        f"previous implementation {previous * scale:.{1 if unit == 'ms' else 3}f} {unit}, "
        f"{previous / seconds:.2f}x)"
    )
    if peaks:
        text += f"; peak memory {peaks[0]:.1f} MB (previous {peaks[1]:.1f} MB)"
    return text


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--imitation-python", default=IMITATION_PYTHON)
    args = parser.parse_args()
    repeat, imitation_python = args.repeat, args.imitation_python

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
    batch = lambda: rl.planning.soft_value_iteration(small, rewards, tol=1e-8)  # noqa: E731
    previous = lambda: previous_soft_vi_batch(small, rewards, 1e-8)  # noqa: E731
    times = {"new": [], "previous": []}
    for _ in range(max(1, repeat // 2)):  # interleaved: the machine's load hits both alike
        times["new"].append(best_time(batch, 1)[0])
        times["previous"].append(best_time(previous, 1)[0])
    result, (_, old_policy, old_iterations) = batch(), previous()
    assert np.array_equal(result.policy, old_policy) and result.n_iter == old_iterations
    peaks = (peak_memory_mb(batch), peak_memory_mb(previous))
    print(
        line(
            f"soft_value_iteration 1000 rewards at once, 16x16 grid (gamma 0.95, tol 1e-8, "
            f"{result.n_iter} iterations, policies identical to the previous)",
            min(times["new"]), 0.5, min(times["previous"]), unit="s", peaks=peaks,
        )
    )  # fmt: skip

    garnet = rl.envs.random_mdp(1000, 10, 8, branching=10, gamma=1.0, horizon=50, rng=0)
    reward = garnet.reward(garnet.true_weights)

    def backup_and_occupancy():
        soft = rl.planning.soft_value_iteration(garnet, reward)
        return soft.policy, rl.planning.occupancy(garnet, soft.policy)

    def previous_backup_and_occupancy():
        policy = previous_soft_fh(garnet, reward, 50)[2]
        return policy, previous_occupancy_fh(garnet, policy, 50)

    backup_and_occupancy(), previous_backup_and_occupancy()
    times = {"new": [], "previous": []}
    for _ in range(repeat * 4):
        times["new"].append(best_time(backup_and_occupancy, 1)[0])
        times["previous"].append(best_time(previous_backup_and_occupancy, 1)[0])
    seconds = min(times["new"])
    policy, occ = backup_and_occupancy()
    old_policy, (old_state, _) = previous_backup_and_occupancy()
    # the policy is the same bits; the visitation is summed in another order (1e-14 relative)
    assert np.array_equal(policy, old_policy)
    drift = float(np.max(np.abs(occ.state - old_state)) / np.max(np.abs(old_state)))
    assert drift <= 1e-12, drift
    reference_seconds, (reference_policy, reference_state) = best_time(
        lambda: dense_reference_soft_fh(garnet, reward, 50), 2
    )
    policy_gap = float(np.max(np.abs(policy - reference_policy)))
    occupancy_gap = float(np.max(np.abs(occ.state - reference_state)))
    peaks = (peak_memory_mb(backup_and_occupancy), peak_memory_mb(previous_backup_and_occupancy))
    print(
        line(
            "finite-horizon soft backup + occupancy, random MDP (1000 states, 10 actions, "
            "branching 10, horizon 50; the previous policy bit for bit)",
            seconds, 6, min(times["previous"]), peaks=peaks,
        )
        + f"; visitation within {drift:.0e} of the previous (relative, must be <= 1e-12)"
        + f"; dense reference {reference_seconds * 1e3:.0f} ms; max policy difference "
        f"{policy_gap:.1e}, max occupancy difference {occupancy_gap:.1e} (must be <= 1e-6)"
    )  # fmt: skip
    theirs, why = imitation_seconds(imitation_python, garnet, reward, 50, repeat * 2)
    if theirs is None:
        print(f"  imitation mce_partition_fh + mce_occupancy_measures: skipped ({why})")
    else:
        gap = np.max(np.abs(np.asarray(theirs["policy"]) - policy[0]))
        print(
            f"  imitation mce_partition_fh + mce_occupancy_measures on the same MDP: "
            f"{theirs['seconds'] * 1e3:.1f} ms, {theirs['seconds'] / seconds:.1f}x ours; max "
            f"step-0 policy difference {gap:.1e}"
        )


if __name__ == "__main__":
    main()

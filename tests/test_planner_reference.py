"""Planner outputs against reference values saved from an earlier implementation.

``tests/data/planner_reference.npz`` holds the finite-horizon soft backup (values, action
values, policy), its occupancy, soft value iteration for a batch of rewards on a grid, and
the MaxEnt IRL objective with its exact gradient, on small seeded MDPs. Faster versions of
these planners must reproduce them: everything is float64 and compared with rtol 1e-10
(atol 1e-12 for entries that are zero up to rounding).

Regenerate (only when a change of results is intended): python tests/test_planner_reference.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn.algorithms import maxent_log_likelihood

REFERENCE = Path(__file__).parent / "data" / "planner_reference.npz"
RTOL, ATOL = 1e-10, 1e-12


def compute() -> dict[str, np.ndarray]:
    """The planner outputs the reference file records."""
    out = {}
    garnet = rl.envs.random_mdp(60, 4, 5, branching=5, gamma=1.0, horizon=12, rng=3)
    reward = garnet.reward(garnet.true_weights)
    soft = rl.planning.soft_value_iteration(garnet, reward)
    occ = rl.planning.occupancy(garnet, soft.policy)
    out.update(fh_V=soft.V, fh_Q=soft.Q, fh_policy=soft.policy)
    out.update(fh_state=occ.state, fh_state_action=occ.state_action)
    batch = garnet.reward(np.random.default_rng(4).normal(size=(3, 5)))
    soft_batch = rl.planning.soft_value_iteration(garnet, batch, beta=2.0)
    out.update(fh_batch_V=soft_batch.V, fh_batch_policy=soft_batch.policy)
    occ_batch = rl.planning.occupancy(garnet, soft_batch.policy)
    out.update(fh_batch_state=occ_batch.state, fh_batch_state_action=occ_batch.state_action)

    grid = rl.envs.feature_gridworld(6, 4, gamma=0.9, rng=1)
    weights = np.random.default_rng(5).normal(size=(37, 4))
    rewards = grid.reward(weights / np.linalg.norm(weights, axis=1, keepdims=True))
    vi = rl.planning.soft_value_iteration(grid, rewards, tol=1e-10)
    out.update(vi_V=vi.V, vi_Q=vi.Q, vi_policy=vi.policy, vi_n_iter=np.array(vi.n_iter))
    vi_hot = rl.planning.soft_value_iteration(grid, rewards[:5], beta=50.0, tol=1e-10)
    out.update(vi_hot_V=vi_hot.V, vi_hot_policy=vi_hot.policy)

    expert = rl.planning.soft_value_iteration(garnet, reward).policy
    demos = rl.data.rollouts(garnet, expert, 15, 12, rng=6)
    w = np.random.default_rng(7).normal(size=5)
    objective = maxent_log_likelihood(garnet, demos, w, l2=0.1)
    out.update(maxent_value=np.array(objective.value), maxent_gradient=objective.gradient)
    stationary = rl.envs.random_mdp(40, 3, 4, branching=4, gamma=0.9, rng=8)
    true_reward = stationary.reward(stationary.true_weights)
    expert = rl.planning.soft_value_iteration(stationary, true_reward).policy
    demos = rl.data.rollouts(stationary, expert, 10, 15, rng=9)
    objective = maxent_log_likelihood(stationary, demos, np.random.default_rng(10).normal(size=4))
    out.update(maxent_inf_value=np.array(objective.value), maxent_inf_gradient=objective.gradient)
    return out


@pytest.fixture(scope="module")
def computed() -> dict[str, np.ndarray]:
    return compute()


def test_reference_has_every_output(computed):
    with np.load(REFERENCE) as saved:
        assert sorted(saved.files) == sorted(computed)


@pytest.mark.parametrize(
    "name",
    [
        "fh_V", "fh_Q", "fh_policy", "fh_state", "fh_state_action", "fh_batch_V",
        "fh_batch_policy", "fh_batch_state", "fh_batch_state_action", "vi_V", "vi_Q",
        "vi_policy", "vi_n_iter", "vi_hot_V", "vi_hot_policy", "maxent_value",
        "maxent_gradient", "maxent_inf_value", "maxent_inf_gradient",
    ],
)  # fmt: skip
def test_matches_reference(computed, name):
    with np.load(REFERENCE) as saved:
        expected = saved[name]
    assert computed[name].shape == expected.shape
    np.testing.assert_allclose(computed[name], expected, rtol=RTOL, atol=ATOL)


if __name__ == "__main__":
    np.savez_compressed(REFERENCE, **compute())
    print(f"wrote {REFERENCE}")

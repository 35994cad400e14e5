"""Seeded Bayesian IRL runs against reference draws saved in ``tests/data/birl_reference.npz``.

The reference was drawn with the likelihood planned by value iteration to ``tol``. That
planner must reproduce it exactly; the exact planner (``planner="policy_iteration"``) must
not change the Metropolis-Hastings decisions: the PolicyWalk draws (fixed steps) are equal, and
the sphere draws, whose adapted step
sizes see the log densities, agree to ``SAMPLE_ATOL`` (measured: 3e-6, and 3e-4 with slip,
where the step sizes drift apart furthest); every log posterior agrees to
``LOG_POSTERIOR_RTOL`` (measured: 4e-5, the value-iteration error ``tol / (1 - gamma)``
times beta and the demonstration counts). The acceptance rates are equal. Regenerate with
``python tests/algorithms/test_birl_reference.py``.
"""

from pathlib import Path

import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn.algorithms import BayesianIRL

REFERENCE = Path(__file__).resolve().parents[1] / "data" / "birl_reference.npz"
SAMPLE_ATOL = 1e-3
LOG_POSTERIOR_RTOL = 1e-4

CASES = {
    "sphere_1": ("grid", {"n_chains": 1, "n_samples": 300, "burn_in": 100}),
    "sphere_4": ("grid", {"n_chains": 4, "n_samples": 800, "burn_in": 100, "thin": 2}),
    "walk_3": (
        "grid",
        {
            "n_chains": 3,
            "n_samples": 600,
            "burn_in": 50,
            "proposal": "policy_walk",
            "step_size": 0.1,
        },
    ),
    "slip_2": ("slip", {"n_chains": 2, "n_samples": 400, "burn_in": 50}),
    "tabular_2": ("small", {"n_chains": 2, "n_samples": 200, "burn_in": 50, "reward": "tabular"}),
}


def world(name):
    """A small grid with Boltzmann-rational demonstrations."""
    size, features, slip = {"grid": (6, 4, 0.0), "slip": (6, 4, 0.2), "small": (3, 3, 0.0)}[name]
    mdp = rl.envs.feature_gridworld(size, features, gamma=0.9, slip=slip, rng=1)
    expert = rl.planning.boltzmann_policy(mdp, mdp.reward(mdp.true_weights), beta=10)
    return mdp, rl.data.rollouts(mdp, expert, 6, 12, rng=2)


def run(case, planner="value_iteration"):
    name, settings = CASES[case]
    mdp, demos = world(name)
    birl = BayesianIRL(beta=5.0, random_state=7, planner=planner, **settings)
    return birl.fit(mdp, demos)


def draws():
    """Every case's samples, log posterior, acceptance rate and posterior mean."""
    out = {}
    for case in CASES:
        birl = run(case)
        out[f"{case}_samples"] = birl.samples_
        out[f"{case}_log_posterior"] = birl.log_posterior_
        out[f"{case}_acceptance"] = np.array(birl.acceptance_rate_)
        out[f"{case}_mean"] = birl.mean_weights_
    return out


@pytest.mark.parametrize("case", sorted(CASES))
def test_value_iteration_replays_the_reference_exactly(case):
    reference = np.load(REFERENCE)
    birl = run(case)
    assert birl.acceptance_rate_ == reference[f"{case}_acceptance"]
    np.testing.assert_array_equal(birl.samples_, reference[f"{case}_samples"])
    np.testing.assert_array_equal(birl.log_posterior_, reference[f"{case}_log_posterior"])
    np.testing.assert_array_equal(birl.mean_weights_, reference[f"{case}_mean"])


@pytest.mark.parametrize("case", sorted(CASES))
def test_policy_iteration_draws_match_the_reference(case):
    reference = np.load(REFERENCE)
    birl = run(case, "policy_iteration")
    assert birl.acceptance_rate_ == reference[f"{case}_acceptance"]
    atol = 0.0 if CASES[case][1].get("proposal") == "policy_walk" else SAMPLE_ATOL
    np.testing.assert_allclose(birl.samples_, reference[f"{case}_samples"], rtol=0, atol=atol)
    np.testing.assert_allclose(birl.mean_weights_, reference[f"{case}_mean"], rtol=0, atol=atol)
    np.testing.assert_allclose(
        birl.log_posterior_, reference[f"{case}_log_posterior"], rtol=LOG_POSTERIOR_RTOL
    )


@pytest.mark.parametrize("planner", ["value_iteration", "policy_iteration"])
def test_seeded_runs_are_bit_identical(planner):
    first, second = run("sphere_4", planner), run("sphere_4", planner)
    np.testing.assert_array_equal(first.samples_, second.samples_)
    np.testing.assert_array_equal(first.log_posterior_, second.log_posterior_)


if __name__ == "__main__":
    np.savez(REFERENCE, **draws())

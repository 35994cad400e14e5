"""Property tests on random MDPs: invariants that must hold for every MDP."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import logsumexp

import rewardlearn as rl
from dense_reference import bellman_residual, dense_policy_values


@st.composite
def mdps(draw, with_terminals=True):
    n_states = draw(st.integers(1, 12))
    n_actions = draw(st.integers(1, 4))
    branching = draw(st.integers(1, n_states))
    gamma = draw(st.floats(0.0, 0.95))
    seed = draw(st.integers(0, 2**32 - 1))
    mdp = rl.envs.random_mdp(n_states, n_actions, 3, branching=branching, gamma=gamma, rng=seed)
    if with_terminals and draw(st.booleans()):
        terminal = np.random.default_rng(seed).random(n_states) < 0.3
        mdp = mdp.replace(terminal=terminal)
    return mdp, np.random.default_rng(seed + 1)


SETTINGS = settings(max_examples=60, deadline=None)


@SETTINGS
@given(mdps())
def test_value_iteration_reaches_tol(case):
    mdp, rng = case
    R = rng.normal(size=(mdp.n_states, mdp.n_actions)) * 3
    # a batch of one: the MDPs drawn include S = A, where a 2-D (S, A) reward is ambiguous
    batch = rl.planning.value_iteration(mdp, R[None], tol=1e-9)
    result = rl.planning.PlanningResult(
        batch.V[0], batch.Q[0], batch.policy[0], batch.n_iter, batch.residual, batch.converged
    )
    assert bellman_residual(mdp, R, result.V) < 1e-9
    # the greedy policy is optimal
    V_pi = dense_policy_values(mdp, result.policy, R)
    assert np.max(np.abs(V_pi - result.V)) < 1e-9 / (1 - mdp.gamma) + 1e-9


@SETTINGS
@given(mdps())
def test_batched_planners_equal_single_solves(case):
    mdp, rng = case
    n = mdp.n_states + 1  # (S, A) with S = A = n would be refused as ambiguous
    R = rng.normal(size=(n, mdp.n_states))
    hard = rl.planning.value_iteration(mdp, R, tol=1e-10)
    soft = rl.planning.soft_value_iteration(mdp, R, beta=2.0, tol=1e-10)
    for i in range(n):
        np.testing.assert_allclose(
            hard.V[i], rl.planning.value_iteration(mdp, R[i], tol=1e-10).V, atol=1e-8
        )
        single = rl.planning.soft_value_iteration(mdp, R[i], beta=2.0, tol=1e-10)
        np.testing.assert_allclose(soft.V[i], single.V, atol=1e-8)
        np.testing.assert_allclose(soft.policy[i], single.policy, atol=1e-8)


@SETTINGS
@given(mdps())
def test_soft_fixed_point(case):
    mdp, rng = case
    R = rng.normal(size=mdp.n_states)
    beta = float(rng.uniform(0.1, 50))
    result = rl.planning.soft_value_iteration(mdp, R, beta=beta, tol=1e-10)
    P = mdp.dense_transitions()
    P[mdp.terminal] = 0.0
    Q = R[:, None] + mdp.gamma * P @ result.V
    np.testing.assert_allclose(result.V, logsumexp(beta * Q, axis=1) / beta, atol=1e-8)
    np.testing.assert_allclose(result.policy.sum(axis=1), 1.0)


@SETTINGS
@given(mdps(), st.integers(1, 15))
def test_occupancy_sums_and_value_identity(case, horizon):
    mdp, rng = case
    policy = rng.dirichlet(np.ones(mdp.n_actions), size=mdp.n_states)
    R = rng.normal(size=(mdp.n_states, mdp.n_actions))
    occ = rl.planning.occupancy(mdp, policy)
    V = rl.planning.policy_evaluation(mdp, policy, R[None])[0]  # S = A may be drawn
    assert np.isclose(np.sum(occ.state_action * R), mdp.initial @ V, atol=1e-8)
    effective = 1 / (1 - mdp.gamma)
    if mdp.terminal.any():
        assert occ.state.sum() <= effective + 1e-9
    else:
        assert np.isclose(occ.state.sum(), effective, rtol=1e-9)
    finite = rl.planning.occupancy(mdp, policy, horizon=horizon, discount=1.0)
    if not mdp.terminal.any():
        assert np.isclose(finite.state.sum(), horizon, rtol=1e-12)
    finite_mdp = mdp.replace(gamma=1.0, horizon=horizon)
    V_finite = rl.planning.policy_evaluation(finite_mdp, policy, R[None])[0]
    assert np.isclose(np.sum(finite.state_action * R), mdp.initial @ V_finite[0], atol=1e-8)

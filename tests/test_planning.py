import numpy as np
import pytest
from scipy.special import logsumexp

import rewardlearn as rl
from dense_reference import bellman_residual, dense_policy_values
from rewardlearn.envs import TabularMDP
from rewardlearn.planning import (
    boltzmann_policy,
    greedy_policy,
    occupancy,
    policy_evaluation,
    soft_value_iteration,
    softmax_policy,
    value_iteration,
)


def two_state(gamma=0.9, reward=(0.0, 1.0)):
    """Actions: 0 stays, 1 switches state."""
    P = np.zeros((2, 2, 2))
    P[:, 0, :] = np.eye(2)
    P[:, 1, :] = np.eye(2)[::-1]
    mdp = TabularMDP(P, np.eye(2), gamma=gamma, initial=[1.0, 0.0])
    return mdp, np.array(reward)


class TestValueIteration:
    def test_two_state_closed_form(self):
        gamma = 0.9
        mdp, R = two_state(gamma)
        result = value_iteration(mdp, R, tol=1e-12)
        np.testing.assert_allclose(result.V, [gamma / (1 - gamma), 1 / (1 - gamma)], atol=1e-10)
        np.testing.assert_array_equal(result.policy, [[0, 1], [1, 0]])
        np.testing.assert_allclose(result.Q[0], [gamma * gamma / (1 - gamma), gamma / (1 - gamma)])

    @pytest.mark.parametrize("terminals", [(), [5, 17]])
    @pytest.mark.parametrize("tol", [1e-4, 1e-8])
    def test_bellman_residual_below_tol(self, terminals, tol):
        mdp = rl.envs.feature_gridworld(6, 4, slip=0.3, gamma=0.95, terminals=terminals, rng=1)
        R = mdp.reward(mdp.true_weights)
        result = value_iteration(mdp, R, tol=tol)
        assert result.converged
        assert bellman_residual(mdp, R, result.V) < tol
        np.testing.assert_allclose(result.V, result.Q.max(axis=1))

    def test_span_stopping_agrees_with_classic_stopping(self):
        mdp = rl.envs.feature_gridworld(10, 4, slip=0.1, gamma=0.99, rng=2)
        R = mdp.reward(mdp.true_weights)
        fast = value_iteration(mdp, R, tol=1e-9)
        classic = value_iteration(mdp, R, tol=1e-9, extrapolate=False)
        assert fast.n_iter < classic.n_iter / 3
        np.testing.assert_allclose(fast.V, classic.V, atol=1e-9 / (1 - mdp.gamma))
        assert (
            bellman_residual(mdp, R, fast.V) < 1e-9 and bellman_residual(mdp, R, classic.V) < 1e-9
        )
        soft = soft_value_iteration(mdp, R, tol=1e-9)
        soft_classic = soft_value_iteration(mdp, R, tol=1e-9, extrapolate=False)
        assert soft.n_iter < soft_classic.n_iter
        np.testing.assert_allclose(soft.V, soft_classic.V, atol=1e-9 / (1 - mdp.gamma))

    def test_state_action_reward_and_stochastic_mdp(self, garnet):
        R = np.random.default_rng(0).normal(size=(garnet.n_states, garnet.n_actions))
        result = value_iteration(garnet, R, tol=1e-10)
        assert bellman_residual(garnet, R, result.V) < 1e-10
        # the greedy policy is optimal: its value equals V*
        np.testing.assert_allclose(
            dense_policy_values(garnet, result.policy, R), result.V, atol=1e-8
        )

    def test_batch_equals_loop(self, garnet):
        rng = np.random.default_rng(1)
        for R in (rng.normal(size=(7, garnet.n_states)), rng.normal(size=(7, 30, 4))):
            batch = value_iteration(garnet, R, tol=1e-10)
            assert batch.V.shape == (7, 30) and batch.Q.shape == (7, 30, 4)
            for i in range(7):
                single = value_iteration(garnet, R[i], tol=1e-10)
                np.testing.assert_allclose(batch.V[i], single.V, atol=1e-9)
                np.testing.assert_allclose(batch.policy[i], single.policy)

    def test_warm_start_from_the_solution_stops_at_once(self, grid):
        R = grid.reward(grid.true_weights)
        cold = value_iteration(grid, R, tol=1e-10)
        warm = value_iteration(grid, R, tol=1e-10, V0=cold.V)
        assert warm.n_iter <= 2 < cold.n_iter
        np.testing.assert_allclose(warm.V, cold.V, atol=1e-9)
        with pytest.raises(ValueError, match=r"V0: expected shape \(64,\)"):
            value_iteration(grid, R, V0=np.zeros(3))

    def test_ties_share_probability(self):
        mdp, R = two_state(reward=(1.0, 1.0))
        np.testing.assert_allclose(value_iteration(mdp, R).policy, 0.5)
        np.testing.assert_array_equal(greedy_policy([[1.0, 3.0, 3.0]]), [[0, 0.5, 0.5]])

    def test_terminal_state_collects_its_reward_once(self):
        # a corridor 0 - 1 - 2 with the right end terminal
        mdp = rl.envs.gridworld_from_layout(
            ["..G"], {".": 0, "G": 1}, [0.0, 1.0], terminal_symbols="G"
        )
        result = value_iteration(mdp, mdp.reward(mdp.true_weights), tol=1e-12)
        np.testing.assert_allclose(result.V, [0.95**2, 0.95, 1.0], atol=1e-10)

    def test_finite_horizon_matches_dense_backward_induction(self, garnet):
        R = garnet.reward(garnet.true_weights)
        H = 6
        result = value_iteration(garnet, R, horizon=H)
        assert result.V.shape == (H, 30) and result.policy.shape == (H, 30, 4)
        P = garnet.dense_transitions()
        V = np.zeros(30)
        for t in reversed(range(H)):
            Q = R[:, None] + garnet.gamma * P @ V
            V = Q.max(axis=1)
            np.testing.assert_allclose(result.Q[t], Q, atol=1e-12)
        np.testing.assert_allclose(result.V[0], V, atol=1e-12)

    def test_non_convergence_warns(self, grid):
        with pytest.warns(rl.ConvergenceWarning, match="stopped after 2 iterations"):
            result = value_iteration(grid, grid.reward(grid.true_weights), max_iter=2, tol=1e-12)
        assert not result.converged

    def test_bad_arguments(self, grid):
        with pytest.raises(ValueError, match=r"reward: expected shape \(S,\), \(S, A\)"):
            value_iteration(grid, np.zeros(5))
        with pytest.raises(ValueError, match="tol: expected a positive tolerance"):
            value_iteration(grid, np.zeros(64), tol=0)
        with pytest.raises(ValueError, match="reward: entries must be finite"):
            value_iteration(grid, np.full(64, np.nan))


class TestSoftValueIteration:
    @pytest.mark.parametrize("beta", [0.5, 1.0, 20.0])
    def test_single_state_closed_form(self, beta):
        gamma, r = 0.8, np.array([0.3, -1.0, 2.0])
        mdp = TabularMDP(np.ones((1, 3, 1)), np.eye(3)[None], gamma=gamma, initial=0)
        result = soft_value_iteration(mdp, r[None], beta=beta, tol=1e-12)
        expected = logsumexp(beta * r) / beta / (1 - gamma)
        np.testing.assert_allclose(result.V, [expected], rtol=1e-10)
        np.testing.assert_allclose(result.policy[0], np.exp(beta * r - logsumexp(beta * r)))

    def test_soft_bellman_equation_holds(self, garnet):
        R = garnet.reward(garnet.true_weights)
        result = soft_value_iteration(garnet, R, beta=2.0, tol=1e-10)
        P = garnet.dense_transitions()
        Q = R[:, None] + garnet.gamma * P @ result.V
        np.testing.assert_allclose(result.Q, Q, atol=1e-9)
        np.testing.assert_allclose(result.V, logsumexp(2.0 * Q, axis=1) / 2.0, atol=1e-9)
        np.testing.assert_allclose(result.policy.sum(axis=1), 1.0)

    def test_tends_to_value_iteration_as_beta_grows(self, grid):
        R = grid.reward(grid.true_weights)
        hard = value_iteration(grid, R, tol=1e-10)
        bound = np.log(grid.n_actions) / (1 - grid.gamma)
        gaps = []
        for beta in (1.0, 10.0, 100.0, 1e3, 1e4):
            soft = soft_value_iteration(grid, R, beta=beta, tol=1e-10)
            gap = soft.V - hard.V
            assert np.all(np.isfinite(soft.V)) and np.all(np.isfinite(soft.policy))
            assert gap.min() > -1e-8 and gap.max() <= bound / beta + 1e-8
            gaps.append(gap.max())
        # the gap shrinks like 1 / beta (tied actions keep a log(ties) / beta bonus)
        assert gaps == sorted(gaps, reverse=True) and gaps[-1] < 2e-3
        # at beta = 1e4 the soft policy puts its mass on optimal actions
        optimal = rl.metrics.optimal_actions(grid, R)
        assert np.where(optimal, 0.0, soft.policy).sum(axis=1).max() < 1e-6

    def test_large_beta_finite_horizon_is_stable(self, garnet):
        R = 50 * garnet.reward(garnet.true_weights)
        soft = soft_value_iteration(garnet, R, beta=1e4, horizon=20)
        hard = value_iteration(garnet, R, horizon=20)
        assert np.all(np.isfinite(soft.policy))
        np.testing.assert_allclose(soft.V, hard.V, atol=20 * np.log(4) / 1e4)

    def test_finite_horizon_matches_dense_reference(self, garnet):
        R = garnet.reward(garnet.true_weights)
        H, beta = 8, 1.5
        result = soft_value_iteration(garnet, R, beta=beta, horizon=H)
        P = garnet.dense_transitions()
        V = np.zeros(30)
        for t in reversed(range(H)):
            Q = R[:, None] + garnet.gamma * P @ V
            V = logsumexp(beta * Q, axis=1) / beta
            np.testing.assert_allclose(result.V[t], V, atol=1e-12)
            np.testing.assert_allclose(
                result.policy[t], np.exp(beta * (Q - V[:, None])), atol=1e-12
            )

    def test_batch_equals_loop(self, garnet):
        R = np.random.default_rng(2).normal(size=(5, 30))
        for horizon in (None, 7):
            batch = soft_value_iteration(garnet, R, beta=3.0, horizon=horizon, tol=1e-10)
            for i in range(5):
                single = soft_value_iteration(garnet, R[i], beta=3.0, horizon=horizon, tol=1e-10)
                np.testing.assert_allclose(batch.V[i], single.V, atol=1e-9)
                np.testing.assert_allclose(batch.policy[i], single.policy, atol=1e-9)

    def test_terminal_states(self):
        mdp = rl.envs.lava_world()
        R = mdp.reward(mdp.true_weights)
        result = soft_value_iteration(mdp, R, beta=5.0, tol=1e-10)
        goal = np.flatnonzero(mdp.terminal)
        np.testing.assert_allclose(result.Q[goal], np.broadcast_to(R[goal, None], (1, 5)))
        P = mdp.dense_transitions()
        P[mdp.terminal] = 0
        Q = R[:, None] + mdp.gamma * P @ result.V
        np.testing.assert_allclose(result.V, logsumexp(5.0 * Q, axis=1) / 5.0, atol=1e-9)

    def test_bad_beta(self, grid):
        with pytest.raises(ValueError, match="beta: expected a positive finite"):
            soft_value_iteration(grid, np.zeros(64), beta=0.0)


def test_boltzmann_policy_softens_optimal_q(grid):
    R = grid.reward(grid.true_weights)
    Q = value_iteration(grid, R).Q
    pi = boltzmann_policy(grid, R, beta=4.0)
    np.testing.assert_allclose(pi, np.exp(4 * Q) / np.exp(4 * Q).sum(axis=1, keepdims=True))
    np.testing.assert_allclose(softmax_policy([[1000.0, 0.0]], beta=10.0), [[1.0, 0.0]])


class TestPolicyEvaluation:
    def test_two_state_uniform_policy_closed_form(self):
        gamma = 0.8
        mdp, R = two_state(gamma)
        mean = 0.5 / (1 - gamma)
        V = policy_evaluation(mdp, np.full((2, 2), 0.5), R)
        np.testing.assert_allclose(V, [gamma * mean, 1 + gamma * mean], atol=1e-9)

    @pytest.mark.parametrize("method", ["iterative", "direct"])
    def test_matches_dense_solve(self, garnet, method):
        rng = np.random.default_rng(3)
        policy = rng.dirichlet(np.ones(4), size=30)
        R = rng.normal(size=(30, 4))
        V = policy_evaluation(garnet, policy, R, method=method)
        np.testing.assert_allclose(V, dense_policy_values(garnet, policy, R), atol=1e-8)
        terminal = garnet.replace(terminal=[0, 1, 2])
        V = policy_evaluation(terminal, policy, R, method=method)
        np.testing.assert_allclose(V, dense_policy_values(terminal, policy, R), atol=1e-8)

    def test_batches_of_policies_and_rewards(self, garnet):
        rng = np.random.default_rng(4)
        policies = rng.dirichlet(np.ones(4), size=(6, 30))
        rewards = rng.normal(size=(6, 30))
        both = policy_evaluation(garnet, policies, rewards)
        many_rewards = policy_evaluation(garnet, policies[0], rewards)
        many_policies = policy_evaluation(garnet, policies, rewards[0])
        for i in range(6):
            np.testing.assert_allclose(
                both[i], dense_policy_values(garnet, policies[i], rewards[i]), atol=1e-8
            )
            np.testing.assert_allclose(
                many_rewards[i], dense_policy_values(garnet, policies[0], rewards[i]), atol=1e-8
            )
            np.testing.assert_allclose(
                many_policies[i], dense_policy_values(garnet, policies[i], rewards[0]), atol=1e-8
            )
        with pytest.raises(ValueError, match="batch sizes 6 and 4 differ"):
            policy_evaluation(garnet, policies, rewards[:4])

    def test_long_finite_horizon_approaches_discounted_value(self, garnet):
        policy = np.full((30, 4), 0.25)
        R = garnet.reward(garnet.true_weights)
        finite = policy_evaluation(garnet, policy, R, horizon=400)
        np.testing.assert_allclose(finite[0], policy_evaluation(garnet, policy, R), atol=1e-9)
        assert finite.shape == (400, 30)

    def test_invalid_policy(self, garnet):
        with pytest.raises(
            ValueError, match="policy: each state's action probabilities must sum to 1"
        ):
            policy_evaluation(garnet, np.full((30, 4), 0.3), np.zeros(30))
        with pytest.raises(ValueError, match=r"policy: expected the last two dimensions \(S, A\)"):
            policy_evaluation(garnet, np.full((30, 3), 1 / 3), np.zeros(30))
        with pytest.raises(ValueError, match="method: expected one of"):
            policy_evaluation(garnet, np.full((30, 4), 0.25), np.zeros(30), method="magic")


class TestOccupancy:
    def test_discounted_visitation_sums_to_effective_horizon(self, garnet):
        policy = np.random.default_rng(5).dirichlet(np.ones(4), size=30)
        occ = occupancy(garnet, policy)
        assert occ.state.sum() == pytest.approx(1 / (1 - garnet.gamma), rel=1e-10)
        np.testing.assert_allclose(occ.state_action.sum(axis=1), occ.state)

    def test_finite_horizon_visitation_sums_to_horizon(self):
        mdp = rl.envs.random_mdp(40, 3, 4, branching=4, gamma=1.0, horizon=25, rng=0)
        occ = occupancy(mdp, np.full((40, 3), 1 / 3))
        assert occ.state.sum() == pytest.approx(25.0, rel=1e-12)
        discounted = occupancy(mdp, np.full((40, 3), 1 / 3), discount=0.9)
        assert discounted.state.sum() == pytest.approx((1 - 0.9**25) / (1 - 0.9), rel=1e-12)

    @pytest.mark.parametrize("horizon", [None, 12])
    @pytest.mark.parametrize("method", ["iterative", "direct"])
    def test_value_identity(self, garnet, horizon, method):
        rng = np.random.default_rng(6)
        policy = rng.dirichlet(np.ones(4), size=30)
        R = rng.normal(size=(30, 4))
        occ = occupancy(garnet, policy, horizon=horizon, method=method)
        V = policy_evaluation(garnet, policy, R, horizon=horizon)
        V0 = V[0] if horizon else V
        assert np.sum(occ.state_action * R) == pytest.approx(garnet.initial @ V0, rel=1e-9)

    def test_batch_equals_loop(self, garnet):
        policies = np.random.default_rng(7).dirichlet(np.ones(4), size=(4, 30))
        for horizon in (None, 9):
            # with a horizon, a batch of stationary policies is (n, 1, S, A)
            given = policies if horizon is None else policies[:, None]
            batch = occupancy(garnet, given, horizon=horizon)
            for i in range(4):
                np.testing.assert_allclose(
                    batch.state_action[i],
                    occupancy(garnet, policies[i], horizon=horizon).state_action,
                    atol=1e-10,
                )

    def test_time_indexed_policy_matches_dense_forward_pass(self, garnet):
        H = 10
        soft = soft_value_iteration(garnet, garnet.reward(garnet.true_weights), horizon=H)
        occ = occupancy(garnet, soft.policy, horizon=H, discount=1.0)
        assert occ.state.sum() == pytest.approx(10.0)
        P = garnet.dense_transitions()
        D, total = garnet.initial.copy(), np.zeros((30, 4))
        for t in range(H):
            joint = D[:, None] * soft.policy[t]
            total += joint
            D = np.einsum("sa,sap->p", joint, P)
        np.testing.assert_allclose(occ.state_action, total, atol=1e-12)

    def test_terminal_mass_stops(self):
        mdp = rl.envs.lava_world()
        R = mdp.reward(mdp.true_weights)
        policy = value_iteration(mdp, R).policy
        occ = occupancy(mdp, policy)
        goal = np.flatnonzero(mdp.terminal)[0]
        # deterministic path of 8 moves to the goal: visited once, at step 8 or later
        assert 0 < occ.state[goal] <= mdp.gamma**8 + 1e-12
        assert occ.state.sum() < 1 / (1 - mdp.gamma)

    def test_matches_monte_carlo(self, grid):
        policy = boltzmann_policy(grid, grid.reward(grid.true_weights), beta=3.0)
        H = 15
        demos = rl.data.rollouts(grid, policy, 4000, H, rng=0)
        state, _ = rl.data.empirical_occupancy(grid, demos, discount=1.0)
        occ = occupancy(grid, policy, horizon=H, discount=1.0)
        np.testing.assert_allclose(state, occ.state, atol=0.08)
        mu = rl.planning.feature_expectations(grid, policy, horizon=H, discount=grid.gamma)
        np.testing.assert_allclose(rl.data.feature_counts(grid, demos), mu, atol=0.05)
        np.testing.assert_allclose(mu, occupancy(grid, policy, horizon=H).state @ grid.features)


class TestNearlyStochasticInput:
    """Inputs within tolerance of stochastic must not spoil the span-based stopping."""

    def test_rows_within_tolerance_are_rescaled(self):
        P = np.full((2, 2, 2), 0.5) * (1 - 9e-9)
        mdp = TabularMDP(P, np.eye(2), gamma=0.99, initial=0)
        np.testing.assert_allclose(mdp.transitions.sum(axis=1), 1.0, rtol=0, atol=1e-15)
        R = np.full(2, 100.0)
        fast = value_iteration(mdp, R)
        np.testing.assert_allclose(fast.V, 100 / (1 - 0.99), rtol=1e-12)
        soft = soft_value_iteration(mdp, R)
        classic = soft_value_iteration(mdp, R, extrapolate=False)
        np.testing.assert_allclose(soft.V, classic.V, atol=1e-8 / (1 - 0.99))

    def test_policies_within_tolerance_are_rescaled(self, garnet):
        rng = np.random.default_rng(8)
        policy = rng.dirichlet(np.ones(4), size=30) * (1 + 9e-8)  # within the 1e-7 tolerance
        R = rng.normal(size=30)
        mdp = garnet.replace(gamma=0.99)
        iterative = policy_evaluation(mdp, policy, R)
        direct = policy_evaluation(mdp, policy, R, method="direct")
        np.testing.assert_allclose(iterative, direct, atol=1e-10 / (1 - 0.99))

    def test_inputs_are_not_modified(self, garnet):
        import scipy.sparse as sp

        rng = np.random.default_rng(9)
        R = rng.normal(size=(3, 30))
        V0 = np.ascontiguousarray(rng.normal(size=(30, 3))).T  # a transposed view
        before = V0.copy()
        value_iteration(garnet, R, V0=V0)
        np.testing.assert_array_equal(V0, before)
        matrix = sp.csr_array(garnet.transitions * (1 - 5e-9))
        data = matrix.data.copy()
        TabularMDP(matrix, garnet.features, gamma=0.9, initial=garnet.initial)
        np.testing.assert_array_equal(matrix.data, data)


def test_iteration_arguments_are_checked(grid, garnet):
    R = grid.reward(grid.true_weights)
    with pytest.raises(ValueError, match="max_iter: expected a positive integer"):
        value_iteration(grid, R, max_iter=0)
    with pytest.raises(ValueError, match="max_iter: expected a positive integer"):
        soft_value_iteration(grid, R, max_iter=0)
    with pytest.raises(ValueError, match="tol: expected a positive tolerance"):
        occupancy(grid, np.full((64, 5), 0.2), tol=-1)
    mdp = garnet.replace(gamma=1.0, horizon=5)
    with pytest.raises(ValueError, match=r"pass a batch of stationary policies as \(n, 1, S, A\)"):
        rl.metrics.fraction_wrong_actions(
            mdp, np.full((3, 30, 4), 0.25), mdp.reward(mdp.true_weights)
        )
    batch = rl.metrics.fraction_wrong_actions(
        mdp, np.full((3, 1, 30, 4), 0.25), mdp.reward(mdp.true_weights)
    )
    assert batch.shape == (3,)


def test_occupancy_from_a_given_start_measure(garnet):
    policy = np.random.default_rng(10).dirichlet(np.ones(4), size=30)
    start = np.random.default_rng(11).dirichlet(np.ones(30))
    given = occupancy(garnet, policy, initial=start)
    replaced = occupancy(garnet.replace(initial=start), policy)
    np.testing.assert_allclose(given.state_action, replaced.state_action, atol=1e-12)
    # mass entering at step 2 of a 9-step horizon is the 7-step occupancy, discounted twice
    H, injected = 9, np.zeros((9, 30))
    injected[2] = start
    later = occupancy(garnet, policy, horizon=H, initial=injected)
    shorter = occupancy(garnet.replace(initial=start), policy, horizon=H - 2)
    np.testing.assert_allclose(later.state, garnet.gamma**2 * shorter.state, atol=1e-12)
    with pytest.raises(ValueError, match=r"initial: expected shape \(30,\)"):
        occupancy(garnet, policy, initial=np.ones((3, 30)))

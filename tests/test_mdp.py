import re

import numpy as np
import pytest
import scipy.sparse as sp

import rewardlearn as rl
from rewardlearn.envs import TabularMDP


def two_state_dense():
    P = np.zeros((2, 2, 2))
    P[:, 0, :] = np.eye(2)  # stay
    P[:, 1, :] = np.eye(2)[::-1]  # switch
    return P


def test_dense_and_sparse_transitions_agree():
    P = two_state_dense()
    a = TabularMDP(P, np.eye(2), gamma=0.9, initial=[1.0, 0.0])
    b = TabularMDP(sp.csr_array(P.reshape(4, 2)), np.eye(2), gamma=0.9, initial=0)
    assert isinstance(a.transitions, sp.csr_array)
    assert (a.transitions != b.transitions).nnz == 0
    assert (a.n_states, a.n_actions, a.n_features) == (2, 2, 2)
    np.testing.assert_array_equal(a.dense_transitions(), P)
    np.testing.assert_array_equal(a.initial, b.initial)


def test_reward_from_weights_shapes():
    mdp = rl.envs.feature_gridworld(4, 3, rng=0)
    w = np.array([1.0, -2.0, 0.5])
    np.testing.assert_allclose(mdp.reward(w), mdp.features @ w)
    W = np.stack([w, 2 * w])
    assert mdp.reward(W).shape == (2, 16)
    np.testing.assert_allclose(mdp.reward(W)[1], 2 * mdp.features @ w)
    sa = TabularMDP(two_state_dense(), np.arange(12.0).reshape(2, 2, 3), gamma=0.5, initial=0)
    assert sa.state_action_features
    assert sa.reward(np.ones(3)).shape == (2, 2)
    assert sa.reward(np.ones((4, 3))).shape == (4, 2, 2)
    with pytest.raises(ValueError, match=r"weights: expected last dimension 3"):
        mdp.reward(np.ones(4))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda P, k: P.__setitem__((0, 0, 1), 0.5), "row P(. | s, a) must sum to 1"),
        (
            lambda P, k: (P.__setitem__((1, 1, 0), -0.5), P.__setitem__((1, 1, 1), 1.5)),
            "non-negative",
        ),
        (lambda P, k: P.__setitem__((0, 1, 0), np.nan), "finite"),
        (lambda P, k: k.__setitem__("features", np.ones((3, 2))), "features: expected 2 rows"),
        (lambda P, k: k.__setitem__("gamma", 1.0), "gamma: expected a value in [0, 1)"),
        (lambda P, k: k.__setitem__("gamma", -0.1), "gamma: expected a value in [0, 1)"),
        (lambda P, k: k.__setitem__("initial", [0.5, 0.4]), "initial: probabilities must sum to 1"),
        (lambda P, k: k.__setitem__("initial", [1.5, -0.5]), "initial: probabilities must be non"),
        (
            lambda P, k: k.__setitem__("initial", [1.0, 0.0, 0.0]),
            "initial: expected a distribution",
        ),
        (lambda P, k: k.__setitem__("features", [[1.0, np.inf], [0, 1]]), "features: entries must"),
        (lambda P, k: k.__setitem__("terminal", [5]), "terminal: state indices must lie"),
        (lambda P, k: k.__setitem__("horizon", 0), "horizon: expected a positive integer"),
        (lambda P, k: k.__setitem__("true_weights", [1.0]), "true_weights: expected 2 weights"),
    ],
)
def test_validation_errors_name_the_argument(change, message):
    P = two_state_dense()
    kwargs = {"features": np.eye(2), "gamma": 0.9, "initial": [1.0, 0.0]}
    change(P, kwargs)
    features = kwargs.pop("features")
    with pytest.raises(ValueError, match=re.escape(message)):
        TabularMDP(P, features, **kwargs)


def test_row_sum_tolerance_is_1e_8():
    P = two_state_dense()
    P[0, 0, 0] += 5e-9
    TabularMDP(P, np.eye(2), gamma=0.9, initial=0)  # within tolerance
    P[0, 0, 0] += 1e-8
    with pytest.raises(ValueError, match="state 0, action 0 sums to"):
        TabularMDP(P, np.eye(2), gamma=0.9, initial=0)


def test_sparse_negative_probability_is_rejected():
    P = np.array([[1.5, -0.5], [0.0, 1.0]])
    with pytest.raises(ValueError, match="state 0, action 0 has a negative entry"):
        TabularMDP(sp.csr_array(P), np.eye(2), gamma=0.9, initial=0)


def test_bad_transition_shapes():
    with pytest.raises(ValueError, match=r"transitions: a dense transition array must have shape"):
        TabularMDP(np.ones((2, 2, 3)) / 3, np.eye(2), gamma=0.9, initial=0)
    with pytest.raises(ValueError, match=r"transitions: a sparse transition matrix must have"):
        TabularMDP(sp.csr_array(np.ones((5, 2)) / 2), np.eye(2), gamma=0.9, initial=0)
    with pytest.raises(ValueError, match=r"transitions: expected an array with 3 dimensions"):
        TabularMDP(np.ones((2, 2)), np.eye(2), gamma=0.9, initial=0)


def test_gamma_one_is_allowed_with_a_horizon():
    mdp = TabularMDP(two_state_dense(), np.eye(2), gamma=1.0, initial=0, horizon=5)
    assert mdp.gamma == 1.0 and mdp.horizon == 5
    with pytest.raises(ValueError, match=r"gamma: expected a value in \[0, 1\] for a finite"):
        TabularMDP(two_state_dense(), np.eye(2), gamma=1.5, initial=0, horizon=5)


def test_replace_keeps_everything_else():
    mdp = rl.envs.feature_gridworld(4, 3, rng=0, terminals=[(0, 0)])
    other = mdp.replace(gamma=0.5)
    assert other.gamma == 0.5 and mdp.gamma == 0.95
    np.testing.assert_array_equal(other.terminal, mdp.terminal)
    np.testing.assert_array_equal(other.true_weights, mdp.true_weights)
    with pytest.raises(TypeError, match="unknown argument"):
        mdp.replace(colour=3)


def test_terminal_rows_are_cut_from_the_backup_matrix():
    mdp = rl.envs.feature_gridworld(3, 2, rng=0, terminals=[4])
    M = mdp.backup_matrix.toarray().reshape(mdp.n_actions, mdp.n_states, mdp.n_states)
    assert np.all(M[:, 4, :] == 0)
    np.testing.assert_allclose(M[:, ~mdp.terminal, :].sum(axis=-1), 1.0)
    np.testing.assert_array_equal(
        M.transpose(1, 0, 2)[~mdp.terminal], mdp.dense_transitions()[~mdp.terminal]
    )


class TestGridworld:
    def test_deterministic_moves_and_walls(self):
        P = rl.envs.grid_transitions(3, 4).toarray().reshape(12, 5, 12)
        # from the centre-ish cell (1, 1) = state 5
        assert P[5, 0, 1] == 1 and P[5, 1, 9] == 1 and P[5, 2, 4] == 1 and P[5, 3, 6] == 1
        assert P[5, 4, 5] == 1
        # the top-left corner bumps into walls going up or left
        assert P[0, 0, 0] == 1 and P[0, 2, 0] == 1

    def test_slip_spreads_probability(self):
        P = rl.envs.grid_transitions(3, 3, slip=0.5).toarray().reshape(9, 5, 9)
        np.testing.assert_allclose(P.sum(axis=-1), 1.0)
        # from the centre, "up" succeeds with 1 - slip + slip / 5
        assert P[4, 0, 1] == pytest.approx(0.5 + 0.1)
        assert P[4, 0, 7] == pytest.approx(0.1)
        with pytest.raises(ValueError, match="slip: expected a probability"):
            rl.envs.grid_transitions(3, 3, slip=1.5)

    def test_feature_gridworld_is_reproducible_and_one_hot(self):
        a = rl.envs.feature_gridworld(5, 4, rng=11)
        b = rl.envs.feature_gridworld(5, 4, rng=11)
        np.testing.assert_array_equal(a.features, b.features)
        np.testing.assert_array_equal(a.true_weights, b.true_weights)
        np.testing.assert_array_equal(a.features.sum(axis=1), 1.0)
        assert np.linalg.norm(a.true_weights) == pytest.approx(1.0)
        assert a.grid_shape == (5, 5)
        c = rl.envs.feature_gridworld((3, 7), 4, terminals=[(0, 6), 3], rng=0)
        assert c.n_states == 21 and c.terminal[[6, 3]].all() and c.terminal.sum() == 2
        assert c.initial[6] == 0 and c.initial.sum() == pytest.approx(1.0)

    def test_lava_world(self):
        mdp = rl.envs.lava_world()
        assert mdp.grid_shape == (6, 8)
        goal = np.flatnonzero(mdp.features[:, 2])
        assert mdp.terminal[goal].all() and mdp.terminal.sum() == 1
        assert mdp.initial[3 * 8] == 1.0
        # the optimal path reaches the goal without stepping on lava
        R = mdp.reward(mdp.true_weights)
        policy = rl.planning.value_iteration(mdp, R).policy
        demo = rl.data.rollouts(mdp, policy, 1, 40, rng=0)[0]
        assert demo.terminated and demo.states[-1] == goal[0]
        assert not mdp.features[demo.states, 1].any()


def test_random_mdp_has_distinct_successors():
    mdp = rl.envs.random_mdp(50, 3, 4, branching=6, rng=0)
    counts = np.diff(mdp.transitions.indptr)
    np.testing.assert_array_equal(counts, 6)
    np.testing.assert_allclose(mdp.transitions.sum(axis=1), 1.0)
    assert np.linalg.norm(mdp.true_weights) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="branching: expected at most n_states"):
        rl.envs.random_mdp(5, 2, 2, branching=6)


class TestRegistry:
    def test_make_builds_the_named_world(self):
        mdp = rl.envs.make("FeatureGrid-8x8-v0")
        assert (mdp.n_states, mdp.n_actions, mdp.n_features) == (64, 5, 8)
        again = rl.envs.make("FeatureGrid-8x8-v0")
        np.testing.assert_array_equal(mdp.features, again.features)
        other = rl.envs.make("FeatureGrid-8x8-v0", rng=5)
        assert not np.array_equal(mdp.features, other.features)
        assert rl.envs.make("RandomMDP-1000x10-v0").horizon == 50

    def test_unknown_name_suggests_close_matches(self):
        with pytest.raises(
            ValueError, match=r"unknown environment 'FeatureGrid-8x8-v1'.*'FeatureGrid-8x8-v0'"
        ):
            rl.envs.make("FeatureGrid-8x8-v1")
        with pytest.raises(ValueError, match="unknown environment 'Nothing-v0'"):
            rl.envs.make("Nothing-v0")

    def test_published_names_cannot_be_replaced(self):
        with pytest.raises(ValueError, match="already registered"):
            rl.envs.register("FeatureGrid-8x8-v0", rl.envs.feature_gridworld)
        with pytest.raises(ValueError, match="versioned name"):
            rl.envs.register("NoVersion", rl.envs.feature_gridworld)
        assert [s.id for s in rl.envs.registered()] == sorted(s.id for s in rl.envs.registered())


class TestCheckMdp:
    def test_clean_worlds_have_nothing_to_report(self):
        assert rl.envs.check_mdp(rl.envs.lava_world()) == []
        assert rl.envs.check_mdp(rl.envs.make("FeatureGrid-8x8-v0")) == []

    def test_unreachable_states_and_constant_features(self):
        P = np.zeros((3, 1, 3))
        P[0, 0, 1] = P[1, 0, 0] = P[2, 0, 2] = 1.0  # 0 <-> 1, and 2 on its own
        features = np.array([[1.0, 0.0], [0.0, 0.0], [1.0, 0.0]])
        notes = rl.envs.check_mdp(TabularMDP(P, features, gamma=0.9, initial=0))
        assert notes[0] == "1 state(s) cannot be reached from the start: 2"
        assert "feature(s) [1] never vary" in notes[1]
        # a terminal state is reached but leads nowhere
        P[1, 0] = [0.0, 0.0, 1.0]
        assert rl.envs.check_mdp(TabularMDP(P, features, gamma=0.9, initial=0, terminal=[1]))[
            0
        ] == ("1 state(s) cannot be reached from the start: 2")

    def test_arrays_changed_after_construction_are_caught(self):
        mdp = rl.envs.feature_gridworld(3, 2, rng=0)
        mdp.transitions.data[0] = 0.5
        with pytest.raises(ValueError, match=r"transitions: state 0, action \d sums to 0\.5"):
            rl.envs.check_mdp(mdp)
        mdp = rl.envs.feature_gridworld(3, 2, rng=0)
        mdp.initial[0] = 2.0
        with pytest.raises(ValueError, match="initial: probabilities must sum to 1"):
            rl.envs.check_mdp(mdp)

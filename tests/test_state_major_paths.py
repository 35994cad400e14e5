"""The fast paths of the planners against the general ones they replace.

A single policy over a horizon is pushed forward in its own ``(S, A)`` layout, and policy
iteration solves the dense systems of several policies in stacks: both must agree with the
general code (the batched, action-major forward pass; one solve per policy).
"""

import numpy as np
import pytest
import scipy.sparse as sp

import rewardlearn as rl
from rewardlearn.planning.occupancy import signed_occupancy
from rewardlearn.planning.policy_iteration import STACKED_SYSTEM_ENTRIES, PolicyIteration

H = 9


def worlds():
    garnet = rl.envs.random_mdp(40, 4, 3, branching=4, gamma=0.9, horizon=H, rng=5)
    yield "garnet", garnet
    yield "garnet with terminal states", garnet.replace(terminal=[0, 7, 21])
    yield "slippery grid", rl.envs.feature_gridworld(5, 3, slip=0.2, gamma=0.9, rng=2)


def policy(mdp, steps, rng):
    p = np.random.default_rng(rng).random((*steps, mdp.n_states, mdp.n_actions)) ** 3
    return p / p.sum(axis=-1, keepdims=True)


@pytest.mark.parametrize("name, mdp", list(worlds()))
def test_state_major_forward_matrix_gives_the_same_sums(name, mdp):
    S, A = mdp.n_states, mdp.n_actions
    mass = np.random.default_rng(0).random((S, A))
    by_state = mdp.state_major_forward_matrix @ mass.ravel()
    by_action = mdp.forward_matrix @ mass.T.ravel()
    assert np.array_equal(by_state, by_action)  # the same entries, summed in the same order
    if mdp.terminal.any():  # nothing moves on from a terminal state
        assert np.all(mdp.state_major_forward_matrix[:, mdp.terminal.repeat(A)].toarray() == 0)


@pytest.mark.parametrize("name, mdp", list(worlds()))
@pytest.mark.parametrize("steps", [(), (1,), (H,)], ids=["stationary", "one step", "per step"])
@pytest.mark.parametrize(
    "options",
    [{}, {"discount": 0.7}, {"initial": "entering"}, {"initial": "signed"}],
    ids=["plain", "discounted", "mass entering", "signed start"],
)
def test_one_policy_occupancy_matches_the_batched_pass(name, mdp, steps, options):
    pi = policy(mdp, steps, 1)
    rng = np.random.default_rng(3)
    kind = options.get("initial")
    if kind == "entering":
        options = {"initial": rng.random((H, mdp.n_states)) / H}
    elif kind == "signed":
        options = {"initial": rng.normal(size=(H, mdp.n_states))}
    fast = signed_occupancy(mdp, pi, horizon=H, **options)
    batched = signed_occupancy(mdp, pi[None] if steps else pi[None, None], horizon=H, **options)
    np.testing.assert_allclose(fast.state_action, batched.state_action[0], rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(fast.state, batched.state[0], rtol=1e-13, atol=1e-15)
    if kind is None:  # a distribution pushed forward: weights discount**t, less what ends
        steps_worth = sum(options.get("discount", mdp.gamma) ** t for t in range(H))
        assert np.all(fast.state_action >= 0)
        if mdp.terminal.any():
            assert fast.state.sum() < steps_worth
        else:
            assert fast.state.sum() == pytest.approx(steps_worth, rel=1e-12)


def test_one_policy_occupancy_refuses_what_the_general_path_refuses():
    mdp = rl.envs.random_mdp(10, 3, 2, branching=3, gamma=0.9, horizon=4, rng=0)
    good = policy(mdp, (4,), 0)
    negative = good.copy()
    negative[1, 2] = [-0.5, 1.0, 0.5]
    with pytest.raises(ValueError, match="policy: action probabilities must be non-negative"):
        rl.planning.occupancy(mdp, negative)
    unnormalised = good.copy()
    unnormalised[2, 3] *= 1.1
    with pytest.raises(ValueError, match=r"policy: .* sum to 1, found 1\.1 at index \(2, 3\)"):
        rl.planning.occupancy(mdp, unnormalised)
    with pytest.raises(ValueError, match="policy: a time-indexed policy needs 4 steps"):
        rl.planning.occupancy(mdp, good[:3])
    with pytest.raises(ValueError, match="policy: expected the last two dimensions"):
        rl.planning.occupancy(mdp, good[..., :2])


def test_stacked_dense_solves_equal_one_solve_per_policy():
    mdp = rl.envs.feature_gridworld(5, 4, slip=0.1, gamma=0.95, rng=3)
    S, A = mdp.n_states, mdp.n_actions
    assert STACKED_SYSTEM_ENTRIES // (S * S) > 1  # several systems per stack on this grid
    n = 13  # not a multiple of the stack size
    rewards = mdp.reward(np.random.default_rng(1).normal(size=(n, 4)))  # (n, S)
    R = rewards.T[None]  # (1, S, n)
    policies = np.random.default_rng(2).integers(A, size=(n, S))
    planner = PolicyIteration(mdp)
    stacked = planner._evaluate(R, policies)
    alone = np.stack(
        [planner._evaluate(R[..., j : j + 1], policies[j : j + 1])[:, 0] for j in range(n)], 1
    )
    assert np.array_equal(stacked, alone)
    # and each is the exact value of its policy
    P = mdp.transitions.toarray().reshape(S, A, S)
    for j in (0, 6, 12):
        P_pi = P[np.arange(S), policies[j]]
        exact = np.linalg.solve(np.eye(S) - mdp.gamma * P_pi, rewards[j])
        np.testing.assert_allclose(stacked[:, j], exact, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("gamma", [1.0, 0.9])
def test_discounted_backup_matrix_is_kept_and_exact(gamma):
    garnet = rl.envs.random_mdp(30, 3, 2, branching=4, gamma=gamma, horizon=5, rng=4)
    matrix = garnet.discounted_backup_matrix
    assert matrix is garnet.discounted_backup_matrix  # scaled once, not at every plan
    assert (matrix is garnet.backup_matrix) == (gamma == 1.0)
    assert np.array_equal(matrix.toarray(), garnet.backup_matrix.toarray() * gamma)
    # 32-bit indices give the same products as the transitions' own 64-bit ones
    assert garnet.transitions.indices.dtype == np.int64
    assert matrix.indices.dtype == garnet.forward_matrix.indices.dtype == np.int32
    V = np.random.default_rng(0).normal(size=(30, 4))
    wide = sp.csr_array(
        (matrix.data, matrix.indices.astype(np.int64), matrix.indptr.astype(np.int64)),
        shape=matrix.shape,
    )
    assert np.array_equal(matrix @ V, wide @ V)


def test_kept_matrices_are_independent_of_each_other():
    garnet = rl.envs.random_mdp(40, 4, 3, branching=4, gamma=0.9, horizon=H, rng=5)
    pi = np.full((H, 40, 4), 0.25)
    before = signed_occupancy(garnet, pi[None]).state
    garnet.state_major_forward_matrix.max()  # scipy sorts this matrix's indices in place
    assert np.array_equal(signed_occupancy(garnet, pi[None]).state, before)


def test_discounted_backup_matrix_follows_a_changed_discount():
    grid = rl.envs.feature_gridworld(4, 3, gamma=0.9, rng=0)
    reward = grid.reward(grid.true_weights)
    rl.planning.value_iteration(grid, reward)  # keeps the matrix for gamma 0.9
    grid.gamma = 0.5
    fresh = rl.envs.feature_gridworld(4, 3, gamma=0.5, rng=0)
    assert np.array_equal(
        rl.planning.value_iteration(grid, reward).V, rl.planning.value_iteration(fresh, reward).V
    )


def test_one_policy_errors_name_the_index_as_given():
    mdp = rl.envs.random_mdp(10, 3, 2, branching=3, gamma=0.9, horizon=4, rng=0)
    stationary = np.full((10, 3), 1 / 3)
    stationary[3] *= 1.01
    with pytest.raises(ValueError, match=r"found 1\.01 at index \(3,\)"):
        rl.planning.occupancy(mdp, stationary)

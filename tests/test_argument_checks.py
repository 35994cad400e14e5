"""Malformed arguments fail with a ValueError or TypeError that names the argument."""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.sparse as sp

import rewardlearn as rl
from rewardlearn import algorithms, metrics, planning
from rewardlearn._validation import as_float_array
from rewardlearn.data import Trajectory
from rewardlearn.envs import feature_gridworld, gridworld_from_layout
from rewardlearn.envs.mdp import check_tabular_mdp

BAD = (ValueError, TypeError)


@pytest.fixture(scope="module")
def grid():
    return feature_gridworld(3, 2, gamma=0.9, rng=0)


@pytest.fixture(scope="module")
def demos(grid):
    policy = planning.value_iteration(grid, grid.reward(grid.true_weights)).policy
    return rl.data.rollouts(grid, policy, 4, 5, rng=0)


def uniform(mdp):
    return np.full((mdp.n_states, mdp.n_actions), 1.0 / mdp.n_actions)


# ---------------------------------------------------------------------- trajectories
class TestTrajectories:
    def test_float_actions_are_refused_not_truncated(self, grid):
        traj = Trajectory([0, 1], [0.5, 3.7])
        with pytest.raises(BAD, match="actions"):
            rl.data.feature_counts(grid, [traj])
        with pytest.raises(BAD, match="actions"):
            algorithms.BehavioralCloning().fit(grid, [traj])
        with pytest.raises(BAD, match="actions"):
            algorithms.MaxEntIRL().fit(grid, [traj])
        with pytest.raises(BAD, match="actions"):
            algorithms.LPIRL().fit(grid, [traj])
        with pytest.raises(BAD, match="actions"):
            rl.feedback.Demonstration(grid, [traj])

    @pytest.mark.parametrize("flag", ["false", 0, 1, None, np.array([True])])
    def test_terminated_must_be_a_bool(self, flag):
        with pytest.raises(BAD, match="terminated"):
            Trajectory([0], [0], terminated=flag)

    def test_numpy_bools_are_bools(self):
        assert Trajectory([0], [0], terminated=np.bool_(True)).terminated is True

    @pytest.mark.parametrize("states", [["a", "b"], [1 + 1j, 2], [np.nan, 0.0]])
    def test_states_must_be_real_numbers(self, states):
        with pytest.raises(BAD, match="states"):
            Trajectory(states, [0, 0])

    def test_negative_indices_do_not_wrap(self, grid):
        with pytest.raises(BAD, match="trajectories"):
            rl.data.feature_counts(grid, [Trajectory([0, -1], [0, 0])])

    def test_trajectories_must_be_a_sequence(self, grid, demos):
        with pytest.raises(TypeError, match="trajectories"):
            rl.data.feature_counts(grid, None)
        with pytest.raises(TypeError, match="trajectories"):
            rl.data.feature_counts(grid, demos[0])

    @pytest.mark.parametrize("discount", [np.nan, 5.0, -0.1, "0.5", np.inf])
    def test_discount_in_unit_interval(self, grid, demos, discount):
        with pytest.raises(BAD, match="discount"):
            rl.data.feature_counts(grid, demos, discount=discount)
        with pytest.raises(BAD, match="discount"):
            planning.occupancy(grid, uniform(grid), discount=discount)

    def test_sample_next_states_checks_indices(self, grid):
        with pytest.raises(BAD, match="states"):
            rl.data.sample_next_states(grid, np.array([0.5]), np.array([0]), 0)
        with pytest.raises(BAD, match="actions"):
            rl.data.sample_next_states(grid, np.array([0]), np.array([-1]), 0)


class TestFiles:
    def test_deep_nesting_names_the_path(self, tmp_path):
        path = tmp_path / "deep.json"
        path.write_text("[" * 100_000 + "]" * 100_000)
        with pytest.raises(ValueError, match=r"deep\.json"):
            rl.data.load_trajectories(path)

    def test_bad_encoding_names_the_path(self, tmp_path):
        path = tmp_path / "binary.json"
        path.write_bytes(b"\xff\xfe\x00")
        with pytest.raises(ValueError, match=r"binary\.json"):
            rl.data.load_trajectories(path)

    def _write(self, path, record, version=1):
        document = {"format": "rewardlearn.trajectories", "version": version,
                    "trajectories": [record]}  # fmt: skip
        path.write_text(json.dumps(document))

    def test_terminated_string_is_refused(self, tmp_path):
        path = tmp_path / "t.json"
        self._write(path, {"states": [0], "actions": [0], "terminated": "false"})
        with pytest.raises(ValueError, match="terminated"):
            rl.data.load_trajectories(path)

    def test_float_actions_are_refused(self, tmp_path, grid):
        path = tmp_path / "t.json"
        self._write(path, {"states": [0, 1], "actions": [0.5, 3.7]})
        with pytest.raises(ValueError, match="actions"):
            rl.data.load_trajectories(path, grid)

    def test_boolean_version_is_refused(self, tmp_path):
        path = tmp_path / "t.json"
        self._write(path, {"states": [0], "actions": [0]}, version=True)
        with pytest.raises(ValueError, match="version"):
            rl.data.load_trajectories(path)

    def test_metadata_must_be_json(self, tmp_path, demos):
        with pytest.raises(TypeError, match="metadata"):
            rl.data.save_trajectories(tmp_path / "m.json", demos, metadata={"x": object()})
        with pytest.raises(TypeError, match="path"):
            rl.data.load_trajectories(None)


# ---------------------------------------------------------------------- environments
class TestEnvironments:
    def test_float_terminal_cells_are_refused(self):
        with pytest.raises(BAD, match="terminals"):
            feature_gridworld(3, 3, terminals=[(0.5, 0.5)])
        with pytest.raises(BAD, match="terminals"):
            feature_gridworld(3, 3, terminals=[1.0])

    @pytest.mark.parametrize("index", [-1, 0.0, 1.5, True, "0"])
    def test_legend_indices(self, index):
        with pytest.raises(BAD, match="legend"):
            gridworld_from_layout(["..", ".."], {".": index}, [1.0])

    def test_all_terminal_layout_names_the_layout(self):
        with pytest.raises(ValueError, match="layout: every cell is terminal"):
            gridworld_from_layout(["GG"], {"G": 0}, [1.0], terminal_symbols="G")

    def test_layout_must_be_rows(self):
        with pytest.raises(TypeError, match="layout"):
            gridworld_from_layout("...", {".": 0}, [1.0])

    @pytest.mark.parametrize("shape", [(-2, -2), (2.5, 2), (6,), "ab"])
    def test_grid_shape(self, grid, shape):
        with pytest.raises(BAD, match="grid_shape"):
            grid.replace(grid_shape=shape)

    def test_complex_transitions_are_refused(self, grid):
        dense = grid.dense_transitions().astype(complex)
        with pytest.raises(TypeError, match="transitions"):
            grid.replace(transitions=dense)
        with pytest.raises(TypeError, match="transitions"):
            grid.replace(transitions=sp.csr_array(grid.transitions.astype(complex)))

    @pytest.mark.parametrize("slip", [np.nan, "0.1", -0.1, 2])
    def test_slip(self, slip):
        with pytest.raises(BAD, match="slip"):
            rl.envs.grid_transitions(2, 2, slip)

    def test_registry_names(self):
        with pytest.raises(BAD, match="id"):
            rl.envs.make(["FeatureGrid-5x5-v0"])
        with pytest.raises(BAD, match="id"):
            rl.envs.register(5, feature_gridworld)


class TestArrays:
    @pytest.mark.parametrize("value", [[1 + 2j], np.array([1 + 0j]), ["1", "2"], "1.5", [None]])
    def test_only_real_numbers(self, value):
        with pytest.raises(TypeError, match="values"):
            as_float_array(value, "values")

    def test_mdp_check(self, grid):
        assert check_tabular_mdp(grid) is grid
        with pytest.raises(TypeError, match="mdp: expected a TabularMDP, got NoneType"):
            check_tabular_mdp(None)


# ---------------------------------------------------------------------- planning
NOT_AN_MDP = [None, "x", np.zeros((3, 3))]


class TestPlanning:
    @pytest.mark.parametrize("tie_tol", [-1e-12, np.nan, np.inf, "0"])
    def test_tie_tol(self, grid, tie_tol):
        R = grid.reward(grid.true_weights)
        with pytest.raises(BAD, match="tie_tol"):
            planning.value_iteration(grid, R, tie_tol=tie_tol)
        with pytest.raises(BAD, match="tie_tol"):
            planning.greedy_policy(np.zeros((2, 3)), tie_tol=tie_tol)
        with pytest.raises(BAD, match="tie_tol"):
            metrics.optimal_actions(grid, R, tie_tol=tie_tol)

    @pytest.mark.parametrize("tol", [np.inf, np.nan, 0.0, -1.0, "1e-3", None])
    def test_tol(self, grid, tol):
        R = grid.reward(grid.true_weights)
        for planner in (planning.value_iteration, planning.soft_value_iteration):
            with pytest.raises(BAD, match="tol"):
                planner(grid, R, tol=tol)
        with pytest.raises(BAD, match="tol"):
            planning.policy_evaluation(grid, uniform(grid), R, tol=tol)
        with pytest.raises(BAD, match="tol"):
            planning.occupancy(grid, uniform(grid), tol=tol)

    @pytest.mark.parametrize("max_iter", [0, -1, 2.5, True])
    def test_max_iter(self, grid, max_iter):
        R = grid.reward(grid.true_weights)
        for planner in (planning.value_iteration, planning.soft_value_iteration):
            with pytest.raises(BAD, match="max_iter"):
                planner(grid, R, max_iter=max_iter)

    @pytest.mark.parametrize("beta", [0.0, -1.0, np.inf, np.nan, "1"])
    def test_beta(self, grid, beta):
        R = grid.reward(grid.true_weights)
        with pytest.raises(BAD, match="beta"):
            planning.soft_value_iteration(grid, R, beta=beta)
        with pytest.raises(BAD, match="beta"):
            planning.boltzmann_policy(grid, R, beta=beta)
        with pytest.raises(BAD, match="beta"):
            planning.softmax_policy(np.zeros((2, 3)), beta)

    @pytest.mark.parametrize("horizon", [0, -3, 2.0, True, "5"])
    def test_horizon(self, grid, horizon):
        R = grid.reward(grid.true_weights)
        with pytest.raises(BAD, match="horizon"):
            planning.value_iteration(grid, R, horizon=horizon)
        with pytest.raises(BAD, match="horizon"):
            rl.data.rollouts(grid, uniform(grid), 2, horizon)

    def test_flags_and_methods(self, grid):
        R = grid.reward(grid.true_weights)
        with pytest.raises(BAD, match="extrapolate"):
            planning.value_iteration(grid, R, extrapolate="no")
        with pytest.raises(BAD, match="method"):
            planning.policy_evaluation(grid, uniform(grid), R, horizon=3, method="lu")
        with pytest.raises(BAD, match="axis"):
            planning.greedy_policy(np.zeros((2, 3)), axis=2)

    def test_overflowing_rewards_are_refused(self, grid):
        huge = np.full(grid.n_states, 1e307)
        with pytest.raises(ValueError, match="reward"):
            planning.value_iteration(grid, huge)
        with pytest.raises(ValueError, match="reward"):
            planning.policy_evaluation(grid, uniform(grid), huge)
        with pytest.raises(ValueError, match="beta"):
            planning.soft_value_iteration(grid, np.ones(grid.n_states), beta=1e300)

    @pytest.mark.parametrize("mdp", NOT_AN_MDP)
    def test_not_an_mdp(self, mdp, grid):
        R = np.zeros(grid.n_states)
        calls = [
            lambda: planning.value_iteration(mdp, R),
            lambda: planning.soft_value_iteration(mdp, R),
            lambda: planning.policy_evaluation(mdp, uniform(grid), R),
            lambda: planning.occupancy(mdp, uniform(grid)),
            lambda: planning.feature_expectations(mdp, uniform(grid)),
            lambda: rl.data.rollouts(mdp, uniform(grid), 2, 3),
            lambda: rl.data.feature_counts(mdp, [Trajectory([0], [0])]),
            lambda: rl.data.trajectory_returns(mdp, [Trajectory([0], [0])], R),
            lambda: metrics.evd(mdp, uniform(grid), R),
            lambda: metrics.fraction_wrong_actions(mdp, uniform(grid), R),
            lambda: rl.envs.check_mdp(mdp),
        ]
        for call in calls:
            with pytest.raises(TypeError, match="mdp: expected a TabularMDP"):
                call()


class TestMetrics:
    def test_states(self, grid):
        R = grid.reward(grid.true_weights)
        for states in ([-1], [0.5], [], np.zeros(3, bool)):
            with pytest.raises(BAD, match="states"):
                metrics.fraction_wrong_actions(grid, uniform(grid), R, states=states)

    def test_ord(self, grid):
        R = grid.reward(grid.true_weights)
        with pytest.raises(BAD, match="ord"):
            metrics.policy_loss(grid, uniform(grid), R, ord="fro")

    def test_constant_returns(self, grid, demos):
        with pytest.raises(ValueError, match="reward"):
            metrics.return_correlation(
                grid, demos, np.zeros(grid.n_states), grid.reward(grid.true_weights)
            )


# ---------------------------------------------------------------------- estimators
ESTIMATOR_SETTINGS = [
    (algorithms.BehavioralCloning, {"smoothing": np.inf}, "smoothing"),
    (algorithms.BehavioralCloning, {"smoothing": -1.0}, "smoothing"),
    (algorithms.MaxEntIRL, {"optimiser": "adam", "lr": -0.1}, "lr"),
    (algorithms.MaxEntIRL, {"max_iter": 0}, "max_iter"),
    (algorithms.MaxEntIRL, {"tol": np.nan}, "tol"),
    (algorithms.MaxEntIRL, {"l2": np.nan}, "l2"),
    (algorithms.MaxEntIRL, {"optimiser": "sgd"}, "optimiser"),
    (algorithms.MaxEntIRL, {"reward": "deep"}, "reward"),
    (algorithms.MaxMarginPlanning, {"loss_scale": -1.0}, "loss_scale"),
    (algorithms.MaxMarginPlanning, {"max_iter": 1.5}, "max_iter"),
    (algorithms.Apprenticeship, {"epsilon": 0.0}, "epsilon"),
    (algorithms.Apprenticeship, {"epsilon": np.nan}, "epsilon"),
    (algorithms.Apprenticeship, {"max_iter": 0}, "max_iter"),
    (algorithms.Apprenticeship, {"random_state": "seed"}, "random_state"),
    (algorithms.BayesianIRL, {"proposal": "policy_walk", "bound": np.inf}, "bound"),
    (algorithms.BayesianIRL, {"burn_in": 2.5}, "burn_in"),
    (algorithms.BayesianIRL, {"target_acceptance": 1.5}, "target_acceptance"),
    (algorithms.BayesianIRL, {"warm_start": "yes"}, "warm_start"),
    (algorithms.LPIRL, {"bound": np.nan}, "bound"),
    (algorithms.LPIRL, {"bound": 1e300}, "bound"),
    (algorithms.LPIRL, {"l1": -1.0}, "l1"),
    (algorithms.DeepMaxEntIRL, {"hidden": (-3,)}, "hidden"),
    (algorithms.DeepMaxEntIRL, {"hidden": (2.5,)}, "hidden"),
    (algorithms.DeepMaxEntIRL, {"random_state": 1.5}, "random_state"),
    (algorithms.DeepMaxEntIRL, {"weight_decay": -1.0}, "weight_decay"),
]


@pytest.mark.parametrize(("estimator", "settings", "name"), ESTIMATOR_SETTINGS)
def test_estimator_settings(grid, demos, estimator, settings, name):
    with pytest.raises(BAD, match=name):
        estimator(**settings).fit(grid, demos)


@pytest.mark.parametrize(
    "estimator",
    [algorithms.BehavioralCloning, algorithms.MaxEntIRL, algorithms.MaxMarginPlanning,
     algorithms.Apprenticeship, algorithms.BayesianIRL, algorithms.LPIRL,
     algorithms.DeepMaxEntIRL],
)  # fmt: skip
@pytest.mark.parametrize("mdp", NOT_AN_MDP)
def test_estimators_need_an_mdp(demos, estimator, mdp):
    with pytest.raises(TypeError, match="mdp: expected a TabularMDP"):
        estimator().fit(mdp, demos)


def test_neural_bc_settings(demos):
    env = rl.envs.TabularEnv(feature_gridworld(3, 2, gamma=0.9, rng=0))
    with pytest.raises(BAD, match="hidden"):
        algorithms.NeuralBehavioralCloning(hidden=(-3,)).fit(env, demos)
    with pytest.raises(BAD, match="demonstrations"):
        algorithms.NeuralBehavioralCloning().fit(env, [Trajectory([[0.0]], [0.5])])
    with pytest.raises(BAD, match="not fitted"):
        algorithms.NeuralBehavioralCloning().predict([[0.0]])


def test_dagger_checks_its_expert(grid):
    mdp = grid.replace(horizon=4)
    with pytest.raises(BAD, match="expert"):
        algorithms.DAgger(lambda states: states + 0.5, n_iter=1).fit(mdp)
    with pytest.raises(BAD, match="beta"):
        algorithms.DAgger(uniform(mdp), beta="0.5").fit(mdp)


def test_maxent_log_likelihood_weights(grid, demos):
    with pytest.raises(ValueError, match="weights"):
        algorithms.maxent_log_likelihood(grid, demos, np.zeros(grid.n_features + 1))

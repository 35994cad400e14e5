import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn.active import active_var, mutual_information, optimise_pair
from rewardlearn.feedback import Comparison


def test_optimised_controls_beat_a_random_pool():
    rng = np.random.default_rng(0)
    samples = rng.normal(size=(200, 4))
    task = rl.envs.DriverTask(rng=1)
    controls, query = optimise_pair(task, samples, restarts=3, rng=2)
    assert controls.shape == (2, 10) and np.all(np.abs(controls) <= 1.0)
    pool = Comparison(task.candidate_pairs(30, 100))
    best_in_pool = mutual_information(pool, samples).max()
    assert mutual_information(query, samples)[0] >= best_in_pool - 1e-9


def test_active_var_asks_where_the_posterior_disagrees():
    mdp = rl.envs.feature_gridworld(5, 3, gamma=0.9, rng=0)
    w = mdp.true_weights
    policy = rl.planning.value_iteration(mdp, mdp.reward(w)).policy
    # a belief that is sure of the truth: no state carries any risk
    sure = active_var(mdp, np.tile(w, (50, 1)), policy)
    assert sure.var.shape == (25,) and sure.var.max() < 1e-8
    # a belief that also allows the opposite reward: risk appears, and the state asked
    # about is the riskiest one
    doubtful = active_var(mdp, np.vstack([np.tile(w, (50, 1)), np.tile(-w, (50, 1))]), policy)
    assert doubtful.var.max() > 0.1
    assert doubtful.state == int(np.argmax(doubtful.var))
    with pytest.raises(ValueError, match="alpha: expected a quantile level"):
        active_var(mdp, np.tile(w, (5, 1)), policy, alpha=1.5)

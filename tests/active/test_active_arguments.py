"""Bad arguments to the active-learning functions fail with errors naming them."""

import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn.active import (
    ACQUISITIONS,
    ActiveLearner,
    active_var,
    optimise_pair,
    score,
    select,
    select_batch,
)
from rewardlearn.active.experiment import alignment_curves
from rewardlearn.feedback import Choice, Comparison, Ranking, WeakComparison
from rewardlearn.humans.teachers import BoltzmannTeacher
from rewardlearn.inference.particles import particle_belief

D = 3
RNG = np.random.default_rng(0)
POOL = Comparison(RNG.normal(size=(6, 2, D)))
W = RNG.normal(size=(20, D))


def one_option_pool():
    """A pool whose queries have one option each (built around the constructor's check)."""
    pool = Choice(np.ones((3, 2, D)))
    object.__setattr__(pool, "options", np.ones((3, 1, D)))
    return pool


@pytest.mark.parametrize("acquisition", sorted(ACQUISITIONS))
def test_no_samples_is_refused_not_nan(acquisition):
    with pytest.raises(ValueError, match=r"^belief: expected at least one sample"):
        score(POOL, np.zeros((0, D)), acquisition, rng=0)
    with pytest.raises(ValueError, match=r"^belief: expected at least one sample"):
        select(POOL, np.zeros((0, D)), acquisition, rng=0)
    function = ACQUISITIONS[acquisition]
    with pytest.raises(ValueError, match=r"^W: expected at least one sample"):
        function(POOL, np.zeros((0, D)))


@pytest.mark.parametrize("acquisition", sorted(ACQUISITIONS))
def test_one_option_queries_are_refused(acquisition):
    with pytest.raises(ValueError, match=r"^query: expected queries of at least two options"):
        ACQUISITIONS[acquisition](one_option_pool(), W)
    with pytest.raises(ValueError, match=r"^candidates: expected queries of at least two"):
        score(one_option_pool(), W, acquisition)


def test_batch_diversity_refuses_one_option_queries():
    with pytest.raises(ValueError, match=r"^candidates: expected queries of at least two"):
        select_batch(one_option_pool(), W, 2, method="medoids")


def test_an_empty_pool_has_no_best_query():
    empty = Comparison(np.zeros((0, 2, D)))
    assert score(empty, W, "mutual_information").shape == (0,)
    with pytest.raises(ValueError, match=r"^candidates: the pool is empty"):
        select(empty, W)
    with pytest.raises(ValueError, match=r"^size: the pool has only 0 queries"):
        select_batch(empty, W, 1)


def test_a_particle_belief_is_a_belief():
    belief = particle_belief(D, n_particles=50, rng=0)
    index, query = select(POOL, belief)
    assert index == int(np.argmax(score(POOL, belief.samples, "mutual_information")))
    assert query.n_answers == 1
    assert select_batch(POOL, belief, 2, method="dpp").shape == (2,)


@pytest.mark.parametrize(
    ("call", "name", "error"),
    [
        (lambda: select(None, W), "candidates", TypeError),
        (lambda: select(np.zeros((3, 2, D)), W), "candidates", TypeError),
        (lambda: score("x", W, "mutual_information"), "candidates", TypeError),
        (lambda: select_batch(None, W, 1), "candidates", TypeError),
        (lambda: ACQUISITIONS["regret"]("x", W), "query", TypeError),
        (lambda: select(POOL, None), "belief", TypeError),
        (lambda: select(POOL, "samples"), "belief", TypeError),
        (lambda: select(POOL, object()), "belief", TypeError),
        (lambda: select(POOL, W[0]), "belief", ValueError),
        (lambda: select(POOL, np.zeros((5, D + 1))), "belief", ValueError),
        (lambda: select(POOL, np.full((5, D), np.nan)), "belief", ValueError),
        (lambda: select(POOL, W, ["mutual_information"]), "acquisition", ValueError),
        (lambda: select(POOL, W, None), "acquisition", ValueError),
        (lambda: ACQUISITIONS["mutual_information"](POOL, W, bits="no"), "bits", TypeError),
        (lambda: select_batch(POOL, W, 2, method=["dpp"]), "method", ValueError),
        (lambda: select_batch(POOL, W, 2, pool_factor=0), "pool_factor", ValueError),
        (lambda: select_batch(POOL, W, 2.0), "size", ValueError),
    ],
)
def test_bad_selection_arguments_are_named(call, name, error):
    with pytest.raises(error, match=rf"^{name}: "):
        call()


def test_every_query_type_can_be_scored():
    options = RNG.normal(size=(4, 3, D))
    for pool in (Choice(options), WeakComparison(options[:, :2]), Ranking(options)):
        for acquisition in ACQUISITIONS:
            if acquisition == "volume_removal_rss17" and pool.options.shape[1] != 2:
                continue
            values = score(pool, W, acquisition, rng=0)
            assert values.shape == (4,) and np.all(np.isfinite(values))


def learner(**changes):
    settings = {
        "belief": particle_belief(D, n_particles=30, rng=0),
        "candidates": POOL,
        "teacher": BoltzmannTeacher(np.ones(D) / np.sqrt(D), rng=0),
        "rng": 0,
    }
    settings.update(changes)
    return ActiveLearner(**settings)


@pytest.mark.parametrize(
    ("changes", "name", "error"),
    [
        ({"teacher": None}, "teacher", TypeError),
        ({"teacher": "person"}, "teacher", TypeError),
        ({"belief": None}, "belief", TypeError),
        ({"belief": W}, "belief", TypeError),
        ({"candidates": None}, "candidates", TypeError),
        ({"candidates": Comparison(np.zeros((0, 2, D)))}, "candidates", ValueError),
        ({"candidates": Comparison(np.zeros((2, 2, D + 1)))}, "belief", ValueError),
        ({"acquisition": "best"}, "acquisition", ValueError),
        ({"asked": [0, -1]}, "asked", ValueError),
        ({"asked": [1.0]}, "asked", ValueError),
        ({"asked": (0,)}, "asked", TypeError),
        ({"rng": "seed"}, "rng", TypeError),
    ],
)
def test_active_learner_checks_its_parts_when_built(changes, name, error):
    with pytest.raises(error, match=rf"^{name}: "):
        learner(**changes)


def test_active_learner_refuses_an_answer_that_is_not_feedback():
    class Silent:
        def answer(self, query):
            return None

    with pytest.raises(TypeError, match=r"^teacher: answer"):
        learner(teacher=Silent()).step()
    asked = learner()
    asked.step()
    assert len(asked.asked) == len(asked.answers) == 1


def test_active_var_checks_its_arguments():
    mdp = rl.envs.feature_gridworld(3, 3, gamma=0.9, rng=0)
    policy = np.full((9, 5), 0.2)
    samples = RNG.normal(size=(4, mdp.n_features))
    with pytest.raises(TypeError, match=r"^mdp: expected a TabularMDP"):
        active_var(None, samples, policy)
    with pytest.raises(ValueError, match=r"^samples: expected at least one sample"):
        active_var(mdp, samples[:0], policy)
    with pytest.raises(ValueError, match=r"^samples: expected at least one sample"):
        active_var(mdp, samples[:, :2], policy)
    for alpha in ("0.5", True, np.nan, 1.0, None):
        with pytest.raises(ValueError, match=r"^alpha: expected a quantile level"):
            active_var(mdp, samples, policy, alpha=alpha)
    with pytest.raises(ValueError, match=r"^mdp: active_var uses V"):
        active_var(mdp.replace(horizon=5), samples, policy)
    assert active_var(mdp, samples, policy).var.shape == (9,)


class Line:
    """A toy query domain: the features are the controls themselves."""

    n_controls = D

    def features(self, controls):
        return np.asarray(controls)


def test_optimise_pair_checks_its_arguments():
    with pytest.raises(TypeError, match=r"^task: expected a query domain"):
        optimise_pair(None, W)
    bad = Line()
    bad.n_controls = 0
    with pytest.raises(ValueError, match=r"^task.n_controls: expected a positive integer"):
        optimise_pair(bad, W)
    with pytest.raises(ValueError, match=r"^acquisition: unknown"):
        optimise_pair(Line(), W, acquisition="best")
    with pytest.raises(ValueError, match=r"^step: expected a positive"):
        optimise_pair(Line(), W, step=0.0)
    with pytest.raises(ValueError, match=r"^restarts: expected a positive integer"):
        optimise_pair(Line(), W, restarts=0)
    flat = Line()
    flat.features = lambda controls: np.zeros(len(controls))
    with pytest.raises(ValueError, match=r"^task.features: expected an array with 2"):
        optimise_pair(flat, W, restarts=1)
    controls, query = optimise_pair(Line(), W, restarts=1, rng=0)
    assert controls.shape == (2, D) and query.options.shape == (1, 2, D)


@pytest.mark.parametrize(
    ("changes", "name"),
    [
        ({"acquisitions": "random"}, "acquisitions"),
        ({"acquisitions": [None]}, "acquisition"),
        ({"env": ["driver"]}, "env"),
        ({"queries": 0}, "queries"),
        ({"seeds": 1.5}, "seeds"),
        ({"n_trajectories": 1}, "n_trajectories"),
        ({"n_pairs": -1}, "n_pairs"),
        ({"n_samples": 0}, "n_samples"),
        ({"progress": "bar"}, "progress"),
    ],
)
def test_alignment_curves_checks_its_settings(changes, name):
    settings = {"acquisitions": ["random"], "queries": 2, "seeds": 1, "n_samples": 10}
    settings.update(changes)
    acquisitions = settings.pop("acquisitions")
    with pytest.raises((ValueError, TypeError), match=rf"^{name}: "):
        alignment_curves(acquisitions, **settings)

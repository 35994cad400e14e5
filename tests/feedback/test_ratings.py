"""Ratings on an ordinal scale: the ordered logit model of White et al. (AAAI 2024)."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.special import expit

import rewardlearn as rl
from rewardlearn.feedback import Rating, load_feedback, save_feedback
from rewardlearn.feedback.ratings import even_cutpoints, fit_cutpoints
from rewardlearn.inference import pool_feedback
from rewardlearn.teachers import BoltzmannTeacher, PerfectTeacher
from rewardlearn.testing import check_feedback

CUTS = even_cutpoints(5)


def test_even_cutpoints_are_centred_and_checked():
    np.testing.assert_allclose(CUTS, [-1.5, -0.5, 0.5, 1.5])
    np.testing.assert_allclose(even_cutpoints(2, 3.0), [0.0])
    with pytest.raises(ValueError, match="levels"):
        even_cutpoints(1)
    with pytest.raises(ValueError, match="spacing"):
        even_cutpoints(3, 0.0)


def test_probabilities_sum_to_one_and_match_the_direct_formula():
    rng = np.random.default_rng(0)
    options = rng.normal(size=(6, 3))
    cuts = np.array([-1.0, 0.2, 2.0])
    item = Rating(options, [0, 1, 2, 3, 3, 0], cutpoints=cuts, beta=1.7)
    W = rng.normal(size=(4, 3))
    table = item.choice_log_probabilities(W)
    assert table.shape == (4, 6, 4)
    np.testing.assert_allclose(np.exp(table).sum(-1), 1.0)
    u = 1.7 * W @ options.T
    cumulative = np.concatenate(
        [np.zeros((4, 6, 1)), expit(cuts - u[..., None]), np.ones((4, 6, 1))], axis=-1
    )
    direct = np.diff(cumulative, axis=-1)
    np.testing.assert_allclose(np.exp(table), direct, rtol=1e-10, atol=1e-15)
    expected = np.log(direct[:, np.arange(6), item.chosen]).sum(1)
    np.testing.assert_allclose(item.log_likelihood(W), expected, rtol=1e-10)
    assert isinstance(item.log_likelihood(W[0]), float)
    assert item.log_likelihood(np.zeros((0, 3))).shape == (0,)


def test_the_likelihood_stays_finite_and_accurate_for_extreme_utilities():
    item = Rating(np.ones((3, 2)), [0, 2, 4], cutpoints=CUTS)
    for w in (np.full(2, 400.0), np.full(2, -400.0)):
        value = item.log_likelihood(w)
        assert np.isfinite(value)
        assert np.isfinite(item.choice_log_probabilities(w)).all()
    # the middle level far below its lower cut-point: log sigmoid(u + 0.5) = u + 0.5 there
    far = Rating(np.ones((1, 1)), [2], cutpoints=CUTS).log_likelihood(np.array([-500.0]))
    np.testing.assert_allclose(far, -500.0 + 0.5 + np.log(-np.expm1(-1.0)), rtol=1e-12)


def test_arguments_are_checked_by_name():
    with pytest.raises(ValueError, match="cutpoints: expected strictly increasing"):
        Rating(np.ones((1, 2)), [0], cutpoints=[0.5, 0.5])
    with pytest.raises(ValueError, match="cutpoints: expected at least one"):
        Rating(np.ones((1, 2)), [0], cutpoints=[])
    with pytest.raises(ValueError, match="cutpoints"):
        Rating(np.ones((1, 2)), [0], cutpoints=[0.0, np.inf])
    with pytest.raises(TypeError, match="cutpoints"):
        Rating(np.ones((1, 2)), [0], cutpoints=["a", "b"])
    with pytest.raises(ValueError, match="chosen"):
        Rating(np.ones((1, 2)), [5], cutpoints=CUTS)
    with pytest.raises(ValueError, match="beta"):
        Rating(np.ones((1, 2)), [0], cutpoints=CUTS, beta=0)
    with pytest.raises(TypeError):
        Rating(np.ones((1, 2)), [0])  # cut-points are required
    with pytest.raises(ValueError, match="chosen: this query has not been answered"):
        Rating(np.ones((1, 2)), cutpoints=CUTS).log_likelihood(np.ones(2))


def test_the_posterior_on_simulated_ratings_finds_the_planted_weights():
    rng = np.random.default_rng(1)
    truth = rng.normal(size=4)
    truth /= np.linalg.norm(truth)
    query = Rating(rng.normal(size=(300, 4)), cutpoints=CUTS, beta=3.0)
    answered = BoltzmannTeacher(truth, beta=3.0, rng=2).answer(query)
    assert set(answered.chosen.tolist()) == set(range(5))
    belief = rl.inference.posterior(answered, n_samples=1000, rng=3)
    assert rl.metrics.alignment(belief.mean(), truth) > 0.95
    best = PerfectTeacher(truth).answer(query)
    at_beta_one = Rating(query.options, cutpoints=CUTS).choice_log_probabilities(truth)
    most_probable = at_beta_one[0].argmax(axis=1)
    np.testing.assert_array_equal(best.chosen, most_probable)


def test_ratings_save_load_and_pool(tmp_path):
    rng = np.random.default_rng(4)
    a = Rating(rng.normal(size=(3, 2)), [0, 1, 4], cutpoints=CUTS, beta=2.0)
    b = Rating(rng.normal(size=(2, 2)), [3, 3], cutpoints=CUTS, beta=2.0)
    other = Rating(rng.normal(size=(2, 2)), [1, 0], cutpoints=CUTS + 0.1, beta=2.0)
    save_feedback(tmp_path / "r.jsonl", [a, other])
    loaded = load_feedback(tmp_path / "r.jsonl")
    W = rng.normal(size=(5, 2))
    assert [type(item) for item in loaded] == [Rating, Rating]
    np.testing.assert_allclose(loaded[1].cutpoints, other.cutpoints)
    for before, after in zip([a, other], loaded, strict=True):
        np.testing.assert_allclose(after.log_likelihood(W), before.log_likelihood(W))
    pooled = pool_feedback([a, b, other])
    assert len(pooled) == 2 and sorted(len(item) for item in pooled) == [2, 5]
    total = a.log_likelihood(W) + b.log_likelihood(W) + other.log_likelihood(W)
    np.testing.assert_allclose(sum(item.log_likelihood(W) for item in pooled), total)
    assert Rating(a.options, cutpoints=CUTS).pool_key() is None  # unanswered: not pooled
    check_feedback(a)


def _planted_ratings(seed, n, cuts, beta=3.0, d=3):
    rng = np.random.default_rng(seed)
    truth = rng.normal(size=d)
    truth /= np.linalg.norm(truth)
    options = rng.normal(size=(n, d))
    levels = np.searchsorted(cuts, beta * options @ truth + rng.logistic(size=n))
    return truth, Rating(options, levels, cutpoints=even_cutpoints(len(cuts) + 1), beta=beta)


PLANTED = np.array([-2.0, -0.8, 0.4, 2.5])  # uneven, unlike the even cut-points assumed


def test_cutpoints_are_learned_at_the_planted_weights_and_jointly_with_a_posterior():
    truth, ratings = _planted_ratings(0, 800, PLANTED)
    np.testing.assert_allclose(fit_cutpoints(ratings, truth), PLANTED, atol=0.15)
    # alternate: a posterior under the current cut-points, then the cut-points under it
    cuts = ratings.cutpoints
    for step in range(2):
        current = replace(ratings, cutpoints=cuts)
        belief = rl.inference.posterior(current, n_samples=400, burn_in=200, rng=step)
        cuts = fit_cutpoints(current, belief.samples)
    np.testing.assert_allclose(cuts, PLANTED, atol=0.2)
    assert rl.metrics.alignment(belief.mean(), truth) > 0.99
    # learned cut-points predict new ratings better than the even ones assumed at first
    _, held_out = _planted_ratings(0, 2000, PLANTED)
    fixed = held_out.log_likelihood(truth)
    learned = replace(held_out, cutpoints=cuts).log_likelihood(truth)
    assert learned > fixed + 50


def test_learned_cutpoints_stay_finite_when_a_level_is_never_used():
    truth, ratings = _planted_ratings(1, 200, PLANTED)
    low = ratings.answered(np.minimum(ratings.chosen, 2))  # nobody rated 4 or 5
    cuts = fit_cutpoints([low], truth)
    assert np.all(np.isfinite(cuts)) and np.all(np.diff(cuts) > 0)
    assert cuts[-1] > cuts[-2] > fit_cutpoints(ratings, truth)[2] - 1.0


def test_fit_cutpoints_checks_its_arguments_by_name():
    truth, ratings = _planted_ratings(2, 20, PLANTED)
    with pytest.raises(TypeError, match="ratings"):
        fit_cutpoints("ratings", truth)
    with pytest.raises(TypeError, match="ratings"):
        fit_cutpoints([ratings, rl.feedback.Comparison(np.ones((1, 2, 3)))], truth)
    with pytest.raises(ValueError, match="ratings: expected answered"):
        fit_cutpoints(ratings.answered(None), truth)
    with pytest.raises(ValueError, match="ratings: expected items of one number of levels"):
        fit_cutpoints([ratings, Rating(np.ones((1, 3)), [0], cutpoints=[0.0])], truth)
    with pytest.raises(ValueError, match="prior_scale"):
        fit_cutpoints(ratings, truth, prior_scale=1e-9)
    with pytest.raises(ValueError, match="initial"):
        fit_cutpoints(ratings, truth, initial=[0.0, 1.0])
    with pytest.raises(ValueError, match="W"):
        fit_cutpoints(ratings, np.ones(4))


def test_every_acquisition_scores_ratings_or_refuses_them_by_name():
    from rewardlearn.active import ACQUISITIONS, BATCH_METHODS, select_batch

    rng = np.random.default_rng(3)
    pool = Rating(rng.normal(size=(40, 3)), cutpoints=CUTS, beta=2.0)
    samples = rng.normal(size=(60, 3))
    refused = set()
    for name, function in ACQUISITIONS.items():
        try:
            scores = function(pool, samples, rng=0)
        except ValueError as error:
            assert str(error).startswith("query: ") and "Rating" in str(error)
            refused.add(name)
            continue
        assert scores.shape == (40,) and np.all(np.isfinite(scores))
    assert refused == {"regret", "volume_removal_rss17"}
    # the information of a rating is the mutual information of its level and the weights
    p = np.exp(pool.choice_log_probabilities(samples))
    mean = p.mean(axis=0)
    direct = -(mean * np.log(mean)).sum(-1) + (p * np.log(p)).sum(-1).mean(0)
    np.testing.assert_allclose(ACQUISITIONS["mutual_information"](pool, samples), direct)
    # a batch of ratings is spread over the rated trajectories, by every batch method
    for method in BATCH_METHODS:
        chosen = select_batch(pool, samples, 4, method=method, rng=0)
        assert len(set(chosen.tolist())) == 4, method

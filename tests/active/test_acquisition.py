import contextlib
import itertools
from dataclasses import replace

import numpy as np
import pytest

from rewardlearn.active import (
    ACQUISITIONS,
    ActiveLearner,
    disagreement,
    mutual_information,
    select,
    volume_removal,
    volume_removal_rss17,
)
from rewardlearn.feedback import Choice, Comparison, Ranking, WeakComparison
from rewardlearn.humans import BoltzmannTeacher
from rewardlearn.inference import posterior


@pytest.fixture(scope="module", autouse=True)
def one_blas_thread():
    """The products here are small: on a shared machine a second BLAS thread only waits."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # a dependency of scikit-learn, not of rewardlearn
        limits = contextlib.nullcontext()
    else:
        limits = threadpool_limits(1)
    with limits:
        yield


def pools(rng, m=12, d=3):
    options = rng.normal(size=(m, 4, d))
    return {
        "pairs": Comparison(options[:, :2]),
        "thurstone": Comparison(options[:, :2], model="thurstone"),
        "choices": Choice(options[:, :3]),
        "weak": WeakComparison(options[:, :2], tie=0.5),
        "rankings": Ranking(options[:, :3]),
    }


def loop_mutual_information(query, W):
    """The formula written out with Python loops, for reference."""
    values = []
    for j in range(query.n_answers):
        single = replace(query, options=query.options[j : j + 1])
        P = np.exp(single.choice_log_probabilities(W))[:, 0, :]  # (n, C)
        mean = P.mean(axis=0)
        h_mean = -sum(p * np.log(p) for p in mean if p > 0)
        h_each = np.mean([-sum(p * np.log(p) for p in row if p > 0) for row in P])
        values.append(h_mean - h_each)
    return np.array(values)


@pytest.mark.parametrize("kind", ["pairs", "thurstone", "choices", "weak", "rankings"])
def test_mutual_information_matches_a_loop_and_its_bounds(kind):
    rng = np.random.default_rng(0)
    query = pools(rng)[kind]
    W = rng.normal(size=(50, 3))
    values = mutual_information(query, W)
    np.testing.assert_allclose(values, loop_mutual_information(query, W), atol=1e-9)
    answers = query.options.shape[1] + query.extra_choices
    if kind == "rankings":
        answers = len(list(itertools.permutations(range(3))))
    assert np.all(values >= 0) and np.all(values <= np.log(answers) + 1e-12)
    np.testing.assert_allclose(mutual_information(query, W, bits=True), values / np.log(2))


def test_identical_options_tell_nothing():
    same = np.ones((1, 2, 3))
    W = np.random.default_rng(1).normal(size=(200, 3))
    assert mutual_information(Comparison(same), W)[0] == pytest.approx(0.0, abs=1e-12)
    assert volume_removal_rss17(Comparison(same), W)[0] == 0.0
    # the softmax form scores identical options 0.5: the flaw that makes it prefer them
    assert volume_removal(Comparison(same), W)[0] == pytest.approx(0.5)


def test_a_concentrated_belief_has_nothing_left_to_learn():
    rng = np.random.default_rng(2)
    query = Comparison(rng.normal(size=(20, 2, 3)))
    W = np.tile(rng.normal(size=3), (100, 1))
    assert mutual_information(query, W).max() < 1e-12
    assert disagreement(query, W).max() < 1e-12


def test_every_acquisition_scores_every_pool():
    rng = np.random.default_rng(3)
    W = rng.normal(size=(30, 3))
    for kind, query in pools(rng).items():
        for name, function in ACQUISITIONS.items():
            if name == "volume_removal_rss17" and query.options.shape[1] != 2:
                with pytest.raises(ValueError, match="pairwise queries"):
                    function(query, W)
                continue
            scores = function(query, W)
            assert scores.shape == (12,) and np.all(np.isfinite(scores)), (kind, name)


def test_chunked_pools_agree_with_one_block(monkeypatch):
    import rewardlearn.active.acquisition as acquisition

    rng = np.random.default_rng(4)
    query = Choice(rng.normal(size=(300, 3, 2)))
    W = rng.normal(size=(40, 2))
    whole = mutual_information(query, W)
    monkeypatch.setattr(acquisition, "_CHUNK", 500)
    np.testing.assert_allclose(mutual_information(query, W), whole)


def test_active_learning_beats_random_questions():
    rng = np.random.default_rng(5)
    w = rng.normal(size=4)
    w /= np.linalg.norm(w)
    pool = Comparison(rng.normal(size=(400, 2, 4)))
    results = {}
    for name in ("mutual_information", "random"):
        alignments = []
        for seed in range(3):
            teacher = BoltzmannTeacher(w, beta=1.0, rng=seed)
            start = teacher.answer(Comparison(rng.normal(size=(1, 2, 4))))
            learner = ActiveLearner(
                posterior(start, n_samples=400, burn_in=200, rng=seed),
                pool,
                name,
                teacher,
                rng=seed,
            )
            for _ in range(15):
                learner.step()
            assert len(set(learner.asked)) == 15
            mean = learner.belief.samples / np.linalg.norm(
                learner.belief.samples, axis=1, keepdims=True
            )
            alignments.append(np.mean(mean @ w))
        results[name] = np.mean(alignments)
    assert results["mutual_information"] > results["random"]


def test_select_and_errors():
    rng = np.random.default_rng(6)
    pool = Comparison(rng.normal(size=(10, 2, 3)))
    W = rng.normal(size=(20, 3))
    index, query = select(pool, W, "mutual_information")
    assert index == int(np.argmax(mutual_information(pool, W)))
    assert query.n_answers == 1 and query.chosen is None
    with pytest.raises(ValueError, match="acquisition: unknown 'entropy_search'"):
        select(pool, W, "entropy_search")
    with pytest.raises(ValueError, match="W: expected samples with 3 weights"):
        mutual_information(pool, np.zeros((5, 4)))


def test_on_driver_informative_queries_beat_random_ones():
    from rewardlearn.active.experiment import alignment_curves

    # a pool of 2,000 pairs of 200 trajectories (the default is 10,000 of 400) keeps the
    # margins: over seeds 0-11 both informative choices beat random by 0.23 to 0.39
    rows = alignment_curves(
        ["mutual_information", "volume_removal_rss17", "random"], queries=20, seeds=4,
        n_trajectories=200, n_pairs=2000, n_samples=500,
    )  # fmt: skip
    final = {
        name: np.mean(
            [r["alignment"] for r in rows if r["acquisition"] == name and r["queries"] == 20]
        )
        for name in ("mutual_information", "volume_removal_rss17", "random")
    }
    assert final["mutual_information"] > final["random"] + 0.1
    assert final["volume_removal_rss17"] > final["random"] + 0.1

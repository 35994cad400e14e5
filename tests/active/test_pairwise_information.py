"""The pairwise fast paths of mutual information against the general softmax computation."""

import threading

import numpy as np
import pytest

from rewardlearn.active import mutual_information
from rewardlearn.feedback import Choice, Comparison, WeakComparison


def softmax_information(query, W):
    """``H(mean_w P_w) - mean_w H(P_w)`` from the answer probabilities, written plainly."""
    log_p = query.choice_log_probabilities(W)  # (n, m, C)
    p = np.exp(log_p)
    mean = p.mean(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        h_mean = -np.where(mean > 0, mean * np.log(mean), 0.0).sum(axis=-1)
        h_each = -np.where(p > 0, p * log_p, 0.0).sum(axis=-1).mean(axis=0)
    return np.maximum(h_mean - h_each, 0.0)


@pytest.mark.parametrize("tie", [1e-3, 0.5, 1.0, 4.0])
@pytest.mark.parametrize("scale", [0.05, 1.0, 30.0])
def test_weak_comparisons_match_the_softmax_answers(tie, scale):
    rng = np.random.default_rng(int(tie * 1000) + int(scale * 10))
    query = WeakComparison(rng.normal(size=(120, 2, 3)) * scale, beta=1.3, tie=tie)
    W = rng.normal(size=(64, 3))
    fast = mutual_information(query, W)
    np.testing.assert_allclose(fast, softmax_information(query, W), rtol=1e-10, atol=1e-13)
    assert np.all(fast <= np.log(3) + 1e-12)  # three answers hold at most log 3 nats


def test_weak_comparisons_stay_finite_at_extreme_margins():
    options = np.zeros((4, 2, 2))
    options[:, 0, 0] = [0.0, 1e-12, 600.0, -1e5]
    query = WeakComparison(options, beta=1.0, tie=0.5)
    W = np.array([[1.0, 0.0], [-1.0, 0.0], [0.5, 0.3]])
    scores = mutual_information(query, W)
    assert np.all(np.isfinite(scores)) and np.all(scores >= 0)
    assert scores[0] == pytest.approx(0.0, abs=1e-15)  # identical options: nothing to learn
    # margins beyond exp's range: every sample is certain of the answer, still no NaN
    assert scores[3] == pytest.approx(softmax_information(query, W)[3], abs=1e-12)


def test_weak_comparisons_are_told_apart_from_strict_ones():
    rng = np.random.default_rng(5)
    options, W = rng.normal(size=(50, 2, 3)), rng.normal(size=(40, 3))
    strict = mutual_information(Comparison(options), W)
    weak = mutual_information(WeakComparison(options, tie=0.5), W)
    three_way = mutual_information(Choice(np.concatenate([options, options[:, :1]], 1)), W)
    assert not np.allclose(strict, weak) and not np.allclose(weak, three_way)


def test_kept_buffers_change_nothing_between_calls_and_threads():
    rng = np.random.default_rng(9)
    big = WeakComparison(rng.normal(size=(900, 2, 4)), tie=0.7)
    small = Comparison(rng.normal(size=(30, 2, 4)))
    W = rng.normal(size=(120, 4))
    first = mutual_information(small, W), mutual_information(big, W)
    again = mutual_information(big, W), mutual_information(small, W)
    assert np.array_equal(first[0], again[1]) and np.array_equal(first[1], again[0])
    results = {}

    def score(name, query):
        results[name] = mutual_information(query, W)

    threads = [threading.Thread(target=score, args=(name, query))
               for name, query in (("big", big), ("small", small))]  # fmt: skip
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert np.array_equal(results["big"], first[1]) and np.array_equal(results["small"], first[0])

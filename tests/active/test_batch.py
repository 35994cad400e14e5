import numpy as np
import pytest
from scipy.spatial.distance import pdist

from rewardlearn.active import BATCH_METHODS, mutual_information, select_batch
from rewardlearn.feedback import Choice, Comparison


def pool(seed=0, m=300, d=3):
    rng = np.random.default_rng(seed)
    base = rng.normal(size=(m, 2, d))
    # many near-copies of a few good queries: the case batch methods exist for
    copies = base[:5].repeat(20, axis=0) + 1e-3 * rng.normal(size=(100, 2, d))
    return Comparison(np.concatenate([copies, base])), rng.normal(size=(100, d))


@pytest.mark.parametrize("method", BATCH_METHODS)
def test_every_method_returns_distinct_good_queries(method):
    candidates, W = pool()
    picked = select_batch(candidates, W, 8, method=method, rng=0)
    assert picked.shape == (8,) and len(set(picked.tolist())) == 8
    scores = mutual_information(candidates, W)
    assert np.min(scores[picked]) >= np.sort(scores)[::-1][5 * 8 - 1] - 1e-12  # from the shortlist


def test_greedy_is_the_top_scores_and_diverse_methods_spread_out():
    candidates, W = pool()
    scores = mutual_information(candidates, W)
    greedy = select_batch(candidates, W, 8, method="greedy")
    np.testing.assert_array_equal(np.sort(greedy), np.sort(np.argsort(-scores)[:8]))
    psi = candidates.options[:, 0] - candidates.options[:, 1]
    spread = {m: pdist(psi[select_batch(candidates, W, 8, method=m, rng=0)]).min()
              for m in BATCH_METHODS}  # fmt: skip
    for method in ("medoids", "boundary_medoids", "successive_elimination", "dpp"):
        assert spread[method] > spread["greedy"], method


def test_batches_of_k_way_queries_and_errors():
    rng = np.random.default_rng(1)
    choices = Choice(rng.normal(size=(50, 3, 2)))
    W = rng.normal(size=(40, 2))
    assert len(select_batch(choices, W, 4, method="dpp")) == 4
    with pytest.raises(ValueError, match="method: expected one of"):
        select_batch(choices, W, 4, method="kmeans")
    with pytest.raises(ValueError, match="size: the pool has only 50 queries"):
        select_batch(choices, W, 51)

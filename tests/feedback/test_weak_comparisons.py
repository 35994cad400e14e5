"""The half-margin likelihood of weak comparisons against the general choice form."""

import numpy as np
import pytest
from scipy.special import log_softmax

from rewardlearn.feedback import WeakComparison


def choice_form(query, W):
    """``sum log softmax`` over the three answers' utilities, written plainly."""
    strict = query.beta * np.einsum("nd,mkd->nmk", W, query.options)
    tie = np.log(query.tie) + strict.mean(axis=-1, keepdims=True)
    log_p = log_softmax(np.concatenate([strict, tie], axis=-1), axis=-1)
    return np.take_along_axis(log_p, query.chosen[None, :, None], axis=-1)[..., 0].sum(axis=1)


@pytest.mark.parametrize("tie", [1e-4, 0.5, 1.0, 20.0])
@pytest.mark.parametrize("scale", [1e-3, 1.0, 40.0])
def test_log_likelihood_is_the_choice_form(tie, scale):
    rng = np.random.default_rng(7)
    query = WeakComparison(
        rng.normal(size=(25, 2, 4)) * scale, rng.integers(3, size=25), beta=0.8, tie=tie
    )
    W = rng.normal(size=(30, 4))
    np.testing.assert_allclose(query.log_likelihood(W), choice_form(query, W), rtol=1e-12)
    assert query.log_likelihood(W[3]) == pytest.approx(choice_form(query, W[3:4])[0], rel=1e-12)


def test_log_likelihood_at_margins_beyond_exp_range():
    options = np.zeros((3, 2, 1))
    options[:, 0, 0] = 1.0
    query = WeakComparison(options, [0, 1, 2], beta=1.0, tie=0.5)
    value = query.log_likelihood(np.array([[1e3]]))  # first option better by 1000
    # answer 0 is near certain, answer 1 costs the margin, a tie half of it and log(1/nu)
    assert value == pytest.approx(-1000.0 - (500.0 - np.log(0.5)), rel=1e-12)
    assert np.isfinite(query.log_likelihood(np.array([[-1e3], [0.0]]))).all()


def test_unanswered_queries_are_refused():
    query = WeakComparison(np.ones((2, 2, 3)), tie=0.5)
    with pytest.raises(ValueError, match="chosen"):
        query.log_likelihood(np.zeros(3))

import numpy as np
import pytest

from rewardlearn.feedback import Comparison, WeakComparison
from rewardlearn.humans import BPrefTeacher


def segments(seed, m=2000, T=5, d=3):
    return np.random.default_rng(seed).normal(size=(m, 2, T, d))


W = np.array([1.0, -0.5, 0.25])


def test_oracle_prefers_the_higher_return():
    data = segments(0)
    answers = BPrefTeacher(W).compare(data)
    returns = data.sum(axis=2) @ W
    assert isinstance(answers.feedback, Comparison) and not answers.skipped.any()
    np.testing.assert_array_equal(
        answers.feedback.chosen, (returns[:, 1] > returns[:, 0]).astype(int)
    )


def test_mistakes_flip_the_stated_fraction():
    data = segments(1)
    oracle = BPrefTeacher(W).compare(data).feedback.chosen
    noisy = BPrefTeacher(W, mistake=0.2, rng=0).compare(data).feedback.chosen
    assert np.mean(noisy != oracle) == pytest.approx(0.2, abs=0.03)


def test_myopic_teacher_weighs_recent_steps():
    data = segments(2, T=6)
    teacher = BPrefTeacher(W, myopia=0.5)
    weights = 0.5 ** np.arange(5, -1, -1)
    np.testing.assert_allclose(teacher.returns(data), np.einsum("mktd,d,t->mk", data, W, weights))


def test_skipping_and_equal_answers():
    data = segments(3)
    returns = data.sum(axis=2) @ W
    answers = BPrefTeacher(W, skip_below=0.0, equal_within=0.3).compare(data)
    np.testing.assert_array_equal(answers.skipped, returns.max(axis=1) < 0.0)
    assert isinstance(answers.feedback, WeakComparison)
    kept = returns[~answers.skipped]
    close = np.abs(kept[:, 1] - kept[:, 0]) < 0.3
    np.testing.assert_array_equal(answers.feedback.chosen == 2, close)
    assert len(answers.feedback.chosen) == (~answers.skipped).sum()


def test_boltzmann_answers_follow_the_logistic_model():
    data = segments(4, m=20_000)
    answers = BPrefTeacher(W, beta=1.0, rng=0).compare(data).feedback
    margin = (data.sum(axis=2) @ W) @ np.array([-1.0, 1.0])
    bins = np.digitize(margin, [-1.0, 0.0, 1.0])
    for b in range(4):
        inside = bins == b
        expected = np.mean(1 / (1 + np.exp(-margin[inside])))
        assert answers.chosen[inside].mean() == pytest.approx(expected, abs=0.03)


def test_bad_arguments():
    with pytest.raises(ValueError, match="myopia: expected a discount"):
        BPrefTeacher(W, myopia=0.0)
    with pytest.raises(ValueError, match=r"segments: expected \(m, 2, T, 3\)"):
        BPrefTeacher(W).compare(np.zeros((4, 3, 5, 3)))

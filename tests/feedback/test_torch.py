import numpy as np
import pytest
import torch

from rewardlearn.feedback import Choice, Comparison, Ranking, WeakComparison
from rewardlearn.humans import BoltzmannTeacher
from rewardlearn.inference import torch_map


@pytest.mark.parametrize("kind", ["choice", "bradley_terry", "thurstone", "weak", "ranking"])
def test_torch_likelihood_equals_the_numpy_one(kind):
    rng = np.random.default_rng(0)
    options = rng.normal(size=(6, 3, 4))
    if kind == "choice":
        feedback = Choice(options, rng.integers(3, size=6), beta=1.7)
    elif kind == "weak":
        feedback = WeakComparison(options[:, :2], rng.integers(3, size=6), beta=1.7, tie=0.6)
    elif kind == "ranking":
        feedback = Ranking(options, [rng.permutation(3)[:2] for _ in range(6)], beta=1.7)
    else:
        feedback = Comparison(options[:, :2], rng.integers(2, size=6), beta=1.7, model=kind)
    w = rng.normal(size=4)
    returns = torch.as_tensor(feedback.options @ w, dtype=torch.float64)
    assert float(feedback.torch_log_likelihood(returns)) == pytest.approx(
        feedback.log_likelihood(w)
    )


def test_a_reward_trained_by_gradient_on_the_likelihood_recovers_the_weights():
    rng = np.random.default_rng(1)
    w = np.array([0.6, -0.8, 0.0])
    answers = BoltzmannTeacher(w, rng=0).answer(Comparison(rng.normal(size=(500, 2, 3))))
    reward = torch.nn.Linear(3, 1, bias=False, dtype=torch.float64)
    reward, value = torch_map(answers, reward, steps=300, lr=0.05)
    learned = reward.weight.detach().numpy()[0]
    assert learned @ w / np.linalg.norm(learned) > 0.95
    # the linear optimum is the MAP of the numpy likelihood under a flat prior
    assert value == pytest.approx(answers.log_likelihood(learned), rel=1e-9)
    mlp = torch.nn.Sequential(
        torch.nn.Linear(3, 16, dtype=torch.float64), torch.nn.Tanh(),
        torch.nn.Linear(16, 1, dtype=torch.float64),
    )  # fmt: skip
    _, neural_value = torch_map(answers, mlp, steps=300, lr=0.01)
    assert neural_value > answers.log_likelihood(np.zeros(3))  # better than indifference


def test_torch_map_follows_the_models_precision():
    rng = np.random.default_rng(2)
    answers = BoltzmannTeacher(np.array([1.0, 0.0]), rng=0).answer(
        Comparison(rng.normal(size=(50, 2, 2)))
    )
    model, value = torch_map(answers, torch.nn.Linear(2, 1), steps=50, lr=0.05)  # float32
    assert np.isfinite(value) and model.weight.dtype == torch.float32

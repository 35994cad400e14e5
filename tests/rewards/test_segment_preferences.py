import numpy as np
import pytest
import torch
from scipy.stats import spearmanr

from rewardlearn.feedback import Comparison, Ranking, WeakComparison
from rewardlearn.rewards import (
    RewardNet,
    SegmentFeedback,
    collect_segments,
    make_ensemble,
    preference_log_likelihood,
    segment_comparisons,
    segment_returns,
    train_reward_model,
)
from rewardlearn.teachers import ReturnsTeacher


def test_segment_returns_sum_the_model_over_valid_steps(cartpole):
    model = RewardNet(cartpole.observation_space, cartpole.action_space, kind="state", seed=0)
    segments = collect_segments(cartpole, lambda obs: 1, 4, 15, rng=0)
    per_step = model.predict(segments.obs.reshape(-1, 4)).reshape(4, 15)
    expected = (per_step * segments.valid).sum(axis=1)
    model.eval()
    returns = segment_returns(model, segments)
    assert returns.shape == (4,) and returns.requires_grad
    np.testing.assert_allclose(returns.detach().numpy(), expected, rtol=1e-5)


@pytest.mark.parametrize("link", ["bradley_terry", "thurstone"])
def test_the_loss_is_the_comparison_likelihood(cartpole, link):
    """The likelihood of learned segment returns equals Comparison.log_likelihood of a
    linear reward whose features are the segment returns."""
    model = RewardNet(cartpole.observation_space, cartpole.action_space, kind="state", seed=0)
    model.eval()
    segments = collect_segments(cartpole, lambda obs: 0, 6, 10, rng=1)
    pairs = np.array([[0, 1], [2, 3], [4, 5], [1, 4]])
    chosen = np.array([0, 1, 1, 0])
    labels = segment_comparisons(pairs, chosen, beta=2.0, model=link)
    ours = preference_log_likelihood(model, segments, labels).item()
    returns = segment_returns(model, segments).detach().double().numpy()
    reference = Comparison(returns[pairs][..., None], chosen, beta=2.0, model=link)
    assert ours == pytest.approx(reference.log_likelihood(np.array([1.0])), rel=1e-5)
    margin = 2.0 * (returns[pairs][:, 0] - returns[pairs][:, 1])
    by_hand = np.where(chosen == 0, margin, -margin)
    if link == "bradley_terry":
        assert ours == pytest.approx(-np.logaddexp(0.0, -by_hand).sum(), rel=1e-5)


def test_weak_comparisons_and_rankings_of_segments(cartpole):
    model = RewardNet(cartpole.observation_space, cartpole.action_space, kind="state", seed=0)
    model.eval()
    segments = collect_segments(cartpole, lambda obs: 0, 6, 10, rng=1)
    returns = segment_returns(model, segments).detach().double().numpy()
    orders = np.array([[0, 1, 2], [5, 4, 3]])
    ranking = Ranking(np.zeros((2, 3, 1)), np.array([[2, 0, 1], [0, 1, 2]]))
    ll = preference_log_likelihood(model, segments, SegmentFeedback(orders, ranking)).item()
    reference = Ranking(returns[orders][..., None], ranking.chosen)
    assert ll == pytest.approx(reference.log_likelihood(np.array([1.0])), rel=1e-5)
    weak = WeakComparison(np.zeros((2, 2, 1)), np.array([2, 0]))
    pairs = np.array([[0, 1], [2, 3]])
    ll = preference_log_likelihood(model, segments, SegmentFeedback(pairs, weak)).item()
    reference = WeakComparison(returns[pairs][..., None], weak.chosen)
    assert ll == pytest.approx(reference.log_likelihood(np.array([1.0])), rel=1e-5)


def test_labels_naming_missing_segments_are_refused(cartpole):
    model = RewardNet(cartpole.observation_space, cartpole.action_space, kind="state")
    segments = collect_segments(cartpole, lambda obs: 0, 3, 5, rng=0)
    with pytest.raises(ValueError, match="labels: segment 7 does not exist"):
        preference_log_likelihood(model, segments, segment_comparisons([[0, 7]], [0]))
    with pytest.raises(ValueError, match="indices: segment -1 does not exist"):
        segment_comparisons([[0, -1]], [0])
    with pytest.raises(ValueError, match="pairs"):
        segment_comparisons([[0, 1, 2]], [0])
    with pytest.raises(ValueError, match="feedback: expected answered"):
        SegmentFeedback(np.array([[0, 1]]), Comparison(np.zeros((1, 2, 1))))
    with pytest.raises(TypeError, match="segments"):
        segment_returns(model, "segments")
    with pytest.raises(ValueError, match="epochs"):
        train_reward_model(model, segments, segment_comparisons([[0, 1]], [0]), epochs=0)
    with pytest.raises(ValueError, match="steps"):
        train_reward_model(model, segments, segment_comparisons([[0, 1]], [0]), steps=0)


def test_a_reward_learned_from_cartpole_comparisons_ranks_held_out_segments(cartpole):
    rng = np.random.default_rng(0)

    def noisy_balance(obs):
        return int(obs[2] + 0.5 * obs[3] + rng.normal(0.0, 0.3) > 0)

    def uniform(obs):
        return int(rng.integers(2))

    segments = collect_segments(cartpole, noisy_balance, 100, 25, rng=0)
    segments = type(segments).concatenate(
        [segments, collect_segments(cartpole, uniform, 100, 25, rng=1)]
    )
    order = rng.permutation(len(segments))
    train, held_out = segments.subset(order[:150]), segments.subset(order[150:])
    pairs = rng.integers(150, size=(300, 2))
    answers = ReturnsTeacher(beta=1.0, rng=2).compare(train.true_returns()[pairs])
    assert isinstance(answers, Comparison)
    model = make_ensemble(
        cartpole.observation_space, cartpole.action_space, 3, kind="state", hidden=(32, 32)
    )
    labels = segment_comparisons(pairs, answers.chosen, true_returns=train.true_returns())
    losses = train_reward_model(model, train, labels, epochs=30, rng=0)
    assert all(member[-1] < member[0] for member in losses)
    with torch.no_grad():
        predicted = segment_returns(model, held_out).numpy()
    assert spearmanr(predicted, held_out.true_returns()).statistic > 0.8
    # fixed steps on minibatches, each evaluating only the segments it compares, learn too
    stepped = make_ensemble(
        cartpole.observation_space, cartpole.action_space, 3, kind="state", hidden=(32, 32)
    )
    losses = train_reward_model(stepped, train, labels, steps=150, batch_size=32, rng=0)
    assert [len(member) for member in losses] == [150, 150, 150]
    with torch.no_grad():
        predicted = segment_returns(stepped, held_out).numpy()
    assert spearmanr(predicted, held_out.true_returns()).statistic > 0.8

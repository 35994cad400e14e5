"""Comparative language on Driver: latent alignment, grounding, reward learning, improvement."""

import numpy as np
import pytest

from rewardlearn.feedback import LanguageComparison, imagined_changes
from rewardlearn.language import (
    DRIVER_LANGUAGE,
    LanguageTask,
    SentenceGrounding,
    alignment_accuracy,
    describe_differences,
    driver_grounding,
    driver_trajectories,
    expand,
    fit_language_space,
    improve,
    improvement_curve,
    language_pairs,
    meaning_directions,
)


@pytest.fixture(scope="module")
def trajectories():
    _, steps, features = driver_trajectories(2000, rng=0)
    return steps, features


@pytest.fixture(scope="module")
def fitted(encoder, trajectories):
    steps, features = trajectories
    return fit_language_space(DRIVER_LANGUAGE, steps[:1200], features[:1200], n_pairs=4000,
                              epochs=8, encoder=encoder, random_state=0)  # fmt: skip


def test_expand_spells_every_alternative():
    assert expand("{Drive|Go} {faster|quicker}.") == [
        "Drive faster.", "Drive quicker.", "Go faster.", "Go quicker."
    ]  # fmt: skip
    assert expand("Slow down{| a bit}.") == ["Slow down.", "Slow down a bit."]


def test_held_out_wording_is_never_trained_on():
    for feature, sign in DRIVER_LANGUAGE.meanings:
        train = set(DRIVER_LANGUAGE.paraphrases(feature, sign, "train"))
        for split in ("heldout", "hard"):
            assert not train & set(DRIVER_LANGUAGE.paraphrases(feature, sign, split))
    with pytest.raises(ValueError, match="phrases"):
        more = (("Go.",), ("Go.",), ("Run.",))  # a held-out sentence that is trained on
        LanguageTask("x", ("a",), ((more, (("Stop.",), ("Halt.",), ("Wait.",))),))
    with pytest.raises(ValueError, match="split"):
        DRIVER_LANGUAGE.paraphrases(0, 1, "test")


def test_the_describer_names_the_most_different_feature():
    meanings = describe_differences([[0.1, -2.0, 0.5], [3.0, 1.0, 0.0]], scale=[1.0, 1.0, 0.1])
    np.testing.assert_array_equal(meanings, [[2, 1], [0, 1]])
    np.testing.assert_array_equal(meaning_directions([[1, -1]], 3), [[0.0, -1.0, 0.0]])
    with pytest.raises(ValueError, match="scale"):
        describe_differences([[1.0, 2.0]], scale=[1.0, 0.0])


def test_held_out_paraphrases_pick_the_favoured_trajectory(fitted, trajectories):
    steps, features = trajectories
    heldout = alignment_accuracy(fitted, DRIVER_LANGUAGE, steps[1200:], features[1200:],
                                 n_pairs=1000, rng=1)  # fmt: skip
    trained = alignment_accuracy(fitted, DRIVER_LANGUAGE, steps[1200:], features[1200:],
                                 n_pairs=1000, split="train", rng=1)  # fmt: skip
    assert heldout["all"] >= 0.8, heldout
    assert trained["all"] >= 0.95, trained
    assert set(heldout) == {"all", *DRIVER_LANGUAGE.feature_names}


def test_a_pair_reversed_flips_its_score(fitted, trajectories):
    steps, _ = trajectories
    latents = fitted.space.trajectory_latents(steps[:50])
    pairs = np.array([[0, 1], [2, 3], [4, 5]])
    sentences = ["Drive faster.", "Stay in your lane.", "Keep away from the other car."]
    forward = fitted.space.scores(latents, pairs, sentences)
    np.testing.assert_allclose(fitted.space.scores(latents, pairs[:, ::-1], sentences), -forward)
    with pytest.raises(ValueError, match="pairs"):
        fitted.space.scores(latents, [[0, 0]], sentences[:1])
    with pytest.raises(ValueError, match="sentences"):
        fitted.space.scores(latents, pairs, sentences[:2])


@pytest.mark.parametrize("source", ["fitted", "shipped"])
def test_each_vocabulary_sentence_grounds_to_its_own_feature(source, fitted, encoder):
    grounding = fitted.grounding if source == "fitted" else driver_grounding(encoder)
    directions = grounding.vocabulary_directions()
    np.testing.assert_allclose(np.linalg.norm(directions, axis=1), 1.0)
    for (feature, sign), direction in zip(DRIVER_LANGUAGE.meanings, directions, strict=True):
        assert np.argmax(np.abs(direction)) == feature
        assert np.sign(direction[feature]) == sign


def test_the_shipped_grounding_reads_held_out_sentences(encoder, trajectories):
    _, features = trajectories
    grounding = driver_grounding(encoder)
    data = language_pairs(features, DRIVER_LANGUAGE, 600, rng=3, split="heldout")
    scores = grounding.scores(features[data.pairs], data.sentences)
    assert np.mean(scores > 0) >= 0.8


def test_a_grounding_saves_and_loads(fitted, tmp_path):
    path = tmp_path / "grounding.npz"
    fitted.grounding.save(path)
    loaded = SentenceGrounding.load(path, encoder=fitted.grounding.encoder)
    np.testing.assert_allclose(loaded.vocabulary_directions(),
                               fitted.grounding.vocabulary_directions())  # fmt: skip
    (tmp_path / "junk.npz").write_bytes(b"not a grounding")
    with pytest.raises(ValueError, match="path"):
        SentenceGrounding.load(tmp_path / "junk.npz")
    with pytest.raises(ValueError, match="path"):
        SentenceGrounding.load(tmp_path / "missing.npz")


def test_what_is_said_becomes_a_language_comparison(encoder):
    grounding = driver_grounding(encoder)
    pairs = np.array([[[0.0, 1.0, 0.0, 0.0], [0.5, 0.2, 0.0, 0.1]]] * 2)
    item = grounding.comparisons(pairs, ["Go a little more quickly.", "Stay far from the car."])
    assert isinstance(item, LanguageComparison) and item.options.shape == (2, 8, 4)
    vocabulary = DRIVER_LANGUAGE.canonical()
    assert [vocabulary[i] for i in item.chosen] == [
        "Drive faster.",
        "Keep away from the other car.",
    ]
    assert item.sentences == ("Go a little more quickly.", "Stay far from the car.")
    # the sentence said takes its vocabulary sentence's place; the pair's sizes scale it
    said = grounding.directions(["Go a little more quickly."])[0]
    np.testing.assert_allclose(
        item.options[0, item.chosen[0]], said * np.abs(pairs[0, 1] - pairs[0, 0])
    )
    # a pair equal in a feature makes no sentence change that feature
    assert np.all(item.options[:, :, 2] == 0.0)


@pytest.mark.parametrize(
    "sentence, match",
    [("", "empty"), ("   ", "empty"), ("x" * 10_000, "at most"), ("ᚠᛇᚻ᛫ᛒᛦᚦ ᚠᛇᚻ", "none of its")],
)
def test_unusable_sentences_are_refused_by_name(encoder, sentence, match):
    pairs = np.stack([np.zeros((1, 4)), np.ones((1, 4))], axis=1)
    with pytest.raises(ValueError, match=f"sentences\\[0\\].*{match}"):
        driver_grounding(encoder).comparisons(pairs, [sentence])


def test_imagined_changes_and_bad_shapes():
    pairs = np.array([[[0.0, 2.0], [1.0, -1.0]]])
    np.testing.assert_allclose(imagined_changes(pairs, [[1.0, 0.0], [0.0, -1.0]]),
                               [[[1.0, 0.0], [0.0, -3.0]]])  # fmt: skip
    with pytest.raises(ValueError, match="directions"):
        imagined_changes(pairs, [[1.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="pairs"):
        imagined_changes(np.zeros((1, 3, 2)), [[1.0, 0.0]])
    with pytest.raises(ValueError, match="sentences"):
        LanguageComparison(np.zeros((2, 3, 2)), [0, 1], sentences=["only one"])
    with pytest.raises(TypeError, match="sentences"):
        LanguageComparison(np.zeros((1, 3, 2)), [0], sentences="a string")


def test_language_answers_concentrate_the_posterior_on_the_true_weights(encoder, trajectories):
    from rewardlearn.active.language_experiment import language_vs_comparisons

    _, features = trajectories
    curves = language_vs_comparisons(driver_grounding(encoder), DRIVER_LANGUAGE, features,
                                     seeds=range(6), budgets=[1, 20], kinds=("language",),
                                     n_samples=600, burn_in=200)  # fmt: skip
    first, last = curves.alignment["language"].mean(axis=0)
    assert last >= 0.55 and last > first + 0.2, curves.alignment


def test_improvement_moves_towards_what_the_person_wants(fitted, trajectories):
    steps, features = trajectories
    latents = fitted.space.trajectory_latents(steps[1200:])
    pool = features[1200:]
    rng = np.random.default_rng(0)
    start, end = [], []
    for seed in range(8):
        weights = rng.normal(size=4)
        weights /= np.linalg.norm(weights)
        curve = improvement_curve(fitted.space, latents, pool, weights, DRIVER_LANGUAGE,
                                  start=int(rng.integers(len(pool))), rng=seed)  # fmt: skip
        assert len(curve.indices) == 16 and len(curve.sentences) <= 15
        start.append(curve.normalised[0])
        end.append(curve.normalised[-1])
    assert np.mean(end) >= 0.8 and np.mean(end) > np.mean(start) + 0.2, (start, end)


def test_improve_refuses_bad_arguments():
    latents = np.eye(3)
    assert improve(latents, 0, np.array([0.0, 1.0, 0.0])) == 1
    assert improve(latents, 0, np.array([0.0, 0.0, 1.0]), candidates=5) == 2
    with pytest.raises(ValueError, match="sentence_latent"):
        improve(latents, 0, np.ones(2))
    with pytest.raises(ValueError, match="current"):
        improve(latents, 3, np.ones(3))
    with pytest.raises(TypeError, match="current"):
        improve(latents, 1.0, np.ones(3))


def test_a_neural_reward_learns_from_sentences(encoder, trajectories):
    import torch

    from rewardlearn.active.language_experiment import simulated_sentences

    _, features = trajectories
    rng = np.random.default_rng(0)
    weights = np.array([0.5, -0.6, 0.3, -0.55])
    index = rng.integers(0, len(features), size=(300, 2))
    pairs = features[index[index[:, 0] != index[:, 1]]]
    sentences = simulated_sentences(pairs, weights, DRIVER_LANGUAGE, beta=2.0, rng=1)
    said = driver_grounding(encoder).comparisons(pairs, sentences, beta=2.0)
    torch.manual_seed(0)
    model = torch.nn.Sequential(torch.nn.Linear(4, 16), torch.nn.Tanh(), torch.nn.Linear(16, 1))
    optimiser = torch.optim.Adam(model.parameters(), lr=0.02)
    imagined = torch.as_tensor(pairs[:, :1] + said.options, dtype=torch.float32)  # (m, K, 4)
    for _ in range(50):  # a few full-batch steps: the imagined trajectories are few and noisy
        loss = -said.torch_log_likelihood(model(imagined)[..., 0]) / len(pairs)
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
    with torch.no_grad():
        learned = model(torch.as_tensor(features, dtype=torch.float32))[:, 0].numpy()
    assert np.corrcoef(learned, features @ weights)[0, 1] >= 0.7

import numpy as np
import pytest

from rewardlearn.language.ranking_experiment import (
    pairwise_accuracy,
    ranking_queries,
    ranking_texts,
    selection_curve,
    split_responses,
)

K, BETA = 4, 2.0


def split(task, seed):
    """Half of each prompt's responses to train on, and the generator that drew them."""
    rng = np.random.default_rng(seed)
    return split_responses(task, rng), rng


def queries(task, mask, m, rng, size=K):
    return ranking_queries(task, mask, m, rng, size=size)


def texts(task, rows):
    return ranking_texts(task, rows)


@pytest.fixture(scope="module")
def fitted(task, encoder):
    from rewardlearn.language import TextRewardModel, rank_responses

    runs = []
    for seed in range(3):
        train, rng = split(task, seed)
        taught = rank_responses(task.reward, queries(task, train, 600, rng), BETA, rng=rng)
        held_out = rank_responses(task.reward, queries(task, ~train, 400, rng), BETA, rng=rng)
        model = TextRewardModel(encoder, random_state=seed).fit(texts(task, taught))
        runs.append((train, held_out, model, model.reward(list(task.responses))))
    return runs


def test_held_out_pairwise_accuracy_is_within_90_percent_of_the_hidden_reward(task, fitted):
    for _, held_out, _, learned in fitted:
        achieved = pairwise_accuracy(held_out, learned)
        ceiling = pairwise_accuracy(held_out, task.reward)  # the same teacher noise
        assert achieved >= 0.9 * ceiling, (achieved, ceiling)


def test_best_of_16_raises_the_true_reward_over_random_choice(task, fitted):
    gains = []
    for seed, (train, _, model, _) in enumerate(fitted):
        rng = np.random.default_rng(50 + seed)
        per_seed = []
        for drawn in queries(task, ~train, 40, rng, size=16):
            kept = drawn[model.best_of_n([task.responses[i] for i in drawn], 16)]
            per_seed.append(task.reward[kept] - task.reward[drawn].mean())  # random: the mean
        gains.append(np.mean(per_seed))
    mean, error = np.mean(gains), np.std(gains, ddof=1) / np.sqrt(len(gains))
    # the hidden reward has standard deviation about 1.7 over the responses
    assert mean - 3 * error > 1.0, (mean, error, gains)


def test_active_selection_is_no_worse_than_random(task, encoder):
    from rewardlearn.language import rank_responses

    curves = {"active": [], "random": []}
    for seed in range(3):
        train, rng = split(task, 10 + seed)
        held_out = rank_responses(task.reward, queries(task, ~train, 300, rng), BETA, rng=rng)
        start = list(rank_responses(task.reward, queries(task, train, 10, rng), BETA, rng=rng))
        for method, curve in curves.items():
            chooser = np.random.default_rng(seed)
            curve.append(selection_curve(task, encoder, train, held_out, start, method=method,
                                         rounds=4, rng=chooser, K=K, beta=BETA))  # fmt: skip
    active, random = np.mean(curves["active"]), np.mean(curves["random"])
    assert active >= random - 0.03, (active, random)


def test_rankings_with_bad_responses_are_refused_by_name(task, encoder, tokenizer_unknown_text):
    from rewardlearn.language import TextRewardModel

    model = TextRewardModel(encoder, epochs=5)
    a, b = task.responses[:2]
    bad = [
        ([[a, b, a]], r"rankings\[0\]: a ranking lists each response at most once"),
        ([[a, b], [a, "x" * 10_000]], r"rankings\[1\]\[1\]: a sentence is at most 1000"),
        ([[a, ""]], r"rankings\[0\]\[1\]: a sentence must not be empty"),
        ([[a]], r"rankings\[0\]: a ranking needs at least two responses"),
        ([], "rankings: expected at least one ranking"),
        ([[b, a], [a, tokenizer_unknown_text]], r"rankings\[1\]\[1\]: the tokenizer knows none"),
    ]
    for rankings, match in bad:
        with pytest.raises(ValueError, match=match):
            model.fit(rankings)
    with pytest.raises(TypeError, match="rankings: expected a sequence"):
        model.fit("not rankings")
    with pytest.raises(ValueError, match="not fitted"):
        TextRewardModel(encoder).reward([a])
    with pytest.raises(ValueError, match="epochs"):
        TextRewardModel(encoder, epochs=0).fit([[a, b]])


def test_best_of_n_checks_n_and_responses(task, fitted):
    model = fitted[0][2]
    responses = list(task.responses[:5])
    assert 0 <= model.best_of_n(responses, 3) < 3
    assert model.best_of_n(responses) == int(np.argmax(model.reward(responses)))
    with pytest.raises(ValueError, match=r"prompt_responses\[1\]: a sentence is at most"):
        model.best_of_n([responses[0], "y" * 10_000], 2)
    for n in (0, 6):
        with pytest.raises(ValueError, match="n: expected 1 to 5"):
            model.best_of_n(responses, n)
    with pytest.raises(ValueError, match="prompt_responses: expected at least one"):
        model.best_of_n([], 1)


def test_an_mlp_head_and_mixed_lengths_fit(task, encoder):
    from rewardlearn.language import TextRewardModel, rank_responses

    rng = np.random.default_rng(0)
    everything = np.ones(len(task.responses), bool)
    rows = texts(
        task, rank_responses(task.reward, queries(task, everything, 60, rng), BETA, rng=rng)
    )
    rows += texts(
        task, rank_responses(task.reward, queries(task, everything, 30, rng, 2), BETA, rng=rng)
    )
    model = TextRewardModel(encoder, hidden=16, n_heads=2, epochs=150, lr=0.01, random_state=0)
    samples = model.fit(rows).reward_samples(list(task.responses))
    assert samples.shape == (2, len(task.responses)) and np.all(np.isfinite(samples))
    assert np.corrcoef(samples.mean(axis=0), task.reward)[0, 1] > 0.5


def test_simulated_rankers_and_attributes():
    from rewardlearn.language import rank_responses, text_attributes

    reward = np.array([0.0, 3.0, 1.0, 2.0])
    order = rank_responses(reward, [[0, 1, 2, 3]], beta=np.inf)
    np.testing.assert_array_equal(order, [[1, 3, 2, 0]])
    with pytest.raises(ValueError, match="groups: a ranking query offers each response"):
        rank_responses(reward, [[0, 0, 1]])
    with pytest.raises(ValueError, match="beta"):
        rank_responses(reward, [[0, 1]], beta=0.0)
    length, letters, polite, jargon = text_attributes("Thanks! Please reduce latency.")
    assert (length, polite, jargon) == (0.4, 2, 1) and letters == pytest.approx(25 / 4)
    with pytest.raises(ValueError, match="text"):
        text_attributes("!!")


def test_bad_settings_found_by_fuzzing_are_refused_by_name(encoder):
    from rewardlearn.language import TextRewardModel

    rankings = [["a b", "c d", "e f"], ["c d", "a b"]]
    named = [
        ({"encoder": "abc"}, TypeError, "encoder"),  # a str has an encode method
        ({"hidden": 2**64}, ValueError, "hidden"),
        ({"n_heads": 10**30}, ValueError, "n_heads"),
        ({"lr": 1e300}, ValueError, "lr"),
        ({"weight_decay": 1e300}, ValueError, "weight_decay"),  # rewards were NaN
        ({"lr": 1e30}, ValueError, "lr"),  # diverges to non-finite weights
    ]
    for settings, error, name in named:
        with pytest.raises(error, match=name):
            TextRewardModel(**{"encoder": encoder, "epochs": 3, **settings}).fit(rankings)


def test_samples_and_rewards_that_are_not_finite_reals_are_refused_by_name():
    from rewardlearn.language import disagreement, rank_responses, select_to_rank

    samples = np.arange(8.0).reshape(2, 4)
    for bad in ("a", samples + 1j, samples > 2, [[1.0, [2.0]], [3.0, 4.0]]):
        with pytest.raises(TypeError, match="samples"):
            select_to_rank(bad, 2)
    with pytest.raises(ValueError, match="samples"):
        disagreement(samples * 1e300)  # the variance overflowed to NaN
    for bad in ([np.nan, 1.0], [[1.0, 2.0], [3.0, 4.0]], [True, False], "a", [1j, 2.0]):
        with pytest.raises((TypeError, ValueError), match="reward"):
            rank_responses(bad, [[0, 1]])
    with pytest.raises(TypeError, match="groups"):
        rank_responses([1.0, 2.0], [[0, [1]]])
    order = rank_responses([-1e300, 1e300, 0.0], [[0, 1, 2]], beta=1e300, rng=0)
    assert sorted(order[0].tolist()) == [0, 1, 2]  # no overflow warning


def test_responses_to_checks_the_prompt_index():
    from rewardlearn.language import make_text_task

    task = make_text_task(2, rng=0)
    assert len(task.responses_to(3)) == 2
    for bad in ("x", -1, 4, 1.5, True):
        with pytest.raises(ValueError, match="prompt"):
            task.responses_to(bad)  # was an empty array


def test_a_text_task_checks_its_fields():
    from dataclasses import asdict

    from rewardlearn.language import TextTask, make_text_task

    fields = asdict(make_text_task(2, rng=0))
    # found by the fuzz suite: any field was accepted as given
    bad = [
        ("prompts", (*fields["prompts"][:-1], fields["prompts"][0]), ValueError),
        ("responses", list(fields["responses"]), TypeError),
        ("prompt_of", fields["prompt_of"] + 10, ValueError),
        ("prompt_of", fields["prompt_of"] + 0.5, ValueError),
        ("features", fields["features"][:-1], ValueError),
        ("reward", fields["reward"] * np.nan, ValueError),
    ]
    for name, value, error in bad:
        with pytest.raises(error, match=name):
            TextTask(**{**fields, name: value})
    assert len(TextTask(**fields).responses_to(0)) == 2


def test_ranking_pairs_checks_k():
    from rewardlearn.language.text_reward import ranking_pairs

    assert ranking_pairs(3).tolist() == [[0, 1], [0, 2], [1, 2]]
    for bad in (2.5, "3", -1, True, None):  # found by the fuzz suite: range's unnamed errors
        with pytest.raises(TypeError, match="K"):
            ranking_pairs(bad)

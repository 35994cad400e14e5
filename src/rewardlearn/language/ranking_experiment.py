"""Measuring a text reward model on the text task: splits, ranking queries, accuracy, curves.

:func:`split_responses` keeps half of each prompt's responses for training;
:func:`ranking_queries` draws queries of K responses to one prompt; :func:`pairwise_accuracy`
is the share of a ranking's C(K, 2) pairs a score orders as the ranker did (ties count half);
:func:`selection_curve` is the active-against-random experiment of ``select_to_rank``: after
each round of rankings it refits a :class:`TextRewardModel` ensemble and asks for the next
rankings, chosen by the heads' disagreement or at random.
"""

from __future__ import annotations

import numpy as np

from rewardlearn._validation import as_float_array, as_rng, check_positive_int
from rewardlearn.language.selection import select_to_rank
from rewardlearn.language.text_task import TextTask, rank_responses

__all__ = [
    "SELECTION_METHODS",
    "pairwise_accuracy",
    "ranking_queries",
    "ranking_texts",
    "selection_curve",
    "split_responses",
]

SELECTION_METHODS = ("active", "random")


def _check_task(task) -> TextTask:
    if not isinstance(task, TextTask):
        raise TypeError(f"task: expected a TextTask, got {type(task).__name__}")
    return task


def _as_rankings(rankings, name: str = "rankings") -> np.ndarray:
    array = np.asarray(rankings)
    if array.dtype.kind not in "iu" or array.ndim != 2 or array.shape[1] < 2:
        raise ValueError(f"{name}: expected an (m, K >= 2) array of response indices")
    return array


def pairwise_accuracy(rankings, score) -> float:
    """Share of the C(K, 2) pairs of each ranking (best first) that ``score`` orders alike.

    Args:
        rankings: ``(m, K)`` response indices, best first.
        score: ``(N,)`` a score of every response; ties count half.
    """
    from rewardlearn.language.text_reward import ranking_pairs

    rankings = _as_rankings(rankings)
    score = as_float_array(score, "score", ndim=1)
    if rankings.size and (rankings.min() < 0 or rankings.max() >= len(score)):
        raise ValueError(f"rankings: expected indices into the {len(score)} scores")
    pairs = ranking_pairs(rankings.shape[1])
    winner, loser = score[rankings[:, pairs[:, 0]]], score[rankings[:, pairs[:, 1]]]
    return float(np.mean(winner > loser) + 0.5 * np.mean(winner == loser))


def split_responses(task, rng=None) -> np.ndarray:
    """``(N,)`` mask of half of each prompt's responses (drawn by ``rng``), to train on."""
    task, rng = _check_task(task), as_rng(rng)
    train = np.zeros(len(task.responses), bool)
    for prompt in range(len(task.prompts)):
        idx = task.responses_to(prompt)
        train[rng.choice(idx, len(idx) // 2, replace=False)] = True
    return train


def ranking_queries(task, mask, m: int, rng=None, size: int = 4) -> np.ndarray:
    """``(m, size)`` queries, each ``size`` responses of one random prompt among ``mask``.

    Raises:
        ValueError: If a prompt has fewer than ``size`` responses in ``mask``.
    """
    task, rng = _check_task(task), as_rng(rng)
    mask = np.asarray(mask)
    if mask.dtype != bool or mask.shape != (len(task.responses),):
        raise ValueError(f"mask: expected {len(task.responses)} booleans, one per response")
    m, size = check_positive_int(m, "m"), check_positive_int(size, "size")
    prompts = rng.integers(len(task.prompts), size=m)
    rows = []
    for prompt in prompts:
        members = np.flatnonzero(mask & (task.prompt_of == prompt))
        if len(members) < size:
            raise ValueError(f"size: prompt {prompt} has only {len(members)} responses in mask")
        rows.append(rng.choice(members, size, replace=False))
    return np.array(rows)


def ranking_texts(task, rows) -> list[list[str]]:
    """The response texts of index rows ``(m, K)``, as :meth:`TextRewardModel.fit` takes."""
    task, rows = _check_task(task), _as_rankings(rows, "rows")
    if rows.size and (rows.min() < 0 or rows.max() >= len(task.responses)):
        raise ValueError(f"rows: expected indices into the {len(task.responses)} responses")
    return [[task.responses[i] for i in row] for row in rows]


def selection_curve(
    task, encoder, train, held, start, *, method: str, rounds: int, rng=None, K: int = 4,
    beta: float = 2.0, n_heads: int = 5, epochs: int = 200, per_round: int = 10,
    pool_size: int = 12,
) -> list[float]:  # fmt: skip
    """Held-out pairwise accuracy after each round of rankings asked by ``method``.

    Each round fits an ensemble of ``n_heads`` heads to the rankings so far, records its
    accuracy on ``held``, then asks for ``per_round`` more rankings of K responses, each
    picked from a pool of ``pool_size`` training responses to one prompt: by the heads'
    disagreement (``"active"``, :func:`select_to_rank`) or at random (``"random"``).

    Args:
        task: The text task.
        encoder: The sentence encoder the reward model runs on.
        train: ``(N,)`` mask of the responses queries may show.
        held: ``(m, K')`` held-out rankings the accuracy is measured on.
        start: ``(m0, K)`` rankings known before the first round.
        method: ``"active"`` or ``"random"``.
        rounds: Rounds (accuracies returned).
        rng: Seed or generator for the pools, the picks and the rankers.
        K: Responses per asked ranking.
        beta: The simulated rankers' rationality.
        n_heads: Heads of each fitted :class:`TextRewardModel`.
        epochs: Its training epochs.
        per_round: Rankings asked per round.
        pool_size: Responses each asked ranking is picked from.
    """
    from rewardlearn.language.text_reward import TextRewardModel

    if method not in SELECTION_METHODS:
        raise ValueError(f"method: expected one of {SELECTION_METHODS}, got {method!r}")
    task, rng = _check_task(task), as_rng(rng)
    rounds = check_positive_int(rounds, "rounds")
    held = _as_rankings(held, "held")
    asked, curve = list(_as_rankings(start, "start")), []
    for round_ in range(rounds):
        model = TextRewardModel(encoder, n_heads=n_heads, epochs=epochs, random_state=round_)
        model.fit(ranking_texts(task, asked))
        curve.append(pairwise_accuracy(held, model.reward(list(task.responses))))
        picked = []
        for pool in ranking_queries(task, train, per_round, rng, size=pool_size):
            if method == "active":
                samples = model.reward_samples([task.responses[i] for i in pool])
                picked.append(pool[select_to_rank(samples, K, rng=rng)])
            else:
                picked.append(rng.choice(pool, K, replace=False))
        asked += list(rank_responses(task.reward, np.array(picked), beta, rng=rng))
    return curve

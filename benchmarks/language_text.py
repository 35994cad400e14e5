"""Reward models over text: encoding speed, accuracy against the hidden reward, best-of-16.

Three figures, on the synthetic text task of :mod:`rewardlearn.language.text_task` (four
prompts, ``--per-prompt`` responses each, half of each prompt's responses held out):

- encoding: distinct sentences per second of the packaged all-MiniLM-L6-v2 on this CPU
  (``--sentences`` sentences assembled from the task's templates, a fresh encoder, no cache);
- accuracy: the pairwise accuracy of :class:`~rewardlearn.language.TextRewardModel`
  (linear head, ``--rankings`` K = 4 rankings of training responses) on 400 held-out rankings
  of held-out responses, against the hidden reward's accuracy on the same noisy rankings
  (rankers Boltzmann-rational with beta = 2), mean over seeds;
- best-of-16: the true reward of the response the learned reward keeps among 16 held-out
  responses to a prompt, minus the mean of the 16 (what a random choice gets on average),
  mean over seeds with its standard error;
- active against random selection of the K responses to rank (5 bootstrap heads, pools of
  12, 10 rankings to start and 10 more each round), held-out accuracy per round.

Measured on two shared CPU cores (torch threads 2, another job running), with
``python benchmarks/language_text.py``:

    encode 10,000 sentences: 51.3 s, 195 sentences/s
    accuracy on held-out rankings: learned 0.833, hidden reward 0.894, ratio 0.932
        (min 0.919) over 10 seeds
    best-of-16 gain in true reward over random choice: 2.79 +- 0.06 (standard error; the
        reward's standard deviation is 1.71)
    active selection, accuracy per round of 10 rankings: [0.722 0.742 0.757 0.769 0.768]
    random selection, accuracy per round of 10 rankings: [0.722 0.741 0.736 0.756 0.759]

Disagreement-based selection is no better than random here within the noise of five seeds.

Run: python benchmarks/language_text.py [--sentences 10000] [--seeds 10] [--threads 2]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from rewardlearn.language import (
    SentenceEncoder,
    TextRewardModel,
    make_text_task,
    rank_responses,
)
from rewardlearn.language.ranking_experiment import (
    pairwise_accuracy,
    ranking_queries,
    ranking_texts,
    selection_curve,
    split_responses,
)

K, BETA = 4, 2.0


def sentences(n: int, task, rng: np.random.Generator) -> list[str]:
    """Distinct sentences, n of them, each two or three of the task's template sentences."""
    pieces = sorted({s.strip() + "." for r in task.responses for s in r.split(".") if s.strip()})
    made: set[str] = set()
    while len(made) < n:
        k = int(rng.integers(2, 4))
        made.add(" ".join(pieces[i] for i in rng.choice(len(pieces), k, replace=False)))
    return sorted(made)


def queries(task, mask, m, rng, size=K) -> np.ndarray:
    return ranking_queries(task, mask, m, rng, size=size)


def learned_reward(task, encoder, n_rankings: int, seed: int):
    rng = np.random.default_rng(seed)
    train = split_responses(task, rng)
    taught = rank_responses(task.reward, queries(task, train, n_rankings, rng), BETA, rng=rng)
    held = rank_responses(task.reward, queries(task, ~train, 400, rng), BETA, rng=rng)
    model = TextRewardModel(encoder, random_state=seed).fit(ranking_texts(task, taught))
    reward = model.reward(list(task.responses))
    gains = []
    for drawn in queries(task, ~train, 100, rng, size=16):
        kept = drawn[model.best_of_n([task.responses[i] for i in drawn], 16)]
        gains.append(task.reward[kept] - task.reward[drawn].mean())
    return (
        pairwise_accuracy(held, reward),
        pairwise_accuracy(held, task.reward),
        float(np.mean(gains)),
    )


def active_curves(task, encoder, seed: int, rounds: int = 5) -> dict[str, list[float]]:
    rng = np.random.default_rng(1000 + seed)
    train = split_responses(task, rng)
    held = rank_responses(task.reward, queries(task, ~train, 300, rng), BETA, rng=rng)
    start = list(rank_responses(task.reward, queries(task, train, 10, rng), BETA, rng=rng))
    curves = {}
    for method in ("active", "random"):
        curves[method] = selection_curve(task, encoder, train, held, start, method=method,
                                         rounds=rounds, rng=np.random.default_rng(seed), K=K,
                                         beta=BETA)  # fmt: skip
    return curves


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sentences", type=int, default=10_000)
    parser.add_argument("--per-prompt", type=int, default=120)
    parser.add_argument("--rankings", type=int, default=600)
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    task = make_text_task(args.per_prompt, rng=0)

    batch = sentences(args.sentences, task, np.random.default_rng(0))
    timed = SentenceEncoder()
    timed.encode(["warm up"])  # loading the model is not timed
    start = time.perf_counter()
    timed.encode(batch)
    elapsed = time.perf_counter() - start
    print(
        f"encode {len(batch):,} sentences: {elapsed:.1f} s, {len(batch) / elapsed:.0f} sentences/s"
    )

    encoder = SentenceEncoder()
    encoder.encode(list(task.responses))
    runs = np.array([learned_reward(task, encoder, args.rankings, s) for s in range(args.seeds)])
    learned, ceiling, gains = runs.T
    print("per seed (learned, hidden, gain):", np.round(runs, 3).tolist())
    ratio = learned / ceiling
    print(
        f"accuracy on held-out rankings: learned {learned.mean():.3f}, hidden reward "
        f"{ceiling.mean():.3f}, ratio {ratio.mean():.3f} (min {ratio.min():.3f})"
        f" over {len(runs)} seeds"
    )
    error = gains.std(ddof=1) / np.sqrt(len(gains)) if len(gains) > 1 else float("nan")
    print(
        f"best-of-16 gain in true reward over random choice: {gains.mean():.2f} +- {error:.2f} "
        f"(standard error; the reward's standard deviation is {task.reward.std():.2f})"
    )
    curves = [active_curves(task, encoder, s) for s in range(min(args.seeds, 5))]
    for method in ("active", "random"):
        mean = np.mean([c[method] for c in curves], axis=0)
        print(f"{method:>6} selection, accuracy per round of 10 rankings:", np.round(mean, 3))


if __name__ == "__main__":
    main()

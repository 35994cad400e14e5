"""Comparative language feedback (Yang et al., CoRL 2024): alignment, rewards, improvement, speed.

Sections (``--sections``, all by default):

- alignment: the latent space of :func:`~rewardlearn.language.fit_language_space` trained on
  2,000 trajectories (training wording only), measured by
  :func:`~rewardlearn.language.alignment_accuracy` on 2,000 pairs of 1,000 held-out
  trajectories in training, held-out and hard wording (target >= 0.80 on held-out pairs and
  paraphrases; the paper reports 0.849 on Robosuite and 0.829 on Meta-World). Baseline in the
  same run: each test sentence gets the meaning of its nearest training paraphrase in raw
  MiniLM embeddings, and that meaning's sign of the pair's true feature difference is taken
  (it reads the true features, so it measures the wording only). Driver and Reacher-v5.
- rewards: :func:`~rewardlearn.active.language_experiment.language_vs_comparisons` with the
  shipped Driver grounding, alignment of the posterior mean with the true weights (mean and
  standard error over seeds) for language, comparisons and both.
- improvement: :func:`~rewardlearn.language.improvement_curve` over 20 runs (random unit
  weights and start, pool the 1,000 held-out Driver trajectories), normalised true reward per
  iteration, beside a random choice of the next trajectory.
- throughput: sentences/s of a cold encoder, trajectory pairs/s of the latent space, and
  sentences/s of grounding into LanguageComparison answers with a warm cache.

``--write-grounding PATH`` refits the Driver grounding as in the alignment section, saves it
there and prints how far its vocabulary directions are from the shipped one's.

Measured on two shared CPU cores (torch threads 1), the full run in 275 s:

    alignment, held-out pairs and paraphrases: Driver 0.901 (nearest paraphrase 0.800),
        Reacher 0.971 (0.889); hard wording: Driver 0.456 (0.532), Reacher 0.718 (0.452)
    reward learning, 20 answers: language 0.772 +- 0.050, comparisons 0.760 +- 0.060,
        both 0.848 +- 0.035 (language trails comparisons at 2 to 5 answers)
    improvement: 0.526 at the start, 0.852 after 5, 0.956 after 15 (random choice 0.484)
    encode 81 sentences/s (cold); 8,215 trajectory pairs/s; ground 104,001 sentences/s
    the refitted Driver grounding equals the shipped one (max difference 0)

Run: python benchmarks/language_feedback.py [--sections alignment rewards improvement
throughput] [--tasks driver reacher] [--seeds 10] [--threads 1] [--quick]
[--write-grounding PATH]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from rewardlearn.language import (
    DRIVER_LANGUAGE,
    REACHER_LANGUAGE,
    SentenceEncoder,
    alignment_accuracy,
    driver_grounding,
    driver_trajectories,
    fit_language_space,
    improvement_curve,
    language_pairs,
)

SECTIONS = ("alignment", "rewards", "improvement", "throughput")
SPLITS = ("train", "heldout", "hard")
TARGET = 0.80
PAPER = "paper: 0.849 Robosuite, 0.829 Meta-World"
PREFIXES = ("", "Please, ", "Now ", "Next time, ", "This time, ", "OK, ")
SUFFIXES = ("", " Thanks.", " Please.", " Next time.", " Right now.", " A bit.")


class Sizes:
    """Sizes of a run: the full benchmark or a ``--quick`` smoke run."""

    def __init__(self, quick: bool):
        self.train, self.test = (500, 300) if quick else (2000, 1000)
        self.fit = {"n_pairs": 2000, "epochs": 4} if quick else {}
        self.pairs = 500 if quick else 2000
        self.budgets = [1, 5, 20] if quick else list(range(1, 21))
        self.runs = 5 if quick else 20
        self.sentences = 1000 if quick else 10_000


def trajectories(task: str, n: int):
    if task == "driver":
        _, steps, features = driver_trajectories(n, rng=0)
        return DRIVER_LANGUAGE, steps, features
    from rewardlearn.language.reacher_data import reacher_trajectories

    steps, features = reacher_trajectories(n, rng=0)
    return REACHER_LANGUAGE, steps, features


def fit(task: str, sizes: Sizes, encoder, cache: dict):
    """The task's fitted language space, trained once per run (with its data and time)."""
    if task not in cache:
        start = time.perf_counter()
        words, steps, features = trajectories(task, sizes.train + sizes.test)
        made = time.perf_counter() - start
        start = time.perf_counter()
        fitted = fit_language_space(words, steps[: sizes.train], features[: sizes.train],
                                    encoder=encoder, random_state=0, **sizes.fit)  # fmt: skip
        cache[task] = (words, steps, features, fitted, made, time.perf_counter() - start)
    return cache[task]


def nearest_paraphrase(words, fitted, features, encoder, n_pairs: int, split: str):
    """The accuracy of the nearest-training-paraphrase classifier on alignment's pairs."""
    data = language_pairs(features, words, n_pairs, np.random.default_rng(1), split=split,
                          scale=fitted.scale)  # fmt: skip
    train = [(text, i, s) for i, s in words.meanings for text in words.paraphrases(i, s)]
    bank = encoder.encode([text for text, _, _ in train])
    meanings = np.array([(i, s) for _, i, s in train])
    guess = meanings[np.argmax(encoder.encode(data.sentences) @ bank.T, axis=1)]
    change = features[data.pairs[:, 1]] - features[data.pairs[:, 0]]
    correct = guess[:, 1] * change[np.arange(len(change)), guess[:, 0]] > 0
    result = {"all": float(correct.mean())}
    for i, name in enumerate(words.feature_names):
        if np.any(data.meanings[:, 0] == i):
            result[name] = float(correct[data.meanings[:, 0] == i].mean())
    return result


def alignment_section(args, sizes: Sizes, encoder, cache: dict) -> None:
    print("\n== latent alignment (held-out pairs; share of pairs the sentence's side is picked)")
    for task in args.tasks:
        try:
            words, steps, features, fitted, made, seconds = fit(task, sizes, encoder, cache)
        except ImportError as error:
            print(f"{task}: skipped ({error})")
            continue
        test = slice(sizes.train, None)
        print(f"\n{task}: {len(steps):,} trajectories made in {made:.1f} s; trained on "
              f"{sizes.train:,} in {seconds:.1f} s; {sizes.pairs:,} test pairs of "
              f"{len(steps) - sizes.train:,} held-out trajectories, both orders")  # fmt: skip
        names = ("all", *words.feature_names)
        print(f"  {'split':<9}{'method':<22}" + "".join(f"{name[:18]:>20}" for name in names))
        for split in SPLITS:
            ours = alignment_accuracy(fitted, words, steps[test], features[test],
                                      n_pairs=sizes.pairs, split=split, rng=1)  # fmt: skip
            base = nearest_paraphrase(words, fitted, features[test], encoder, sizes.pairs, split)
            for method, result in (("latent space", ours), ("nearest paraphrase*", base)):
                cells = "".join(f"{result.get(name, float('nan')):>20.3f}" for name in names)
                print(f"  {split:<9}{method:<22}{cells}")
        print(f"  target: >= {TARGET:.2f} overall on heldout ({PAPER})")
    print("  * baseline reads the pair's true features; latent space reads only the steps")


def rewards_section(args, sizes: Sizes, encoder, cache: dict) -> None:
    from rewardlearn.active.language_experiment import language_vs_comparisons

    _, _, features, *_ = fit("driver", sizes, encoder, cache)
    seeds = range(args.seeds)
    start = time.perf_counter()
    curves = language_vs_comparisons(driver_grounding(encoder), DRIVER_LANGUAGE,
                                     features[sizes.train :], seeds=seeds,
                                     budgets=sizes.budgets)  # fmt: skip
    seconds = time.perf_counter() - start
    print(f"\n== reward learning on Driver: alignment of the posterior mean with the true "
          f"weights, mean +- s.e. over {len(seeds)} seeds ({seconds:.0f} s)")  # fmt: skip
    kinds = tuple(curves.alignment)
    print(f"  {'answers':>7}" + "".join(f"{kind:>18}" for kind in kinds))
    for column, n in enumerate(curves.budgets.tolist()):
        if n not in (1, 2, 3, 5, 10, 15, 20):
            continue
        cells = ""
        for kind in kinds:
            values = curves.alignment[kind][:, column]
            error = values.std(ddof=1) / np.sqrt(len(values)) if len(values) > 1 else np.nan
            cells += f"{values.mean():>11.3f} +- {error:.3f}"
        print(f"  {n:>7}{cells}")


def improvement_section(args, sizes: Sizes, encoder, cache: dict) -> None:
    _, steps, features, fitted, *_ = fit("driver", sizes, encoder, cache)
    latents = fitted.space.trajectory_latents(steps[sizes.train :])
    pool = features[sizes.train :]
    rng = np.random.default_rng(0)
    ours, chance = [], []
    start = time.perf_counter()
    for run in range(sizes.runs):
        weights = rng.normal(size=DRIVER_LANGUAGE.n_features)
        weights /= np.linalg.norm(weights)
        first = int(rng.integers(len(pool)))
        curve = improvement_curve(fitted.space, latents, pool, weights, DRIVER_LANGUAGE,
                                  start=first, iterations=15, rng=run)  # fmt: skip
        ours.append(curve.normalised)
        rewards = pool @ weights
        walk = np.concatenate([[first], rng.integers(len(pool), size=15)])
        chance.append((rewards[walk] - rewards.min()) / (rewards.max() - rewards.min()))
    seconds = time.perf_counter() - start
    print(
        f"\n== trajectory improvement on Driver: normalised true reward (pool worst 0, best 1)"
        f", mean +- s.e. over {sizes.runs} runs, pool of {len(pool):,} ({seconds:.1f} s)"
    )
    print("  paper: most of the optimum reached within 15 iterations")  # fmt: skip
    print(f"  {'iteration':>9}{'language':>18}{'random choice':>18}")
    for row, (a, b) in enumerate(zip(np.array(ours).T, np.array(chance).T, strict=True)):
        error = [x.std(ddof=1) / np.sqrt(len(x)) for x in (a, b)]
        print(f"  {row:>9}{a.mean():>11.3f} +- {error[0]:.3f}{b.mean():>11.3f} +- {error[1]:.3f}")


def distinct_sentences(n: int) -> list[str]:
    """Distinct sentences, n of them: training paraphrases of Driver with prefixes and suffixes."""
    base = [text for i, s in DRIVER_LANGUAGE.meanings for text in DRIVER_LANGUAGE.paraphrases(i, s)]
    made = [p + (t[0].lower() + t[1:] if p else t) + s for s in SUFFIXES for p in PREFIXES
            for t in base]  # fmt: skip
    made = list(dict.fromkeys(made))
    if len(made) < n:
        raise ValueError(f"only {len(made)} distinct sentences can be made, asked for {n}")
    return made[:n]


def throughput_section(args, sizes: Sizes, encoder, cache: dict) -> None:
    print("\n== throughput")
    sentences = distinct_sentences(sizes.sentences)
    cold = SentenceEncoder()
    cold.encode(["Warm up the model."])  # loading the model is not timed
    start = time.perf_counter()
    cold.encode(sentences)
    seconds = time.perf_counter() - start
    print(f"  encode {len(sentences):,} distinct sentences (cold cache): {seconds:.1f} s, "
          f"{len(sentences) / seconds:,.0f} sentences/s")  # fmt: skip
    *_, fitted, _, _ = fit("driver", sizes, encoder, cache)
    kept, fitted.space.encoder = fitted.space.encoder, cold  # its cache holds the sentences
    n = 2 * len(sentences)
    _, steps, features = driver_trajectories(n, rng=2)
    pairs = np.arange(n).reshape(-1, 2)
    start = time.perf_counter()
    latents = fitted.space.trajectory_latents(steps)
    fitted.space.scores(latents, pairs, sentences)
    seconds = time.perf_counter() - start
    fitted.space.encoder = kept
    print(f"  latent space: {len(pairs):,} trajectory pairs ({n:,} trajectories) encoded and "
          f"scored: {seconds * 1e3:.0f} ms, {len(pairs) / seconds:,.0f} pairs/s, "
          f"{seconds * 1e3 * 10_000 / len(pairs):.0f} ms per 10,000 pairs")  # fmt: skip
    grounding = driver_grounding(cold)
    grounding.vocabulary_directions()
    start = time.perf_counter()
    answers = grounding.comparisons(features[pairs], sentences)
    seconds = time.perf_counter() - start
    print(
        f"  grounding {len(answers.chosen):,} sentences into LanguageComparison answers "
        f"(warm cache): {seconds * 1e3:.0f} ms, {len(sentences) / seconds:,.0f} sentences/s"
    )


def write_grounding(path: str, sizes: Sizes, encoder, cache: dict) -> None:
    *_, fitted, _, seconds = fit("driver", sizes, encoder, cache)
    fitted.grounding.save(path)
    shipped = driver_grounding(encoder).vocabulary_directions()
    difference = np.abs(fitted.grounding.vocabulary_directions() - shipped).max()
    print(f"\n== grounding written to {path} (fitted in {seconds:.1f} s); max |difference| of "
          f"its vocabulary directions from the shipped one's: {difference:.2e}")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sections", nargs="+", choices=SECTIONS, default=list(SECTIONS))
    parser.add_argument("--tasks", nargs="+", choices=("driver", "reacher"),
                        default=["driver", "reacher"])  # fmt: skip
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--quick", action="store_true", help="small sizes for a smoke run")
    parser.add_argument("--write-grounding", metavar="PATH")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    sizes = Sizes(args.quick)
    encoder, cache = SentenceEncoder(), {}
    begin = time.perf_counter()
    sections = {"alignment": alignment_section, "rewards": rewards_section,
                "improvement": improvement_section, "throughput": throughput_section}  # fmt: skip
    for name in SECTIONS:
        if name in args.sections:
            sections[name](args, sizes, encoder, cache)
    if args.write_grounding:
        write_grounding(args.write_grounding, sizes, encoder, cache)
    print(f"\ntotal {time.perf_counter() - begin:.0f} s (torch threads {args.threads})")


if __name__ == "__main__":
    main()

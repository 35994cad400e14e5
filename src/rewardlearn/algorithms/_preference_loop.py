"""The pieces of one round of deep RL from human preferences (Christiano et al. 2017).

Segments from the current policy, candidate pairs scored by an acquisition function with
the reward ensemble's members as samples, answers from a teacher, and the label schedule.
Imports torch and the rewards package, so it is loaded only by ``PreferenceRL.fit``.
"""

from __future__ import annotations

import numpy as np
import torch

from rewardlearn.active.acquisition import ACQUISITIONS
from rewardlearn.feedback.choices import Comparison
from rewardlearn.feedback.weak_comparisons import WeakComparison
from rewardlearn.rewards.ensemble import RewardEnsemble
from rewardlearn.rewards.preference import segment_returns
from rewardlearn.rewards.segments import Segments

LABEL_SCHEDULES = ("constant", "decreasing")


def labels_per_round(n_labels: int, n_rounds: int, schedule) -> np.ndarray:
    """``(n_rounds,)`` labels asked in each round, summing to ``n_labels``.

    ``"constant"`` spreads them evenly; ``"decreasing"`` asks in proportion to
    ``1 / (round + 1)``, front-loading labels while the policy changes fastest (Christiano
    et al. decrease the label rate in proportion to ``1 / T``); a sequence gives the
    fractions per round directly.
    """
    if isinstance(schedule, str):
        if schedule == "constant":
            weights = np.ones(n_rounds)
        elif schedule == "decreasing":
            weights = 1.0 / np.arange(1, n_rounds + 1)
        else:
            raise ValueError(
                f"label_schedule: expected one of {LABEL_SCHEDULES} or a sequence of "
                f"{n_rounds} fractions, got {schedule!r}"
            )
    else:
        try:
            weights = np.asarray(schedule, dtype=float)
        except (TypeError, ValueError):
            raise TypeError(
                f"label_schedule: expected a name or fractions, got {schedule!r}"
            ) from None
        if weights.shape != (n_rounds,) or not np.all(np.isfinite(weights)) or weights.min() < 0:
            raise ValueError(
                f"label_schedule: expected {n_rounds} non-negative fractions (one per round), "
                f"got {schedule!r}"
            )
        if weights.sum() <= 0:
            raise ValueError("label_schedule: the fractions sum to zero")
    exact = n_labels * weights / weights.sum()
    counts = np.floor(exact).astype(int)
    counts[np.argsort(counts - exact)[: n_labels - counts.sum()]] += 1
    return counts


def member_returns(model, segments: Segments) -> np.ndarray:
    """``(n, K)`` each ensemble member's return of each segment (K = 1 for one model)."""
    members = list(model.members) if isinstance(model, RewardEnsemble) else [model]
    model.eval()
    with torch.no_grad():
        return np.stack([segment_returns(m, segments).double().numpy() for m in members], 1)


def select_pairs(model, segments: Segments, n_pairs: int, pool_size: int, selection, rng):
    """``(n_pairs, 2)`` segment index pairs: the best of ``pool_size`` random candidates.

    The candidates are scored by ``ACQUISITIONS[selection]`` on a Bradley-Terry comparison
    whose options hold the members' returns, with the identity as the weight samples: each
    member is one sample of the reward, so ``"disagreement"`` is the spread of the members'
    predicted preference probabilities (Christiano et al.'s ensemble disagreement).
    """
    n = len(segments)
    first = rng.integers(n, size=pool_size)
    second = (first + rng.integers(1, n, size=pool_size)) % n
    candidates = np.stack([first, second], axis=1)
    if selection == "random" or n_pairs >= pool_size:
        return candidates[rng.permutation(pool_size)[:n_pairs]]
    returns = member_returns(model, segments)  # (n, K)
    query = Comparison(returns[candidates])  # (pool, 2, K)
    samples = np.eye(returns.shape[1])
    scores = ACQUISITIONS[selection](query, samples, rng=rng)
    return candidates[np.argsort(-scores, kind="stable")[:n_pairs]]


def _check_answered(answered, m: int):
    if not isinstance(answered, (Comparison, WeakComparison)) or answered.chosen is None:
        raise TypeError("teacher: expected it to return an answered Comparison or WeakComparison")
    if len(answered.chosen) != m:
        raise ValueError(f"teacher: expected {m} answers, got {len(answered.chosen)}")
    return answered


def _answered_pairs(result, pairs: np.ndarray):
    """``(pairs kept, answers or None)`` from what ``compare_segments`` returned."""
    if hasattr(result, "skipped") and hasattr(result, "feedback"):  # B-Pref: some skipped
        skipped = np.asarray(result.skipped, dtype=bool)
        if skipped.shape != (len(pairs),):
            raise ValueError(
                f"teacher: expected {len(pairs)} skipped flags, got shape {skipped.shape}"
            )
        kept = pairs[~skipped]
        if not len(kept):
            return kept, None
        return kept, _check_answered(result.feedback, len(kept))
    return pairs, _check_answered(result, len(pairs))


def ask_teacher(teacher, segments: Segments, pairs: np.ndarray, *, model: str, beta: float, key):
    """The teacher's answers, with the segments' true returns as options.

    A teacher with ``compare_segments(segments, pairs, key=)`` sees the segments themselves
    (a person watching their frames, :class:`rewardlearn.teachers.BPrefTeacher` reading
    their true rewards) and may answer "about equal" with a :class:`WeakComparison` or skip
    pairs (a result with ``feedback`` and ``skipped``); one with ``compare(returns,
    model=, beta=)`` or ``answer(Comparison)`` sees only the true returns. ``key`` names
    the batch, the same when an interrupted run asks it again.

    Returns:
        ``(pairs, answers)``: the pairs answered ``(m', 2)`` and their answers, None when
        every pair was skipped.
    """
    if hasattr(teacher, "compare_segments"):
        pairs, answered = _answered_pairs(teacher.compare_segments(segments, pairs, key=key), pairs)
        if answered is None:
            return pairs, None
    elif hasattr(teacher, "compare"):
        true_returns = segments.true_returns()[pairs]
        answered = _check_answered(
            teacher.compare(true_returns, model=model, beta=beta), len(pairs)
        )
    else:
        true_returns = segments.true_returns()[pairs]
        question = Comparison(true_returns[..., None], model=model)
        answered = _check_answered(teacher.answer(question), len(pairs))
    options = (
        segments.true_returns()[pairs][..., None]
        if segments.true_rewards is not None
        else np.zeros((*pairs.shape, 1), dtype=float)
    )
    if isinstance(answered, WeakComparison):
        return pairs, WeakComparison(options, answered.chosen, beta=beta, tie=answered.tie)
    return pairs, Comparison(options, answered.chosen, beta=beta, model=model)

"""Learning a reward model from comparisons and rankings of segments.

The loss is the feedback module's own likelihood: a label is a
:class:`~rewardlearn.feedback.Comparison` (or ``WeakComparison``, ``Ranking``) over
segments, and its ``torch_log_likelihood(returns)`` is given the model's summed rewards of
the segments compared, ``(m, K)``. With a Bradley-Terry comparison this is the loss of
Christiano et al. (2017), ``-sum log sigmoid(beta (R(a) - R(b)))``. Members of a
:class:`~rewardlearn.rewards.ensemble.RewardEnsemble` are each fitted to their own
bootstrap resample of the labels.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import torch

from rewardlearn._validation import as_rng, check_positive_int
from rewardlearn.feedback.choices import Choice, Comparison
from rewardlearn.rewards.ensemble import RewardEnsemble
from rewardlearn.rewards.networks import RewardModel
from rewardlearn.rewards.segments import Segments

__all__ = [
    "SegmentFeedback",
    "preference_log_likelihood",
    "segment_comparisons",
    "segment_returns",
    "train_reward_model",
]


def _check_segments(segments) -> Segments:
    if not isinstance(segments, Segments):
        raise TypeError(f"segments: expected Segments, got {type(segments).__name__}")
    return segments


def segment_returns(model: RewardModel, segments: Segments) -> torch.Tensor:
    """``(n,)`` the model's rewards summed over each segment's valid steps (with gradient).

    The model runs in whatever mode it is in (training mode updates input statistics).
    """
    if not isinstance(model, RewardModel):
        raise TypeError(f"model: expected a reward model, got {type(model).__name__}")
    segments = _check_segments(segments)
    n, T = len(segments), segments.length

    def flat(value):
        return torch.as_tensor(value.reshape(n * T, *value.shape[2:]))

    rewards = model(
        flat(segments.obs), flat(segments.acts), flat(segments.next_obs), flat(segments.dones)
    )
    valid = torch.as_tensor(segments.valid, dtype=rewards.dtype)
    return (rewards.reshape(n, T) * valid).sum(dim=1)


@dataclass(frozen=True, eq=False)
class SegmentFeedback:
    """Answers about segments: which segments each query showed, and the feedback item.

    Args:
        indices: ``(m, K)`` segment indices of the options of each of the m answers.
        feedback: A choice-type feedback item (``Comparison``, ``WeakComparison``,
            ``Ranking``, ``Choice``) with ``(m, K, d)`` options and answers; only its answers,
            ``beta`` and model enter the loss.

    Raises:
        ValueError: If ``indices`` is not ``(m, K)`` of non-negative integers matching the
            feedback's options, or the feedback is unanswered.
    """

    indices: np.ndarray
    feedback: Choice

    def __post_init__(self) -> None:
        if not isinstance(self.feedback, Choice):
            raise TypeError(
                f"feedback: expected a Comparison, WeakComparison, Ranking or Choice, got "
                f"{type(self.feedback).__name__}"
            )
        if self.feedback.chosen is None:
            raise ValueError("feedback: expected answered queries, got chosen=None")
        indices = np.asarray(self.indices)
        if indices.dtype.kind not in "iu" or indices.shape != self.feedback.options.shape[:2]:
            raise ValueError(
                f"indices: expected integers of shape {self.feedback.options.shape[:2]} "
                f"(answers, options), got {indices.dtype} of shape {indices.shape}"
            )
        if indices.size and indices.min() < 0:
            raise ValueError(f"indices: segment {int(indices.min())} does not exist")
        object.__setattr__(self, "indices", indices.astype(np.int64))

    def __len__(self) -> int:
        return len(self.indices)

    def subset(self, rows) -> SegmentFeedback:
        """The answers at ``rows``."""
        rows = np.asarray(rows)
        item = replace(
            self.feedback, options=self.feedback.options[rows], chosen=self.feedback.chosen[rows]
        )
        return SegmentFeedback(self.indices[rows], item)

    @staticmethod
    def concatenate(parts) -> SegmentFeedback:
        """The answers of several :class:`SegmentFeedback` of one feedback type and model."""
        parts = list(parts)
        if not parts:
            raise ValueError("parts: expected at least one SegmentFeedback")
        item = type(parts[0].feedback).pooled([p.feedback for p in parts])
        return SegmentFeedback(np.concatenate([p.indices for p in parts]), item)


def segment_comparisons(
    pairs, chosen, *, true_returns=None, beta: float = 1.0, model: str = "bradley_terry"
) -> SegmentFeedback:
    """Comparisons of segment pairs as a :class:`SegmentFeedback` of a ``Comparison``.

    Args:
        pairs: ``(m, 2)`` segment indices.
        chosen: ``(m,)`` 0 where the first segment was preferred, 1 where the second was.
        true_returns: ``(n,)`` true segment returns, stored as the options' one feature (the
            quantity a simulated teacher judged); zeros when None.
        beta: The rationality the learner assumes.
        model: ``"bradley_terry"`` or ``"thurstone"``.
    """
    pairs = np.asarray(pairs)
    if pairs.ndim != 2 or pairs.shape[1] != 2 or pairs.dtype.kind not in "iu":
        raise ValueError(
            f"pairs: expected integer segment indices of shape (m, 2), got {pairs.shape}"
        )
    if true_returns is None:
        options = np.zeros((len(pairs), 2, 1))
    else:
        returns = np.asarray(true_returns, dtype=float)
        if pairs.size and pairs.max() >= len(returns):
            raise ValueError(
                f"pairs: segment {int(pairs.max())} does not exist ({len(returns)} returns)"
            )
        options = returns[pairs][..., None]
    return SegmentFeedback(pairs, Comparison(options, chosen, beta=beta, model=model))


def _check_labels(labels, n_segments: int) -> SegmentFeedback:
    if isinstance(labels, (list, tuple)):
        labels = SegmentFeedback.concatenate(labels)
    if not isinstance(labels, SegmentFeedback):
        raise TypeError(f"labels: expected SegmentFeedback, got {type(labels).__name__}")
    if len(labels) and labels.indices.max() >= n_segments:
        raise ValueError(
            f"labels: segment {int(labels.indices.max())} does not exist (there are "
            f"{n_segments} segments)"
        )
    return labels


def preference_log_likelihood(model: RewardModel, segments: Segments, labels) -> torch.Tensor:
    """The feedback's log-likelihood under ``model``'s segment returns (scalar, with gradient).

    Only the segments the labels name are evaluated.

    Raises:
        ValueError: For a label naming a segment that does not exist.
    """
    segments = _check_segments(segments)
    labels = _check_labels(labels, len(segments))
    used, inverse = np.unique(labels.indices, return_inverse=True)
    returns = segment_returns(model, segments.subset(used))
    compared = returns[torch.as_tensor(inverse.reshape(labels.indices.shape))]
    return labels.feedback.torch_log_likelihood(compared)


class _FlatSegments:
    """The segments' arrays as tensors, built once for many gradient steps."""

    def __init__(self, segments: Segments) -> None:
        self.arrays = [
            torch.as_tensor(np.ascontiguousarray(value))
            for value in (segments.obs, segments.acts, segments.next_obs, segments.dones)
        ]
        self.valid = torch.as_tensor(segments.valid)

    def returns(self, model: RewardModel, rows=None) -> torch.Tensor:
        """Summed rewards of every segment, or of the segments ``rows`` in that order."""
        arrays, valid = self.arrays, self.valid
        if rows is not None:
            index = torch.as_tensor(rows)
            arrays, valid = [a[index] for a in arrays], valid[index]
        n, T = valid.shape
        rewards = model(*(a.reshape(n * T, *a.shape[2:]) for a in arrays)).reshape(n, T)
        return (rewards * valid.to(rewards.dtype)).sum(dim=1)


def _step(member, optimiser, flat, batch, *, whole: bool) -> float:
    """One Adam step on the answers ``batch``; evaluates only their segments unless whole.

    Steps of one shape reuse the kernels torch prepared for it; a first step of a new shape
    costs several times more.
    """
    if whole:
        compared = flat.returns(member)[torch.as_tensor(batch.indices)]
    else:  # a segment in two answers is evaluated twice: every step has the same shapes
        compared = flat.returns(member, batch.indices.ravel()).reshape(batch.indices.shape)
    loss = -batch.feedback.torch_log_likelihood(compared) / len(batch)
    optimiser.zero_grad()
    loss.backward()
    optimiser.step()
    return float(loss.detach())


def _fit_member(member, flat, labels, rows, *, epochs, steps, batch_size, lr, weight_decay, rng):
    optimiser = torch.optim.Adam(member.parameters(), lr=lr, weight_decay=weight_decay)
    member.train()
    full = batch_size >= len(rows) and np.array_equal(np.sort(rows), np.arange(len(labels)))
    losses = []
    whole = batch_size >= len(rows)  # every step sees all the member's answers
    if steps is not None:  # each step on a fresh draw of batch_size of the member's answers
        for _ in range(steps):
            chosen = rng.permutation(rows) if whole else rng.choice(rows, batch_size, False)
            batch = labels if full else labels.subset(chosen)
            losses.append(_step(member, optimiser, flat, batch, whole=whole))
        member.eval()
        return losses
    for _ in range(epochs):
        order = rng.permutation(rows)
        total = 0.0
        for start in range(0, len(order), batch_size):
            batch = labels if full else labels.subset(order[start : start + batch_size])
            total += _step(member, optimiser, flat, batch, whole=whole) * len(batch)
        losses.append(total / len(order))
    member.eval()
    return losses


def train_reward_model(
    model: RewardModel,
    segments: Segments,
    labels,
    *,
    epochs: int = 20,
    steps: int | None = None,
    batch_size: int = 64,
    lr: float = 1e-3,
    weight_decay: float = 0.0,
    bootstrap: bool = True,
    rng=None,
) -> list[list[float]]:
    """Fit ``model`` by maximum likelihood of the labels (Christiano et al. 2017).

    Args:
        model: A reward model; an ensemble's members are fitted one by one, each to a
            bootstrap resample of the answers when ``bootstrap``.
        segments: The segments the labels refer to.
        labels: A :class:`SegmentFeedback` (or a list of them, of one feedback type).
        epochs: Passes over the answers, in minibatches of ``batch_size``.
        steps: Gradient steps instead of passes (None: ``epochs`` passes): each step on
            ``batch_size`` answers drawn afresh, without replacement, from the member's
            answers (all of them when they are no more), so that the work of a step does
            not grow with the answers.
        batch_size: Answers per gradient step.
        lr: Adam learning rate.
        weight_decay: Adam's L2 penalty.
        bootstrap: Resample the answers for each ensemble member.
        rng: Seed or generator of the resampling and minibatch order.

    A step evaluates the model on the segments its answers compare; with ``batch_size`` at
    least the number of answers and no resampling, each epoch (or step) is one full-batch
    step over all the segments.

    Returns:
        Per member, the mean loss (negative log-likelihood per answer) of each epoch, or of
        each step with ``steps``. The model is left in eval mode.
    """
    if not isinstance(model, RewardModel):
        raise TypeError(f"model: expected a reward model, got {type(model).__name__}")
    segments = _check_segments(segments)
    labels = _check_labels(labels, len(segments))
    if len(labels) == 0:
        raise ValueError("labels: expected at least one answer")
    epochs = check_positive_int(epochs, "epochs")
    if steps is not None:
        steps = check_positive_int(steps, "steps")
    batch_size = check_positive_int(batch_size, "batch_size")
    for name, value in (("lr", lr), ("weight_decay", weight_decay)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or value < 0:
            raise ValueError(f"{name}: expected a non-negative number, got {value!r}")
    if not isinstance(bootstrap, (bool, np.bool_)):
        raise TypeError(f"bootstrap: expected True or False, got {bootstrap!r}")
    generator = as_rng(rng)
    members = list(model.members) if isinstance(model, RewardEnsemble) else [model]
    m = len(labels)
    flat = _FlatSegments(segments)
    history = []
    for member in members:
        rows = generator.integers(m, size=m) if bootstrap and len(members) > 1 else np.arange(m)
        history.append(
            _fit_member(
                member,
                flat,
                labels,
                rows,
                epochs=epochs,
                steps=steps,
                batch_size=batch_size,
                lr=float(lr),
                weight_decay=float(weight_decay),
                rng=generator,
            )
        )
    model.eval()
    return history

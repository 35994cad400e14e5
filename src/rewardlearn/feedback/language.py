"""Comparative language as a reward-rational choice: the sentence said among those one could say.

A person shown trajectories A and B says how B should differ from A ("drive faster"). After
Yang et al. (CoRL 2024, "Trajectory improvement and reward learning from comparative
language feedback"), a sentence u grounds to an *imagined* trajectory: A changed the way u
describes, by as much as the pair differs. With ``delta(u)`` the sentence's direction in
feature space (unit length, from a learned grounding such as
:class:`rewardlearn.language.SentenceGrounding`) and ``Phi_B - Phi_A`` the pair's feature
difference, the imagined change is

    c(u) = delta(u) * |Phi_B - Phi_A|        (element-wise),

and the person said u among the candidate sentences U with probability

    P(u | w) = exp(beta w . c(u)) / sum_{u' in U} exp(beta w . c(u')),

the choice family of :class:`~rewardlearn.feedback.Choice` whose options are the imagined
changes (the shared ``w . Phi_A`` cancels). A sentence about a feature the two trajectories
share therefore tells little, and one about a feature where they differ much tells more.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from rewardlearn._validation import as_float_array
from rewardlearn.feedback.choices import Choice
from rewardlearn.feedback.records import Field

__all__ = ["LanguageComparison", "imagined_changes"]


def imagined_changes(pairs, directions) -> np.ndarray:
    """``(m, K, d)`` the change each of K sentences asks of each of m pairs.

    Args:
        pairs: ``(m, 2, d)`` features of trajectories A and B of each pair (or ``(2, d)``).
        directions: ``(K, d)`` the candidate sentences' feature-space directions, shared by
            every pair, or ``(m, K, d)``, one set per pair.

    Returns:
        ``directions * |Phi_B - Phi_A|``, element-wise, with the pair axis first.
    """
    pairs = as_float_array(pairs, "pairs", ndim=(2, 3))
    pairs = pairs[None] if pairs.ndim == 2 else pairs
    if pairs.shape[1] != 2:
        raise ValueError(f"pairs: expected shape (m, 2, d), got {pairs.shape}")
    directions = as_float_array(directions, "directions", ndim=(2, 3))
    d = pairs.shape[2]
    if directions.shape[-1] != d or (directions.ndim == 3 and len(directions) != len(pairs)):
        raise ValueError(
            f"directions: expected (K, {d}) or ({len(pairs)}, K, {d}), got {directions.shape}"
        )
    size = np.abs(pairs[:, 1] - pairs[:, 0])[:, None, :]
    shared = directions[None] if directions.ndim == 2 else directions
    return shared * size


def _as_sentences(sentences, m: int):
    if sentences is None:
        return None
    if isinstance(sentences, (str, bytes)) or not isinstance(sentences, Sequence):
        raise TypeError(
            f"sentences: expected a sequence of {m} strings, got {type(sentences).__name__}"
        )
    checked = tuple(sentences)
    if len(checked) != m or not all(isinstance(text, str) for text in checked):
        raise ValueError(f"sentences: expected {m} strings, one per answer")
    return checked


@dataclass(frozen=True, eq=False)
class LanguageComparison(Choice):
    """Sentences said about pairs of trajectories, each a choice among the candidate sentences.

    Build items from pairs and sentence directions with :meth:`from_pairs`; the options
    are the imagined changes of the module's formula. A neural reward learns from the same
    answers through :meth:`torch_log_likelihood`, given ``returns[j, k]`` its reward of the
    imagined features ``Phi_A + options[j, k]``.

    Args:
        options: ``(m, K, d)`` imagined change ``c(u)`` of each of K candidate sentences for
            each of m answers (or ``(K, d)``).
        chosen: ``(m,)`` index of the sentence said in each answer; None for a query not yet
            answered.
        beta: Rationality.
        sentences: The m sentences as said (kept with the record; the likelihood reads
            only ``options`` and ``chosen``), or None.
    """

    sentences: tuple[str, ...] | None = None

    record_fields = (
        *Choice.record_fields,
        Field("sentences", optional=True),
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "sentences", _as_sentences(self.sentences, len(self.options)))

    @classmethod
    def from_pairs(cls, pairs, directions, chosen=None, *, beta: float = 1.0, sentences=None):
        """Items whose options are :func:`imagined_changes` of ``pairs`` and ``directions``.

        Args:
            pairs: ``(m, 2, d)`` features of A and B.
            directions: ``(K, d)`` or ``(m, K, d)`` candidate sentences' directions.
            chosen: ``(m,)`` the sentence said about each pair, or None.
            beta: Rationality.
            sentences: The m sentences as said, or None.
        """
        options = imagined_changes(pairs, directions)
        return cls(options, chosen, beta=beta, sentences=sentences)

    @classmethod
    def pooled(cls, items: Sequence[LanguageComparison]) -> LanguageComparison:
        """The answers of ``items`` as one item; sentences kept where every item has them."""
        said = [item.sentences for item in items]
        return replace(
            items[0],
            options=np.concatenate([item.options for item in items]),
            chosen=np.concatenate([item.chosen for item in items]),
            sentences=None if any(text is None for text in said) else sum(said, ()),
        )

    def answered(self, chosen) -> LanguageComparison:
        """The same candidate sentences with these answers (their text unknown)."""
        return replace(self, chosen=chosen, sentences=None)

"""Choosing queries from a pool, and the ask-answer-update loop."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from rewardlearn._validation import as_rng
from rewardlearn.active.acquisition import ACQUISITIONS
from rewardlearn.feedback.choices import Choice
from rewardlearn.inference.belief import SampleBelief

__all__ = ["ActiveLearner", "score", "select"]


def _acquisition(name: str):
    try:
        return ACQUISITIONS[name]
    except KeyError:
        raise ValueError(
            f"acquisition: unknown {name!r}; expected one of {', '.join(ACQUISITIONS)}"
        ) from None


def score(candidates: Choice, belief: SampleBelief | np.ndarray, acquisition: str, *, rng=None):
    """Scores ``(m,)`` of every candidate query under a belief (or raw samples ``(n, d)``)."""
    samples = belief.samples if isinstance(belief, SampleBelief) else np.asarray(belief)
    function = _acquisition(acquisition)
    if acquisition in ("random", "thompson"):
        return function(candidates, samples, rng=rng)
    return function(candidates, samples)


def select(
    candidates: Choice, belief, acquisition: str = "mutual_information", *, rng=None
) -> tuple[int, Choice]:
    """The best query of the pool by exhaustive search.

    Returns:
        Its index in the pool and the query itself (one unanswered question).
    """
    scores = score(candidates, belief, acquisition, rng=rng)
    best = int(np.argmax(scores))
    return best, replace(candidates, options=candidates.options[best : best + 1], chosen=None)


@dataclass
class ActiveLearner:
    """Ask, answer, update: active reward learning over a pool of candidate queries.

    Attributes:
        belief: The current belief (replaced after every answer).
        candidates: The pool of unanswered queries.
        acquisition: Name of the acquisition function.
        teacher: Anything with ``answer(query)``: a simulated teacher or a person.
        asked: Pool indices asked so far (not asked again).
        answers: The answered queries, in order.
    """

    belief: SampleBelief
    candidates: Choice
    acquisition: str = "mutual_information"
    teacher: object = None
    rng: object = None
    asked: list = field(default_factory=list)
    answers: list = field(default_factory=list)

    def __post_init__(self) -> None:
        _acquisition(self.acquisition)
        self.rng = as_rng(self.rng)

    def step(self) -> Choice:
        """Select the best query not yet asked, ask it, and update the belief.

        Returns:
            The answered query.
        """
        scores = score(self.candidates, self.belief, self.acquisition, rng=self.rng)
        scores[self.asked] = -np.inf
        if not np.isfinite(scores).any():
            raise ValueError("candidates: every query in the pool has been asked")
        best = int(np.argmax(scores))
        query = replace(
            self.candidates, options=self.candidates.options[best : best + 1], chosen=None
        )
        answer = self.teacher.answer(query)
        self.asked.append(best)
        self.answers.append(answer)
        self.belief = self.belief.update(answer, rng=self.rng)
        return answer

"""Choosing queries from a pool, and the ask-answer-update loop."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from rewardlearn._validation import as_float_array, as_rng
from rewardlearn.active.acquisition import ACQUISITIONS, _check_query
from rewardlearn.feedback.base import Feedback
from rewardlearn.feedback.choices import Choice
from rewardlearn.inference.protocol import Belief

__all__ = ["ActiveLearner", "acquisition_function", "score", "select"]


def acquisition_function(name: str):
    """The registered acquisition function called ``name``, else ``ValueError`` naming it."""
    if not isinstance(name, str) or name not in ACQUISITIONS:
        raise ValueError(
            f"acquisition: unknown {name!r}; expected one of {', '.join(ACQUISITIONS)}"
        )
    return ACQUISITIONS[name]


def _belief_samples(belief, candidates: Choice) -> np.ndarray:
    """The ``(n, d)`` samples of a belief or of a raw array.

    Any :class:`~rewardlearn.inference.Belief` works: only ``samples`` is read.
    """
    n_features = candidates.n_features
    samples = getattr(belief, "samples", belief)
    expected = (
        f"belief: expected a belief (an object with samples (n, d), such as a SampleBelief "
        f"or a ParticleBelief) or an (n, d) array of samples, got {type(belief).__name__}"
    )
    if samples is None or isinstance(samples, (str, bytes, dict)):
        raise TypeError(expected)
    try:
        samples = as_float_array(samples, "belief", ndim=2)
    except TypeError:
        raise TypeError(expected) from None
    if samples.shape[1] != n_features or len(samples) == 0:
        raise ValueError(
            f"belief: expected at least one sample of {n_features} weights (the queries' "
            f"features), got samples of shape {samples.shape}"
        )
    peak = float(np.abs(samples).max())
    if not peak <= candidates._weight_limit:
        raise ValueError(
            f"belief: samples as large as {peak:.3g} take the answer probabilities of these "
            f"candidates (their beta and features) beyond the floating-point range; expected "
            f"magnitudes up to {candidates._weight_limit:.3g}"
        )
    return samples


def score(candidates: Choice, belief: Belief | np.ndarray, acquisition: str, *, rng=None):
    """Scores ``(m,)`` of every candidate query under a belief (or raw samples ``(n, d)``).

    Args:
        candidates: The pool of unanswered queries (any choice-type feedback).
        belief: A belief (any :class:`~rewardlearn.inference.Belief`, such as a
            :class:`~rewardlearn.inference.SampleBelief` or a
            :class:`~rewardlearn.inference.ParticleBelief`) or samples ``(n, d)``, n >= 1.
        acquisition: A name from :data:`rewardlearn.active.ACQUISITIONS`.
        rng: Seed or Generator, passed to the acquisition (those that draw, such as
            ``random`` and ``thompson``, use it); checked whichever acquisition is used.

    Raises:
        TypeError: If the candidates are not a pool of choice queries, the belief has no
            samples or ``rng`` is not None, an int seed, a SeedSequence or a Generator.
        ValueError: If the belief's samples do not match the pool, the acquisition is
            unknown or the seed is negative.
    """
    _check_query(candidates, "candidates")
    samples = _belief_samples(belief, candidates)
    function = acquisition_function(acquisition)
    return function(candidates, samples, rng=as_rng(rng))


def select(
    candidates: Choice,
    belief: Belief | np.ndarray,
    acquisition: str = "mutual_information",
    *,
    rng=None,
) -> tuple[int, Choice]:
    """The best query of the pool by exhaustive search.

    Returns:
        Its index in the pool and the query itself (one unanswered question).

    Raises:
        ValueError: If the pool is empty, the belief has no samples or the acquisition is
            unknown.
    """
    scores = score(candidates, belief, acquisition, rng=rng)
    if len(scores) == 0:
        raise ValueError("candidates: the pool is empty; expected at least one query")
    best = int(np.argmax(scores))
    return best, replace(candidates, options=candidates.options[best : best + 1], chosen=None)


@dataclass
class ActiveLearner:
    """Ask, answer, update: active reward learning over a pool of candidate queries.

    Attributes:
        belief: The current belief, any :class:`~rewardlearn.inference.Belief` (replaced
            by ``belief.update(answer, rng=rng)`` after every answer).
        candidates: The pool of unanswered queries.
        acquisition: Name of the acquisition function.
        teacher: Anything with ``answer(query)``: a simulated teacher or a person.
        rng: Seed or Generator (random and Thompson scores, belief updates).
        asked: Pool indices asked so far (not asked again).
        answers: The answered queries, in order.

    Raises:
        TypeError: If the belief has no ``samples`` and ``update``, the candidates are not
            a pool of choice queries or the teacher has no callable ``answer``.
        ValueError: If the pool is empty, the belief's samples do not match it, the
            acquisition is unknown or ``asked`` holds an index outside the pool.
    """

    belief: Belief
    candidates: Choice
    acquisition: str = "mutual_information"
    teacher: object = None
    rng: object = None
    asked: list = field(default_factory=list)
    answers: list = field(default_factory=list)

    def __post_init__(self) -> None:
        if not callable(getattr(self.belief, "update", None)):
            raise TypeError(
                f"belief: expected a belief (an object with samples (n, d) and "
                f"update(more_feedback, *, rng)), got {type(self.belief).__name__}"
            )
        _check_query(self.candidates, "candidates")
        _belief_samples(self.belief, self.candidates)
        if self.candidates.n_answers == 0:
            raise ValueError("candidates: the pool is empty; expected at least one query")
        acquisition_function(self.acquisition)
        if not callable(getattr(self.teacher, "answer", None)):
            raise TypeError(
                f"teacher: expected an object with a callable answer(query), got "
                f"{type(self.teacher).__name__}"
            )
        self.rng = as_rng(self.rng)
        for name in ("asked", "answers"):
            if not isinstance(getattr(self, name), list):
                raise TypeError(
                    f"{name}: expected a list, got {type(getattr(self, name)).__name__}"
                )
        m = self.candidates.n_answers
        for index in self.asked:
            if isinstance(index, bool) or not isinstance(index, (int, np.integer)):
                raise ValueError(f"asked: expected pool indices in [0, {m}), got {index!r}")
            if not 0 <= index < m:
                raise ValueError(f"asked: expected pool indices in [0, {m}), got {index}")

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
        if not isinstance(answer, Feedback):
            raise TypeError(
                f"teacher: answer(query) returned {type(answer).__name__}, expected feedback"
            )
        self.asked.append(best)
        self.answers.append(answer)
        self.belief = self.belief.update(answer, rng=self.rng)
        return answer

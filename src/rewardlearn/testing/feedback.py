"""``check_feedback``: a feedback type keeps the contracts inference, saving and pooling need.

Each check raises ``AssertionError`` naming the type and the contract it broke:

- it is registered under its name, so that saved records find it again;
- ``choice_log_probabilities`` sums to one over each choice set;
- ``log_likelihood`` is the (weighted) log-probability of the answers ``answer_indices``
  names, vectorised over a batch of weights exactly as a loop over single weights, and of
  shape ``(0,)`` for an empty ``(0, d)`` batch;
- a save and load round trip gives the same type and the same log-likelihood;
- pooling two copies gives twice the log-likelihood, and pooling with a variant that
  differs in one scalar record field (a cut point, a rationality, a horizon) leaves the
  summed log-likelihood unchanged: a pool key that forgets a field fails here;
- a simulated teacher's answer to the item as a query (where a teacher answers the type)
  is a valid answer.
"""

from __future__ import annotations

import tempfile
from numbers import Integral, Real
from pathlib import Path

import numpy as np
from scipy.special import logsumexp

from rewardlearn._validation import as_rng
from rewardlearn.feedback.base import Feedback, feedback_types

__all__ = ["check_feedback"]

_BATCH = 5
_RTOL = 1e-6
"""Relative tolerance: planners iterate to a tolerance, batched and alone alike."""


def _fail(item: Feedback, contract: str, detail: str) -> None:
    raise AssertionError(f"{type(item).__name__}: {contract}: {detail}")


def _close(item: Feedback, actual, expected, contract: str) -> None:
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    if actual.shape != expected.shape:
        _fail(item, contract, f"shape {actual.shape}, expected {expected.shape}")
    scale = 1.0 + np.abs(expected)
    if not np.all(np.abs(actual - expected) <= _RTOL * scale):
        _fail(item, contract, f"got {actual}, expected {expected}")


def _sample_weights(item: Feedback, rng: np.random.Generator) -> np.ndarray:
    """``(n, d)`` distinct weights within the item's bound (and at most 1 in magnitude)."""
    W = rng.normal(size=(_BATCH, item.n_features))
    bound = min(1.0, 0.5 * float(getattr(item, "_weight_limit", 1.0)))
    return W * (bound / max(float(np.abs(W).max()), 1e-300))


def _total(feedback, W) -> np.ndarray:
    return sum(np.asarray(item.log_likelihood(W), float) for item in feedback)


def _check_registered(item: Feedback) -> None:
    name = type(item).__name__
    if feedback_types().get(name) is not type(item):
        _fail(item, "registered by name", f"feedback_types() has no {name} (or another one)")


def _check_vectorised(item: Feedback, W: np.ndarray) -> np.ndarray:
    batch = item.log_likelihood(W)
    if not isinstance(batch, np.ndarray) or batch.shape != (len(W),):
        _fail(item, "log_likelihood of (n, d) W is (n,)", f"got {batch!r}")
    single = []
    for w in W:
        value = item.log_likelihood(w)
        if not isinstance(value, (float, np.floating)):
            _fail(item, "log_likelihood of (d,) W is a float", f"got {value!r}")
        single.append(value)
    if not np.all(np.isfinite(batch)):
        _fail(item, "log_likelihood is finite within the weight bound", f"got {batch}")
    _close(item, batch, single, "log_likelihood vectorised over W equals a loop over its rows")
    return batch


def _check_choice_probabilities(item: Feedback, W: np.ndarray, batch: np.ndarray) -> None:
    table = np.asarray(item.choice_log_probabilities(W))
    if table.ndim != 3 or table.shape[0] != len(W):
        _fail(item, "choice_log_probabilities is (n, m, C)", f"got shape {table.shape}")
    _close(item, logsumexp(table, axis=-1), np.zeros(table.shape[:2]),
           "choice probabilities sum to 1 over each choice set")  # fmt: skip
    try:
        index, weight = item.answer_indices()
    except NotImplementedError as error:
        _fail(item, "answer_indices names the answers given", str(error))
    index, weight = np.asarray(index), np.asarray(weight, float)
    m = table.shape[1]
    if index.shape != (m,) or weight.shape != (m,) or index.dtype.kind not in "iu":
        _fail(item, "answer_indices gives (m,) indices and (m,) weights",
              f"got {index.shape} and {weight.shape} for {m} choice sets")  # fmt: skip
    if m and (index.min() < 0 or index.max() >= table.shape[2]):
        _fail(item, "answer_indices lie in the choice set", f"got {index}")
    picked = np.take_along_axis(table, index[None, :, None], axis=2)[..., 0] @ weight
    _close(item, batch, picked, "log_likelihood is the log-probability of the answers given")


def _check_empty(item: Feedback) -> None:
    empty = np.zeros((0, item.n_features))
    value = item.log_likelihood(empty)
    if not isinstance(value, np.ndarray) or value.shape != (0,):
        _fail(item, "log_likelihood of a (0, d) batch has shape (0,)", f"got {value!r}")
    table = np.asarray(item.choice_log_probabilities(empty))
    if table.ndim != 3 or table.shape[0] != 0:
        _fail(item, "choice_log_probabilities of a (0, d) batch is (0, m, C)",
              f"got shape {table.shape}")  # fmt: skip


def _round_trip(item: Feedback, mdp, feedback=None) -> list[Feedback]:
    from rewardlearn.feedback.io import feedback_to_text, load_feedback

    try:
        text = feedback_to_text([item] if feedback is None else feedback)
    except (TypeError, ValueError) as error:
        _fail(item, "saved as a record", str(error))
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "feedback.jsonl"
        path.write_text(text, encoding="utf-8")
        try:
            return load_feedback(path, mdp=mdp)
        except (TypeError, ValueError) as error:
            _fail(item, "loaded from its record", str(error))


def _check_round_trip(item: Feedback, W: np.ndarray, batch: np.ndarray, mdp) -> None:
    loaded = _round_trip(item, mdp)
    if len(loaded) != 1 or type(loaded[0]) is not type(item):
        _fail(item, "a round trip gives the same type", f"got {loaded!r}")
    contract = "a save and load round trip keeps the log-likelihood (is every field recorded?)"
    _close(item, loaded[0].log_likelihood(W), batch, contract)


def _variants(item: Feedback, mdp):
    """Items rebuilt from the record with one scalar field changed (where that is valid)."""
    record = item.to_record()
    for field in item.record_fields or ():
        value = record.get(field.name)
        if isinstance(value, bool) or not isinstance(value, Real):
            continue
        changes = (value + 1, value - 1) if isinstance(value, Integral) else (value * 1.5 + 0.25,)
        for change in changes:
            try:
                yield field.name, type(item).from_record({**record, field.name: change}, mdp)
            except (TypeError, ValueError):
                continue


def _check_pooling(item: Feedback, W: np.ndarray, batch: np.ndarray, mdp) -> None:
    from rewardlearn.inference.particles import pool_feedback

    pooled = pool_feedback([item, item])
    if item.pool_key() is not None and len(pooled) != 1:
        _fail(item, "two copies of equal pool key pool into one item", f"got {len(pooled)}")
    _close(item, _total(pooled, W), 2 * batch, "pooling two copies doubles the log-likelihood")
    for name, variant in _variants(item, mdp):
        expected = batch + variant.log_likelihood(W)
        _close(item, _total(pool_feedback([item, variant]), W), expected,
               f"pooling with an item of another {name!r} keeps the summed log-likelihood "
               f"(is {name!r} in pool_fields?)")  # fmt: skip


def _check_teacher(item: Feedback, W: np.ndarray, rng: np.random.Generator) -> None:
    from rewardlearn.teachers import BoltzmannTeacher

    teacher = BoltzmannTeacher(W[0], beta=item.beta, rng=rng)
    try:
        answered = teacher.answer(item)
    except TypeError as error:
        if str(error).startswith("query:"):  # no simulated teacher answers this type
            return
        raise
    if type(answered) is not type(item):
        _fail(item, "a teacher's answer is of the query's type", f"got {type(answered)}")
    table = np.asarray(answered.choice_log_probabilities(W))
    index, _ = answered.answer_indices()
    if np.asarray(index).shape != (table.shape[1],) or not (
        np.all(index >= 0) and np.all(index < table.shape[2])
    ):
        _fail(item, "a teacher's answer lies in the choice set", f"got {index}")
    value = answered.log_likelihood(W)
    if not np.all(np.isfinite(value)):
        _fail(item, "a teacher's answer has a finite log-likelihood", f"got {value}")


def check_feedback(item, *, mdp=None, rng=0) -> None:
    """Check that a feedback item's type keeps the contracts the library relies on.

    Args:
        item: An answered feedback item of the type to check.
        mdp: The MDP to load its record with; defaults to the item's ``mdp`` attribute.
        rng: Seed or generator for the weights and the teacher's draws.

    Raises:
        TypeError: If ``item`` is not a feedback item.
        AssertionError: Naming the type and the contract it broke.
    """
    if not isinstance(item, Feedback):
        raise TypeError(f"item: expected a feedback item, got {type(item).__name__}")
    if getattr(item, "chosen", 0) is None:
        raise ValueError("item: expected an answered item, got an unanswered query")
    generator = as_rng(rng)
    mdp = getattr(item, "mdp", None) if mdp is None else mdp
    W = _sample_weights(item, generator)
    _check_registered(item)
    batch = _check_vectorised(item, W)
    _check_choice_probabilities(item, W, batch)
    _check_empty(item)
    _check_round_trip(item, W, batch, mdp)
    _check_pooling(item, W, batch, mdp)
    _check_teacher(item, W, generator)

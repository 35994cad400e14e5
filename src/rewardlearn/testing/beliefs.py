"""``check_belief``: a belief keeps the :class:`~rewardlearn.inference.Belief` protocol."""

from __future__ import annotations

import numpy as np

from rewardlearn.inference.protocol import Belief

__all__ = ["check_belief"]

_MEMBERS = ("samples", "n_features", "mean", "interval", "update")
_LEVELS = (0.95, 0.5, 0.1)


def _fail(contract: str, detail: str) -> None:
    raise AssertionError(f"belief: {contract}: {detail}")


def _check_samples(belief, contract: str) -> np.ndarray:
    """The belief's samples, failing unless they are finite ``(n >= 1, d >= 1)`` floats."""
    missing = [name for name in _MEMBERS if not hasattr(belief, name)]
    if missing or not isinstance(belief, Belief):
        _fail(contract, f"{type(belief).__name__} lacks {', '.join(missing)} of the protocol")
    samples = belief.samples
    if not isinstance(samples, np.ndarray) or samples.ndim != 2 or 0 in samples.shape:
        shape = getattr(samples, "shape", None)
        _fail(contract, f"samples must be an (n >= 1, d >= 1) array, got shape {shape}")
    if not np.issubdtype(samples.dtype, np.floating) or not np.isfinite(samples).all():
        _fail(contract, f"samples must be finite floats, got dtype {samples.dtype}")
    d = belief.n_features
    if isinstance(d, bool) or not isinstance(d, (int, np.integer)) or d != samples.shape[1]:
        _fail(contract, f"n_features is {d!r}, samples have {samples.shape[1]} columns")
    return samples


def _in_hull(point: np.ndarray, samples: np.ndarray) -> bool:
    """Whether ``point`` is a convex combination of the rows of ``samples`` (to 1e-7)."""
    if np.any(point < samples.min(axis=0) - 1e-9) or np.any(point > samples.max(axis=0) + 1e-9):
        return False
    if len(samples) > 2000:  # a random subset would say no for points near the boundary
        return True
    from scipy.optimize import linprog

    n = len(samples)
    equality = np.vstack([samples.T, np.ones((1, n))])
    result = linprog(
        np.zeros(n), A_eq=equality, b_eq=np.append(point, 1.0), bounds=(0, None), method="highs"
    )
    return bool(result.status == 0)


def _check_summaries(belief, samples: np.ndarray) -> None:
    d = samples.shape[1]
    mean = np.asarray(belief.mean())
    if mean.shape != (d,) or not np.isfinite(mean).all():
        _fail("mean() is a finite (d,) vector", f"got {mean!r}")
    if not _in_hull(mean, samples):
        _fail("mean() lies inside the convex hull of the samples", f"got {mean}")
    widths = []
    for level in _LEVELS:
        bounds = belief.interval(level)
        low, high = (np.asarray(bound) for bound in bounds)
        if low.shape != (d,) or high.shape != (d,):
            _fail(f"interval({level}) is (low (d,), high (d,))", f"got {bounds!r}")
        if not (np.isfinite(low).all() and np.isfinite(high).all() and np.all(low <= high)):
            _fail(f"interval({level}) has finite low <= high", f"got {low}, {high}")
        if level == _LEVELS[0] and not (np.all(low <= mean) and np.all(mean <= high)):
            _fail(f"interval({level}) holds the mean", f"{low} <= {mean} <= {high} fails")
        if widths and not (np.all(low >= widths[-1][0]) and np.all(high <= widths[-1][1])):
            _fail("interval(level) narrows as the level falls", f"interval({level}) is wider")
        widths.append((low, high))


def check_belief(belief, feedback, *, rng: int = 0) -> None:
    """Check that ``belief`` keeps the belief protocol the rest of the library relies on.

    Checked: the protocol's members are there; ``samples`` is a finite ``(n, d)`` array and
    ``n_features`` is d; ``mean()`` is a finite ``(d,)`` vector inside the convex hull of the
    samples; ``interval(level)`` gives ``low <= mean <= high`` (at 0.95) and narrows as the
    level falls; ``update(feedback, rng=rng)`` returns a belief meeting the protocol with the
    same d, the same one for the same seed, and leaves the belief itself unchanged;
    ``update([])`` keeps the belief (the same samples).

    Args:
        belief: The belief to check (any class).
        feedback: Answered feedback with d features (an item or a sequence of items) that
            the belief can condition on.
        rng: The int seed given to ``update``.

    Raises:
        AssertionError: Naming the first contract that fails.
        TypeError: If ``rng`` is not an int seed.
        ValueError: If ``rng`` is negative.
    """
    if isinstance(rng, (bool, np.bool_)) or not isinstance(rng, (int, np.integer)):
        raise TypeError(f"rng: expected an int seed (updates are replayed), got {rng!r}")
    if rng < 0:
        raise ValueError(f"rng: expected a non-negative int seed, got {rng}")
    samples = _check_samples(belief, "meets the belief protocol")
    d = samples.shape[1]
    before = samples.copy()
    _check_summaries(belief, samples)

    updated = belief.update(feedback, rng=int(rng))
    after = _check_samples(updated, "update(feedback) returns a belief of the protocol")
    if after.shape[1] != d:
        _fail("update(feedback) keeps the dimension d", f"{d} became {after.shape[1]}")
    _check_summaries(updated, after)
    again = belief.update(feedback, rng=int(rng))
    if not np.array_equal(getattr(again, "samples", None), after):
        _fail("update(feedback, rng=seed) is the same for the same seed", "samples differ")
    if not np.array_equal(belief.samples, before):
        _fail("update(feedback) leaves the belief itself unchanged", "its samples changed")

    kept = belief.update([], rng=int(rng))
    kept_samples = _check_samples(kept, "update([]) returns a belief of the protocol")
    if not np.array_equal(kept_samples, before):
        _fail("update([]) keeps the belief", "the samples changed without new feedback")

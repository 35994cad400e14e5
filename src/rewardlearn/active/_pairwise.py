"""Mutual information of many pairs, in cache-sized blocks on two threads.

``I = H(mean_w P_w) - mean_w H(P_w)`` (Houlsby et al. 2011) of a pair depends on the
weights only through its margin ``x = beta (phi_A - phi_B) . w``: the fast paths of
:func:`rewardlearn.active.mutual_information` for Bradley-Terry pairs, where
``P_w(A) = sigmoid(x)``, and for pairs that may be answered "about equal" (Davidson 1970),
where the answers' utilities are ``x / 2``, ``-x / 2`` and ``log(nu)`` relative to their mean.
"""

from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np

try:  # optional: holds BLAS to one thread while blocks of a pool run in threads
    from threadpoolctl import threadpool_limits
except ImportError:  # pragma: no cover
    threadpool_limits = None

_CACHE_CHUNK = 262_144
"""Entries of one block of margins (2 MB per buffer)."""

_KEPT, _KEPT_ENTRIES = threading.local(), 4_000_000  # at most 32 MB of floats per thread


def _workspace(n: int, width: int, count: int) -> list[np.ndarray]:
    """``count`` float buffers ``(n, width)`` and a boolean one, kept by this thread.

    Fresh buffers of a megabyte or more come from new pages, and touching them first costs
    more than the arithmetic of a web answer's pool; kept, they are reused by every later
    call of the thread that needs no more. (Their contents never carry over: every entry is
    written before it is read.)
    """
    size = n * width
    if count * size > _KEPT_ENTRIES:  # too large to hold on to
        return [np.empty((n, width)) for _ in range(count)] + [np.empty((n, width), bool)]
    floats, flags = getattr(_KEPT, "floats", None), getattr(_KEPT, "flags", None)
    if floats is None or floats.shape[0] < count or floats.shape[1] < size:
        shape = (count, size) if floats is None else np.maximum(floats.shape, (count, size))
        floats = _KEPT.floats = np.empty(tuple(shape))
    if flags is None or flags.size < size:
        flags = _KEPT.flags = np.empty(size, bool)
    return [floats[i, :size].reshape(n, width) for i in range(count)] + [
        flags[:size].reshape(n, width)
    ]


def entropy(p: np.ndarray, axis: int = -1) -> np.ndarray:
    """Entropy in nats of the distributions along ``axis`` of ``p``, with 0 log 0 = 0."""
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = np.where(p > 0, p * np.log(p), 0.0)
    return -terms.sum(axis=axis)


def _binary_terms(margins: np.ndarray, buffers=None) -> tuple[np.ndarray, np.ndarray]:
    """Mean over samples of ``P(first)`` and of the binary entropy, for BT margins ``(n, k)``.

    With ``a = |x|``, ``q = sigmoid(a)``: ``H(sigmoid(x)) = -log q + (1 - q) a`` and
    ``sigmoid(x) = q`` or ``1 - q`` by the sign of x; in place, stably, in ``buffers``.
    The choice by sign is arithmetic, ``(1 - q) + [x >= 0] (2 q - 1)``, exactly ``q`` or
    ``1 - q``: a q in [1/2, 1] is a multiple of 2^-53, so ``1 - q``, ``2 q - 1`` and their
    sum q are all exact; a masked copy costs several times as much.
    """
    n, width = margins.shape
    buffers = buffers or [np.empty((n, width)) for _ in range(4)] + [np.empty((n, width), bool)]
    a, q, entropy, other, mask = (buffer[:, :width] for buffer in buffers)
    np.abs(margins, out=a)
    np.exp(np.negative(a, out=q), out=q)
    q += 1.0
    np.reciprocal(q, out=q)
    np.negative(np.log(q, out=entropy), out=entropy)
    a *= np.subtract(1.0, q, out=other)
    entropy += a
    np.subtract(q, other, out=a)  # 2 q - 1, exactly
    a *= np.greater_equal(margins, 0, out=mask)
    other += a  # q if x >= 0, else 1 - q
    return np.add.reduce(other, axis=0) / n, np.add.reduce(entropy, axis=0) / n


def _tie_terms(half: np.ndarray, log_tie: float, buffers) -> tuple[np.ndarray, np.ndarray]:
    """Mean answer probabilities ``(3, k)`` and mean entropy ``(k,)`` for half margins ``(n, k)``.

    With ``a = |x| / 2`` and ``y = exp(-a)``, the better option, the worse one and the tie
    have weights 1, ``y^2`` and ``nu y`` (each utility less the larger strict one), so
    ``Z = 1 + y^2 + nu y`` and ``H = log Z + 2 a P_worse + (a - log nu) P_tie``: one
    exponential and one logarithm per entry, stable for any margin.
    """
    n, width = half.shape
    a, y, worse, best, tie, entropy, mask = (buffer[:, :width] for buffer in buffers)
    np.abs(half, out=a)
    np.exp(np.negative(a, out=y), out=y)
    np.multiply(y, np.exp(log_tie), out=tie)
    np.multiply(y, y, out=worse)
    np.add(worse, tie, out=best)
    best += 1.0
    np.log(best, out=entropy)
    np.reciprocal(best, out=best)
    worse *= best
    tie *= best
    np.multiply(worse, 2.0, out=y)
    y += tie
    y *= a
    entropy += y
    if log_tie:
        entropy -= np.multiply(tie, log_tie, out=y)
    np.subtract(best, worse, out=y)
    y *= np.greater_equal(half, 0, out=mask)  # P(first) = worse + y, P(second) = best - y
    means = [np.add.reduce(part, axis=0) / n for part in (worse, best, y, tie, entropy)]
    worse, best, y, tie, entropy = means
    return np.stack([worse + y, best - y, tie]), entropy


# threads over blocks of large pair pools, one call at a time, BLAS at one thread meanwhile
_WORKERS, _PARALLEL, _PARALLEL_ENTRIES = min(2, os.cpu_count() or 1), threading.Lock(), 4_000_000


def pairwise_information(
    W: np.ndarray, difference: np.ndarray, scores: np.ndarray, log_tie: float | None = None
) -> None:
    """Fill ``scores`` with each pair's mutual information; blocks alone give the same bits.

    Args:
        W: ``(n, d)`` samples of the weights.
        difference: ``(m, d)`` ``beta (phi_A - phi_B)`` of each pair.
        scores: ``(m,)`` output.
        log_tie: None for Bradley-Terry pairs, or ``log(nu)`` for pairs that may be
            answered "about equal" (Davidson 1970).
    """
    n, m = len(W), len(difference)
    parallel = _WORKERS > 1 and n * m >= _PARALLEL_ENTRIES and threadpool_limits is not None
    width = max(1, min(m, _CACHE_CHUNK // max(n, 1) // (_WORKERS if parallel else 1)))
    parts = [slice(start, min(start + width, m)) for start in range(0, m, width)]
    if log_tie is not None:
        difference = difference * 0.5  # exact: the half margins

    def run(share: list[slice]) -> None:
        buffers = _workspace(n, width, 4 if log_tie is None else 6)
        for part in share:  # each block's margins are freed before the next are made
            if log_tie is None:
                mean, mean_entropy = _binary_terms(W @ difference[part].T, buffers)
                answers = np.stack([mean, 1 - mean], axis=-1)
            else:
                P, mean_entropy = _tie_terms(W @ difference[part].T, log_tie, buffers)
                answers = P.T
            scores[part] = entropy(answers) - mean_entropy

    if not (parallel and _PARALLEL.acquire(blocking=False)):
        return run(parts)
    try:
        with threadpool_limits(limits=1, user_api="blas"), ThreadPoolExecutor(_WORKERS) as pool:
            for done in [pool.submit(run, parts[i::_WORKERS]) for i in range(_WORKERS)]:
                done.result()
    finally:
        _PARALLEL.release()

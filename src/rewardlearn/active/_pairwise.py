"""Bradley-Terry mutual information of many pairs, in cache-sized blocks on two threads.

For a pair with margin ``x = beta (phi_A - phi_B) . w`` the answer is ``sigmoid(x)``, so
``I = H(mean_w sigmoid(x)) - mean_w H(sigmoid(x))`` (Houlsby et al. 2011) needs only the
margins: the fast path of :func:`rewardlearn.active.mutual_information` for pairs.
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
    ``1 - q``: with q in [1/2, 1] both terms are exact (Sterbenz), and a masked copy costs
    several times as much.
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


# threads over blocks of large pair pools, one call at a time, BLAS at one thread meanwhile
_WORKERS, _PARALLEL, _PARALLEL_ENTRIES = min(2, os.cpu_count() or 1), threading.Lock(), 4_000_000


def pairwise_information(W: np.ndarray, difference: np.ndarray, scores: np.ndarray) -> None:
    """Fill ``scores`` with each pair's BT mutual information; blocks alone, the same bits."""
    n, m = len(W), len(difference)
    parallel = _WORKERS > 1 and n * m >= _PARALLEL_ENTRIES and threadpool_limits is not None
    width = max(1, min(m, _CACHE_CHUNK // max(n, 1) // (_WORKERS if parallel else 1)))
    parts = [slice(start, min(start + width, m)) for start in range(0, m, width)]

    def run(share: list[slice]) -> None:
        buffers = [np.empty((n, width)) for _ in range(4)] + [np.empty((n, width), bool)]
        for part in share:
            mean, mean_entropy = _binary_terms(W @ difference[part].T, buffers)
            scores[part] = entropy(np.stack([mean, 1 - mean], axis=-1)) - mean_entropy

    if not (parallel and _PARALLEL.acquire(blocking=False)):
        return run(parts)
    try:
        with threadpool_limits(limits=1, user_api="blas"), ThreadPoolExecutor(_WORKERS) as pool:
            for done in [pool.submit(run, parts[i::_WORKERS]) for i in range(_WORKERS)]:
                done.result()
    finally:
        _PARALLEL.release()

"""Choosing several queries at once (Biyik & Sadigh, CoRL 2018).

The best b queries by score tend to be near-copies of each other, so batch methods first
keep the ``pool_factor * b`` best and then pick b that are both good and different, judged
by the queries' feature differences ``psi = Phi_A - Phi_B`` (all options flattened for
K-way queries):

- ``greedy``: the b best, ignoring diversity;
- ``medoids``: the medoids of b clusters of the shortlist (k-medoids, alternating);
- ``boundary_medoids``: the same among the shortlist's convex-hull vertices;
- ``successive_elimination``: repeatedly drop the worse of the two closest queries;
- ``dpp``: the greedy MAP of a determinantal point process whose quality is the score and
  whose similarity is a Gaussian kernel (Kulesza & Taskar 2012; fast greedy MAP, Chen et al.
  2018).
"""

from __future__ import annotations

import numpy as np

from rewardlearn._validation import as_rng, check_positive_int
from rewardlearn.active.acquisition import _check_query
from rewardlearn.active.selection import score
from rewardlearn.feedback.choices import Choice

__all__ = ["BATCH_METHODS", "select_batch"]

BATCH_METHODS = ("greedy", "medoids", "boundary_medoids", "successive_elimination", "dpp")
"""The ways :func:`select_batch` can pick a batch of queries, by the names it accepts."""


def cdist(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Euclidean distances between rows, by scipy (imported on first use: it is slow to load)."""
    from scipy.spatial.distance import cdist as pairwise

    return pairwise(a, b)


def _embedding(candidates: Choice) -> np.ndarray:
    """Where each query sits: ``psi`` for pairs, differences to option 0, rated features.

    Pairs sit at ``psi``, more options at the flattened differences to option 0, and a
    rating at the rated trajectory's features.
    """
    options = candidates.options
    if options.ndim == 2:
        return options
    return (options[:, :1] - options[:, 1:]).reshape(len(options), -1)


def _k_medoids(
    points: np.ndarray, k: int, rng: np.random.Generator, n_iter: int = 50
) -> np.ndarray:
    """Indices of k medoids of ``points`` by alternating assignment and medoid updates."""
    distances = cdist(points, points)
    medoids = rng.choice(len(points), size=k, replace=False)
    for _ in range(n_iter):
        labels = np.argmin(distances[:, medoids], axis=1)
        updated = medoids.copy()
        for cluster in range(k):
            members = np.flatnonzero(labels == cluster)
            if len(members):
                within = distances[np.ix_(members, members)].sum(axis=1)
                updated[cluster] = members[np.argmin(within)]
        if np.array_equal(np.sort(updated), np.sort(medoids)):
            break
        medoids = updated
    return medoids


def _successive_elimination(points: np.ndarray, scores: np.ndarray, k: int) -> np.ndarray:
    alive = np.arange(len(points))
    distances = cdist(points, points)
    np.fill_diagonal(distances, np.inf)
    while len(alive) > k:
        sub = distances[np.ix_(alive, alive)]
        i, j = np.unravel_index(np.argmin(sub), sub.shape)
        worse = i if scores[alive[i]] < scores[alive[j]] else j
        alive = np.delete(alive, worse)
    return alive


def _dpp_greedy(points: np.ndarray, quality: np.ndarray, k: int) -> np.ndarray:
    """Greedy MAP of a DPP with ``L = diag(q) K diag(q)``, by incremental Cholesky."""
    spread = np.median(cdist(points, points)) + 1e-12
    kernel = np.exp(-((cdist(points, points) / spread) ** 2))
    L = quality[:, None] * kernel * quality[None, :]
    n = len(points)
    gains = np.diag(L).copy()  # marginal gain of adding each item: d_i^2
    factors = np.zeros((k, n))
    chosen = []
    for step in range(k):
        gains[chosen] = -np.inf
        best = int(np.argmax(gains))
        chosen.append(best)
        if step + 1 == k:
            break
        e = (L[best] - factors[:step, best] @ factors[:step]) / np.sqrt(max(gains[best], 1e-300))
        factors[step] = e
        gains = gains - e**2
    return np.array(chosen)


def select_batch(
    candidates: Choice,
    belief,
    size: int,
    *,
    acquisition: str = "mutual_information",
    method: str = "greedy",
    pool_factor: int = 5,
    rng=None,
) -> np.ndarray:
    """Indices of ``size`` distinct queries to ask together.

    Args:
        candidates: The pool of unanswered queries.
        belief: A belief (any :class:`~rewardlearn.inference.Belief`) or samples
            ``(n, d)``.
        size: Batch size b.
        acquisition: Scores the queries (see :data:`rewardlearn.active.ACQUISITIONS`).
        method: One of :data:`BATCH_METHODS`.
        pool_factor: The shortlist holds ``pool_factor * size`` best queries.
        rng: Seed or Generator (k-medoids starts, random scores).

    Returns:
        ``(size,)`` pool indices.
    """
    _check_query(candidates, "candidates")
    size = check_positive_int(size, "size")
    if not isinstance(method, str) or method not in BATCH_METHODS:
        raise ValueError(f"method: expected one of {BATCH_METHODS}, got {method!r}")
    pool_factor = check_positive_int(pool_factor, "pool_factor")
    if size > candidates.n_answers:
        raise ValueError(f"size: the pool has only {candidates.n_answers} queries")
    generator = as_rng(rng)
    scores = score(candidates, belief, acquisition, rng=generator)
    order = np.argsort(-scores, kind="stable")
    if method == "greedy":
        return order[:size]
    shortlist = order[: min(len(order), max(size, pool_factor * size))]
    points = _embedding(candidates)[shortlist]
    if method == "medoids":
        picked = _k_medoids(points, size, generator)
    elif method == "boundary_medoids":
        from scipy.spatial import ConvexHull, QhullError

        try:
            boundary = ConvexHull(points).vertices
        except (QhullError, ValueError):  # too few or degenerate points: use them all
            boundary = np.arange(len(points))
        if len(boundary) < size:
            boundary = np.arange(len(points))
        picked = boundary[_k_medoids(points[boundary], size, generator)]
    elif method == "successive_elimination":
        picked = _successive_elimination(points, scores[shortlist], size)
    else:
        quality = np.maximum(scores[shortlist], 0.0) + 1e-12
        picked = _dpp_greedy(points, quality, size)
    return shortlist[np.asarray(picked)]

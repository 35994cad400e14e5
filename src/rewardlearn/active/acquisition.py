"""Acquisition functions: how much a query would tell about the reward, for a whole pool.

Every function is ``f(queries, samples, *, rng=None)``: it scores a pool of unanswered
queries (any choice-type feedback from :mod:`rewardlearn.feedback` with m queries: pairs,
K-way choices, weak comparisons, rankings, ratings; a feedback type is one when it has
``n_choices``, the answers each query offers) against posterior samples ``(n, d)`` and
returns ``(m,)`` scores, higher is better; ``rng`` (a seed or Generator) is used by the functions
that draw and ignored by the others. The answer model is the query's own:
``P_w(c) = exp(q.choice_log_probabilities(w))``. A function that cannot score a kind of query
raises ValueError naming ``query`` (one-option choices for all of them, more than two
options for ``volume_removal_rss17``, ratings for the two that compare a query's options,
``regret`` and ``volume_removal_rss17``). Each is registered in :data:`ACQUISITIONS` where it is
defined, by :func:`register_acquisition`, and :func:`rewardlearn.testing.check_acquisition`
proves a new one keeps the contract.

- ``mutual_information``: ``I(c; w) = H(Pbar) - E_w H(P_w)`` (Houlsby et al. 2011; Biyik et al.
  CoRL 2019), in nats or bits.
- ``max_entropy``: ``H(Pbar)``, the uncertainty of the predicted answer.
- ``volume_removal``: the expected volume removed under the softmax answer model,
  ``1 - sum_c Pbar(c)^2`` (Biyik & Sadigh 2018), maximised. It favours near-identical options.
- ``volume_removal_rss17``: Sadigh et al. (RSS 2017) for pairs, ``psi = Phi_A - Phi_B``:
  ``min(sum_w 1 - exp(-relu(beta psi . w)), sum_w 1 - exp(-relu(-beta psi . w)))``.
- ``disagreement``: ``E_w |P_w - Pbar|^2``, how much the samples disagree on the answer.
- ``regret``: the largest loss, over samples, of the option the mean prefers (Wilde+ 2020).
- ``thompson``: the total variation between the answers of two random samples.
- ``random``: uniform scores, the baseline.

Large pools are scored in chunks of queries, so memory stays bounded; large pools of pairs
in two threads, to the same bits as one.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from rewardlearn._validation import as_float_array, as_rng
from rewardlearn.active._pairwise import entropy as _entropy
from rewardlearn.active._pairwise import pairwise_information
from rewardlearn.feedback.base import Feedback, as_weights
from rewardlearn.feedback.choices import Choice, Comparison
from rewardlearn.feedback.language import LanguageComparison
from rewardlearn.feedback.weak_comparisons import WeakComparison

__all__ = [
    "ACQUISITIONS",
    "disagreement",
    "max_entropy",
    "mutual_information",
    "random",
    "register_acquisition",
    "regret",
    "thompson",
    "volume_removal",
    "volume_removal_rss17",
]

ACQUISITIONS: dict[str, Callable[..., np.ndarray]] = {}
"""The acquisition functions by the names the command line accepts, in registration order."""


def _check_signature(function, name: str) -> None:
    """Raise unless ``function`` is ``f(queries, samples, *, rng, ...)``, extras defaulted."""
    try:
        parameters = list(inspect.signature(function).parameters.values())
    except (TypeError, ValueError):
        raise TypeError(f"{name}: expected a function f(queries, samples, *, rng)") from None
    positional = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    keyword = {p.name: p for p in parameters if p.kind is inspect.Parameter.KEYWORD_ONLY}
    ok = len(parameters) >= 2 and all(p.kind in positional for p in parameters[:2])
    ok = ok and "rng" in keyword
    ok = ok and all(
        p.default is not inspect.Parameter.empty for p in parameters[2:] if p.name != "rng"
    )
    if not ok:
        raise TypeError(
            f"{name}: expected a function f(queries, samples, *, rng) (other parameters with "
            f"defaults), got {getattr(function, '__name__', function)}{inspect.signature(function)}"
        )


def register_acquisition(name: str | None = None):
    """Decorator registering an acquisition function in :data:`ACQUISITIONS`.

    Args:
        name: The name to register under (default: the function's ``__name__``).

    Returns:
        A decorator that registers the function and returns it unchanged.

    Raises:
        ValueError: If ``name`` is not a non-empty string or is already registered.
        TypeError: If the function is not ``f(queries, samples, *, rng)`` (further
            parameters must have defaults).
    """

    def register(function: Callable[..., np.ndarray]) -> Callable[..., np.ndarray]:
        key = function.__name__ if name is None else name
        if not isinstance(key, str) or not key:
            raise ValueError(f"name: expected a non-empty string, got {key!r}")
        if key in ACQUISITIONS:
            raise ValueError(f"name: an acquisition {key!r} is already registered")
        _check_signature(function, "function")
        ACQUISITIONS[key] = function
        return function

    return register


def _check_rng(rng) -> None:  # a bad seed is refused by functions that draw nothing too
    if rng is not None:
        as_rng(rng)


# entries of (n, queries, answers) probabilities held at once (32 MB)
_CHUNK = 4_000_000


def _check_query(query, name: str = "query") -> Choice:
    """``query`` itself, raising unless it is a pool of choice-type queries of >= 2 answers.

    A choice-type pool is a feedback item whose class has ``n_choices`` (answers per query)
    and whose ``options`` index the queries first: the Choice family and Rating.

    Raises:
        TypeError: If ``query`` is not such a pool.
        ValueError: If its queries offer fewer than two answers (one tells nothing).
    """
    if not isinstance(query, Feedback) or not hasattr(type(query), "n_choices"):
        raise TypeError(
            f"{name}: expected a pool of choice-type queries (Choice, Comparison, "
            f"WeakComparison, Ranking or Rating), got {type(query).__name__}"
        )
    options = getattr(query, "options", None)
    if isinstance(query, Choice) and (
        not isinstance(options, np.ndarray) or options.ndim != 3 or options.shape[1] < 2
    ):
        shape = getattr(options, "shape", None)
        raise ValueError(
            f"{name}: expected queries of at least two options each, got options of shape {shape}"
        )
    return query


def _compared_options(query, function: str) -> np.ndarray:
    """The ``(m, K, d)`` options of a choice pool, for a function that compares them.

    Raises:
        ValueError: If ``query`` is not of the Choice family (a rating shows one option).
    """
    if not isinstance(query, Choice):
        raise ValueError(
            f"query: {function} compares the options of each query, and a "
            f"{type(query).__name__} query has no options to compare"
        )
    return query.options


def _samples(W, query: Choice) -> np.ndarray:
    _check_query(query)
    weights = as_float_array(W, "W", ndim=2)
    if weights.shape[1] != query.n_features:
        raise ValueError(
            f"W: expected samples with {query.n_features} weights, got shape {weights.shape}"
        )
    if len(weights) == 0:
        raise ValueError("W: expected at least one sample of the weights, got none")
    return as_weights(weights, query.n_features, query._weight_limit)[0]


def _chunks(query: Choice, n: int, answers: int, *, elements: int = _CHUNK):
    """Slices of the pool such that ``n * chunk * answers`` stays near ``elements``."""
    width = max(1, elements // max(n * answers, 1))
    for start in range(0, query.n_answers, width):
        yield slice(start, min(start + width, query.n_answers))


def _is_softmax(query: Choice) -> bool:
    """Whether the answer probabilities are the softmax of :meth:`Choice.option_utilities`."""
    if type(query) is Comparison:
        return query.model == "bradley_terry"
    return type(query) in (Choice, WeakComparison, LanguageComparison)


def _softmax_parts(query: Choice, W: np.ndarray):
    """Yield ``(slice, P, H)`` for softmax queries, answers first.

    ``P`` ``(C, n, chunk)`` holds the answer probabilities and ``H`` ``(n, chunk)`` the
    entropy of each sample's answer. Every reduction over the few answers runs answer by
    answer on contiguous blocks.
    """
    C = query.n_choices
    for part in _chunks(query, len(W), C):
        piece = replace(query, options=query.options[part], chosen=None)
        U = piece.option_utilities(W)
        top = U[0].copy()
        for k in range(1, C):
            np.maximum(top, U[k], out=top)
        P = U - top
        np.exp(P, out=P)
        Z = P[0].copy()
        for k in range(1, C):
            Z += P[k]
        P /= Z
        # H = log Z + top - sum_k P_k U_k, the entropy of softmax(U) without log P
        H = np.log(Z)
        H += top
        for k in range(C):
            np.multiply(P[k], U[k], out=top)
            H -= top
        yield part, P, H


def _answer_probabilities(query: Choice, W: np.ndarray):  # (slice, P (n, chunk, C)) pairs
    if _is_softmax(query):
        for part, P, _ in _softmax_parts(query, W):
            yield part, np.moveaxis(P, 0, -1)
        return
    for part in _chunks(query, len(W), query.n_choices):
        piece = replace(query, options=query.options[part], chosen=None)
        yield part, np.exp(piece.choice_log_probabilities(W))


@register_acquisition()
def mutual_information(query: Choice, W, *, rng=None, bits: bool = False) -> np.ndarray:
    """``I(answer; w) = H(Pbar) - mean_w H(P_w)`` for each query, ``(m,)``.

    Args:
        query: The pool of unanswered queries.
        W: ``(n, d)`` posterior samples.
        rng: Unused (the score draws nothing); checked when given.
        bits: Report in bits rather than nats.
    """
    W = _samples(W, query)
    _check_rng(rng)
    if not isinstance(bits, (bool, np.bool_)):
        raise TypeError(f"bits: expected True or False, got {bits!r}")
    scores = np.empty(query.n_answers)
    weak = type(query) is WeakComparison
    if weak or (type(query) is Comparison and query.model == "bradley_terry"):
        difference = query.beta * (query.options[:, 0] - query.options[:, 1])
        log_tie = float(np.log(query.tie)) if weak else None
        pairwise_information(W, difference, scores, log_tie=log_tie)
    elif _is_softmax(query):
        for part, P, H in _softmax_parts(query, W):
            scores[part] = _entropy(P.mean(axis=1), axis=0) - H.mean(axis=0)
    else:
        for part, P in _answer_probabilities(query, W):
            scores[part] = _entropy(P.mean(axis=0)) - _entropy(P).mean(axis=0)
    scores = np.maximum(scores, 0.0)  # rounding can leave -1e-16
    return scores / np.log(2.0) if bits else scores


@register_acquisition()
def volume_removal(query: Choice, W, *, rng=None) -> np.ndarray:
    """Expected volume removed under the softmax model, ``1 - sum_c Pbar(c)^2``, ``(m,)``."""
    W = _samples(W, query)
    _check_rng(rng)
    scores = np.empty(query.n_answers)
    for part, P in _answer_probabilities(query, W):
        scores[part] = 1.0 - np.sum(P.mean(axis=0) ** 2, axis=-1)
    return scores


@register_acquisition()
def volume_removal_rss17(query: Choice, W, *, rng=None) -> np.ndarray:
    """Sadigh et al. (2017)'s volume removal for pairs, ``(m,)``; 0 for identical options.

    Raises:
        ValueError: If the queries have more than two options each.
    """
    W = _samples(W, query)
    _check_rng(rng)
    _compared_options(query, "volume_removal_rss17")
    if query.options.shape[1] != 2:
        raise ValueError(
            f"query: volume_removal_rss17 is defined for pairwise queries (two options "
            f"each), got {query.options.shape[1]} options"
        )
    psi = query.beta * (query.options[:, 0] - query.options[:, 1])
    scores = np.empty(query.n_answers)
    for part in _chunks(query, len(W), 2):
        projection = W @ psi[part].T  # (n, chunk)
        first = np.sum(1.0 - np.exp(-np.maximum(projection, 0.0)), axis=0)
        second = np.sum(1.0 - np.exp(-np.maximum(-projection, 0.0)), axis=0)
        scores[part] = np.minimum(first, second)
    return scores


@register_acquisition()
def disagreement(query: Choice, W, *, rng=None) -> np.ndarray:
    """``E_w sum_c (P_w(c) - Pbar(c))^2``: the spread of predicted answers, ``(m,)``."""
    W = _samples(W, query)
    _check_rng(rng)
    scores = np.empty(query.n_answers)
    for part, P in _answer_probabilities(query, W):
        scores[part] = np.mean(np.sum((P - P.mean(axis=0)) ** 2, axis=-1), axis=0)
    return scores


@register_acquisition()
def regret(query: Choice, W, *, rng=None) -> np.ndarray:
    """Max over samples of the regret of taking the option the posterior mean prefers."""
    W = _samples(W, query)
    _check_rng(rng)
    _compared_options(query, "regret")
    returns = np.einsum("nd,mkd->nmk", W, query.options)  # (n, m, K)
    preferred = np.argmax(query.options @ W.mean(axis=0), axis=1)  # (m,)
    taken = np.take_along_axis(returns, preferred[None, :, None], axis=2)[..., 0]
    return np.max(returns.max(axis=2) - taken, axis=0)


@register_acquisition()
def thompson(query: Choice, W, *, rng=None) -> np.ndarray:
    """Total variation between the answers two random samples predict, ``(m,)``."""
    W = _samples(W, query)
    generator = as_rng(rng)
    pair = W[generator.choice(len(W), size=2, replace=len(W) < 2)]
    scores = np.empty(query.n_answers)
    for part, P in _answer_probabilities(query, pair):
        scores[part] = 0.5 * np.abs(P[0] - P[1]).sum(axis=-1)
    return scores


@register_acquisition()
def max_entropy(query: Choice, W, *, rng=None) -> np.ndarray:
    """Entropy of the predicted answer ``H(Pbar)`` (nats), ``(m,)``."""
    W = _samples(W, query)
    _check_rng(rng)
    scores = np.empty(query.n_answers)
    for part, P in _answer_probabilities(query, W):
        scores[part] = _entropy(P.mean(axis=0))
    return scores


@register_acquisition()
def random(query: Choice, W, *, rng=None) -> np.ndarray:
    """Uniform random scores: the baseline that ignores the belief and the queries."""
    _samples(W, query)
    return as_rng(rng).random(query.n_answers)

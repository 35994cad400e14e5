"""``check_acquisition``: an acquisition keeps the contract ``f(queries, samples, *, rng)``."""

from __future__ import annotations

import contextlib
import inspect
from dataclasses import replace

import numpy as np

from rewardlearn.feedback.choices import Choice, Comparison
from rewardlearn.feedback.ratings import Rating

__all__ = ["check_acquisition"]

_M, _N, _D = 12, 40, 3


def _fail(contract: str, detail: str) -> None:
    raise AssertionError(f"acquisition: {contract}: {detail}")


def _check_signature(f) -> None:
    contract = "its signature is f(queries, samples, *, rng), further parameters defaulted"
    if not callable(f):
        _fail(contract, f"got {type(f).__name__}, which is not callable")
    try:
        parameters = list(inspect.signature(f).parameters.values())
    except (TypeError, ValueError):
        _fail(contract, "its signature cannot be read")
    positional = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    if len(parameters) < 2 or any(p.kind not in positional for p in parameters[:2]):
        _fail(contract, f"got {inspect.signature(f)}: two positional parameters come first")
    keyword = [p for p in parameters if p.kind is inspect.Parameter.KEYWORD_ONLY]
    if "rng" not in [p.name for p in keyword]:
        _fail(contract, f"got {inspect.signature(f)}: rng must be keyword-only")
    variadic = (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)
    undefaulted = [
        p.name
        for p in parameters[2:]
        if p.name != "rng" and p.kind not in variadic and p.default is inspect.Parameter.empty
    ]
    if undefaulted:
        _fail(contract, f"got {inspect.signature(f)}: {', '.join(undefaulted)} need defaults")


def _scores(f, queries, samples, rng, contract: str) -> np.ndarray:
    scores = f(queries, samples, rng=rng)
    m = queries.n_answers
    if not isinstance(scores, np.ndarray) or scores.shape != (m,):
        _fail(contract, f"expected an ({m},) array, got {getattr(scores, 'shape', scores)!r}")
    if not np.issubdtype(scores.dtype, np.number) or np.iscomplexobj(scores):
        _fail(contract, f"expected real scores, got dtype {scores.dtype}")
    if not np.isfinite(scores).all():
        _fail(contract, f"expected finite scores, got {scores}")
    return scores


def check_acquisition(f, *, rng: int = 0) -> None:
    """Check that ``f`` keeps the contract of an acquisition function.

    Checked: the signature is ``f(queries, samples, *, rng)`` (other parameters with
    defaults); a pool of m pairs and samples ``(n, d)`` (n = 40 and n = 1) give finite real
    scores ``(m,)``; the same seed gives the same scores; permuting the queries permutes the
    scores (unless the scores do not depend on the queries at all, as for a random baseline);
    samples ``(0, d)`` raise ValueError; pools of three-option queries and of ratings (one
    option, four levels) are scored the same way or refused with ValueError.

    Args:
        f: The acquisition function.
        rng: The int seed given to ``f`` and used to draw the pools and samples.

    Raises:
        AssertionError: Naming the first contract that fails.
        TypeError: If ``rng`` is not an int seed.
        ValueError: If ``rng`` is negative.
    """
    if isinstance(rng, (bool, np.bool_)) or not isinstance(rng, (int, np.integer)):
        raise TypeError(f"rng: expected an int seed (scores are replayed), got {rng!r}")
    if rng < 0:
        raise ValueError(f"rng: expected a non-negative int seed, got {rng}")
    seed = int(rng)
    _check_signature(f)
    draw = np.random.default_rng(seed)
    pairs = Comparison(draw.normal(size=(_M, 2, _D)))
    samples = draw.normal(size=(_N, _D))

    scores = _scores(f, pairs, samples, seed, "scores a pool of pairs")
    _scores(f, pairs, samples[:1], seed, "scores a pool of pairs under a single sample")
    again = _scores(f, pairs, samples, seed, "scores a pool of pairs")
    if not np.array_equal(scores, again):
        _fail("the same rng gives the same scores", f"{scores} then {again}")

    order = draw.permutation(_M)
    permuted = _scores(f, replace(pairs, options=pairs.options[order]), samples, seed, "scores")
    if not np.allclose(permuted, scores[order], rtol=1e-9, atol=1e-12):
        other = Comparison(draw.normal(size=(_M, 2, _D)))
        ignores = np.array_equal(permuted, scores) and np.array_equal(
            _scores(f, other, samples, seed, "scores a pool of pairs"), scores
        )
        if not ignores:
            _fail(
                "permuting the queries permutes the scores",
                f"scores {scores[order]} of the permuted pool expected, got {permuted}",
            )

    try:
        empty = f(pairs, np.zeros((0, _D)), rng=seed)
    except ValueError:
        pass
    else:
        _fail("samples (0, d) are refused with ValueError", f"got {empty!r}")

    choices = Choice(draw.normal(size=(_M, 3, _D)))
    with contextlib.suppress(ValueError):  # refusing a kind of query is allowed
        _scores(f, choices, samples, seed, "scores three-option queries or refuses them")
    ratings = Rating(draw.normal(size=(_M, _D)), cutpoints=[-1.0, 0.0, 1.0])
    with contextlib.suppress(ValueError):
        _scores(f, ratings, samples, seed, "scores rating queries or refuses them")

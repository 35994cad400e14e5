"""What a call did, and whether that meets the standard.

The standard: for any input a public callable returns a valid result (finite, no complex
numbers where reals belong) or raises ``ValueError``/``TypeError`` (subclasses included)
whose message names an argument it was given wrongly. The one other error allowed is the
store's documented "no such session / query" pair, ``rl.humans.UnknownSessionError`` and
``UnknownQueryError`` (``KeyError`` subclasses), for a perturbed token or query id.
"""

from __future__ import annotations

import contextlib
import dataclasses
import re
import signal
import warnings

import numpy as np
import scipy.sparse as sp

VALID = "valid result"
NAMED = "clean error naming the argument"
UNNAMED = "ValueError/TypeError not naming it"
OTHER = "other exception type"
NONFINITE = "NaN or inf in result"
CAST = "silent cast (invalid input accepted)"
REJECTED = "error on a valid input"
OUTCOMES = (VALID, NAMED, UNNAMED, OTHER, NONFINITE, CAST, REJECTED)
GOOD = (VALID, NAMED)

CALL_TIMEOUT_S = 5.0


class CallTimeout(BaseException):
    """A call ran past :data:`CALL_TIMEOUT_S` (counted as another exception type)."""


@contextlib.contextmanager
def _time_limit(seconds: float):
    if not hasattr(signal, "setitimer"):
        yield
        return

    def expire(signum, frame):
        raise CallTimeout(f"no result within {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def names_argument(message: str, names) -> bool:
    """Whether ``message`` mentions one of ``names`` as a word (``answer.choice`` counts)."""
    return any(
        re.search(rf"(?<![A-Za-z0-9_]){re.escape(str(n))}(?![A-Za-z0-9_])", message) for n in names
    )


def nonfinite_part(value, path="result", depth=0, seen=None):
    """Where ``value`` holds NaN, inf or complex numbers (None if nowhere)."""
    seen = set() if seen is None else seen
    if depth > 4 or id(value) in seen:
        return None
    seen.add(id(value))
    if isinstance(value, (bool, np.bool_, str, bytes, type(None))):
        return None
    if isinstance(value, (complex, np.complexfloating)):
        return f"{path} is complex"
    if isinstance(value, (float, np.floating)):
        return None if np.isfinite(value) else f"{path} = {value}"
    if sp.issparse(value):
        return nonfinite_part(value.data, f"{path}.data", depth + 1, seen)
    if isinstance(value, np.ndarray):
        if value.dtype.kind == "c":
            return f"{path} has complex dtype"
        if value.dtype.kind == "f" and not np.all(np.isfinite(value)):
            return f"{path} holds non-finite entries"
        if value.dtype.kind == "O":
            for i, item in enumerate(value.flat[:50]):
                found = nonfinite_part(item, f"{path}[{i}]", depth + 1, seen)
                if found:
                    return found
        return None
    if isinstance(value, dict):
        items = value.items()
    elif isinstance(value, (list, tuple)):
        items = enumerate(value)
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        items = ((f.name, getattr(value, f.name, None)) for f in dataclasses.fields(value))
    elif type(value).__module__.startswith("rewardlearn"):
        items = ((k, v) for k, v in vars(value).items() if not k.startswith("_"))
    else:
        return None
    for key, item in list(items)[:200]:
        found = nonfinite_part(item, f"{path}[{key!r}]", depth + 1, seen)
        if found:
            return found
    return None


def _allowed_lookup_errors():
    try:
        from rewardlearn.humans import UnknownQueryError, UnknownSessionError
    except ImportError:
        return ()
    return (UnknownSessionError, UnknownQueryError)


def classify(
    call, args=(), kwargs=None, *, names=(), must_raise=False, perturbed=True,
    lookup_names=("token", "query_id"), check=None, timeout=None,
) -> tuple[str, str]:  # fmt: skip
    """Call (within ``timeout``, default :data:`CALL_TIMEOUT_S`) and sort the outcome.

    Returns one of :data:`OUTCOMES` and a description.

    Args:
        call: The callable.
        args, kwargs: Its arguments.
        names: The perturbed arguments' names (and fields) a message may name.
        must_raise: Whether no valid result exists for these arguments.
        perturbed: Whether any argument was perturbed (else any error is a rejection).
        lookup_names: Perturbed names for which the store's lookup errors are allowed.
        check: Invariants of a result: returns a complaint (a silent cast) or None.
    """
    kwargs = kwargs or {}
    try:
        with warnings.catch_warnings(), _time_limit(timeout or CALL_TIMEOUT_S):
            warnings.simplefilter("ignore")
            warnings.simplefilter("error", RuntimeWarning)
            result = call(*args, **kwargs)
    except (ValueError, TypeError) as error:
        text = f"{type(error).__name__}: {error}"
        if not perturbed:
            return REJECTED, text
        return (NAMED if names_argument(str(error), names) else UNNAMED), text
    except (Exception, CallTimeout) as error:
        text = f"{type(error).__name__}: {error}"
        allowed = _allowed_lookup_errors()
        lookup = perturbed and allowed and isinstance(error, allowed)
        if lookup and set(names) & set(lookup_names):
            return NAMED, text
        return OTHER, text
    found = nonfinite_part(result)
    if found is not None:
        return (CAST if "complex" in found else NONFINITE), found
    if must_raise:
        return CAST, f"returned {type(result).__name__} for an invalid input"
    if check is not None:
        complaint = check(result)
        if complaint:
            return CAST, complaint
    return VALID, type(result).__name__


def assert_clean_outcome(call, *args, names=(), must_raise=False, check=None, **kwargs):
    """Assert that ``call(*args, **kwargs)`` meets the standard; returns the outcome.

    ``names`` are the perturbed arguments (an error must name one of them); with no names
    the arguments count as valid and the call must return a valid result.
    """
    outcome, detail = classify(call, args, kwargs, names=names, must_raise=must_raise,
                               perturbed=bool(names), check=check)  # fmt: skip
    assert outcome in GOOD, f"{outcome}: {detail}"
    return outcome


def case_outcome(case, timeout=None) -> tuple[str, str]:
    """Classify a drawn :class:`strategies.Case`."""
    names = tuple(n for _, _, ns in case.perturbed.values() for n in ns)
    must_raise = any(m for _, m, _ in case.perturbed.values())
    return classify(
        case.spec.call, (), case.kwargs, names=names, must_raise=must_raise,
        perturbed=bool(case.perturbed), check=case.spec.check, timeout=timeout,
    )  # fmt: skip


def assert_case(case) -> None:
    """Assert that a drawn case meets the standard."""
    outcome, detail = case_outcome(case)
    assert outcome in GOOD, f"{outcome}: {case!r}: {detail[:300]}"

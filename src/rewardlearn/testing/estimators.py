"""``check_estimator``: the scikit-learn habits of every :mod:`rewardlearn.algorithms` estimator.

An estimator stores its settings in ``__init__`` and does nothing else there; ``fit`` does
the work, sets learned attributes with a trailing underscore and returns ``self``; the
settings are unchanged by ``fit``; the same ``random_state`` gives the same result; learned
arrays are finite; and a setting of the wrong kind is refused by ``fit`` with a
``ValueError`` or ``TypeError`` that names it (scikit-learn, ``sklearn/base.py``, checks in
``fit`` for the same reason: settings may be changed between construction and fitting).
"""

from __future__ import annotations

import copy
import inspect
import numbers
from collections.abc import Callable, Sequence

import numpy as np

__all__ = ["check_estimator"]


def _learned(estimator) -> dict:
    return {
        name: value
        for name, value in vars(estimator).items()
        if name.endswith("_") and not name.startswith("_")
    }


def _arrays(value) -> list[np.ndarray]:
    """The numeric arrays inside a learned attribute (recursing into tuples and lists)."""
    if isinstance(value, np.ndarray) and value.dtype.kind in "biuf":
        return [value]
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return [np.asarray(float(value))]
    if isinstance(value, (tuple, list)):
        return [array for item in value for array in _arrays(item)]
    return []


def _same(first: dict, second: dict) -> bool:
    if first.keys() != second.keys():
        return False
    for name in first:
        a, b = _arrays(first[name]), _arrays(second[name])
        if len(a) != len(b) or not all(
            x.shape == y.shape and np.array_equal(x, y, equal_nan=True)
            for x, y in zip(a, b, strict=True)
        ):
            return False
    return True


def _numeric_settings(estimator) -> list[str]:
    return [
        name
        for name, value in estimator.get_params().items()
        if isinstance(value, numbers.Real) and not isinstance(value, bool)
    ]


def check_estimator(estimator, fit_arguments: Callable[[], Sequence]) -> None:
    """Check that ``estimator`` keeps the estimator contract of the package.

    Args:
        estimator: An unfitted estimator (an instance, built with the settings to test).
        fit_arguments: Returns the positional arguments of ``fit`` (fresh ones each call).

    Raises:
        AssertionError: Naming the contract the estimator breaks.
    """
    kind = type(estimator).__name__
    parameters = [
        name for name in inspect.signature(type(estimator).__init__).parameters if name != "self"
    ]
    assert hasattr(estimator, "get_params"), f"{kind}: has no get_params()"
    settings = estimator.get_params()
    assert list(settings) == parameters, (
        f"{kind}: get_params() gives {list(settings)}, __init__ takes {parameters}"
    )
    rebuilt = type(estimator)(**copy.deepcopy(settings))
    assert repr(rebuilt) == repr(estimator), (
        f"{kind}: __init__ changes its settings ({rebuilt!r} from {estimator!r}); it must "
        "store them as given"
    )
    assert not _learned(estimator), (
        f"{kind}: learned attributes {sorted(_learned(estimator))} exist before fit"
    )
    fitted = estimator.fit(*fit_arguments())
    assert fitted is estimator, f"{kind}: fit returned {type(fitted).__name__}, not self"
    learned = _learned(estimator)
    assert learned, f"{kind}: fit set no learned attribute (a name ending in '_')"
    assert repr(estimator) == repr(rebuilt), f"{kind}: fit changed the settings"
    for name, value in learned.items():
        for array in _arrays(value):
            assert np.all(np.isfinite(array)), f"{kind}: learned {name} is not finite"
    again = type(estimator)(**copy.deepcopy(settings)).fit(*fit_arguments())
    assert _same(learned, _learned(again)), (
        f"{kind}: two fits with the same settings (random_state "
        f"{settings.get('random_state')!r}) learned different values"
    )
    for name in _numeric_settings(estimator):
        broken = type(estimator)(**{**copy.deepcopy(settings), name: "x"})
        try:
            broken.fit(*fit_arguments())
        except (ValueError, TypeError) as error:
            assert name in str(error), (
                f"{kind}: a string for {name} is refused, but the message does not name it: {error}"
            )
        else:
            raise AssertionError(f"{kind}: fit accepted the string 'x' for the setting {name}")

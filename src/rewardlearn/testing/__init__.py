"""Conformance checks shipped with the package, for every extension point.

As scikit-learn ships ``check_estimator`` and Gymnasium ``check_env``, these check that a
feedback type, a belief, an acquisition function or an estimator keeps the contracts the
rest of the library relies on; the test suite runs them over every registered one. Each
check raises ``AssertionError`` naming the contract that failed and returns None otherwise.

Checks live in one module per extension point and are loaded on first use, so importing
this package costs nothing.
"""

from __future__ import annotations

import importlib

_CHECKS = {
    "check_feedback": "rewardlearn.testing.feedback",
    "check_belief": "rewardlearn.testing.beliefs",
    "check_acquisition": "rewardlearn.testing.acquisitions",
    "check_estimator": "rewardlearn.testing.estimators",
}

__all__ = ["check_acquisition", "check_belief", "check_estimator", "check_feedback"]


def __getattr__(name: str):
    if name in _CHECKS:
        return getattr(importlib.import_module(_CHECKS[name]), name)
    raise AttributeError(f"module 'rewardlearn.testing' has no attribute {name!r}")

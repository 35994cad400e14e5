"""rewardlearn: learn what people want from how they behave and what they say.

The subpackages are importable as attributes: ``envs``, ``planning``, ``data``, ``metrics``,
``algorithms``, ``feedback``, ``inference``, ``active``, ``humans`` and ``teaching``. Importing
rewardlearn loads numpy and scipy only; plotting, the command line, gymnasium and torch load
when first used.
"""

from rewardlearn import (
    active,
    algorithms,
    data,
    envs,
    feedback,
    humans,
    inference,
    metrics,
    planning,
    teaching,
)
from rewardlearn.exceptions import ConvergenceWarning

__version__ = "0.1.0"

__all__ = [
    "ConvergenceWarning",
    "__version__",
    "active",
    "algorithms",
    "data",
    "envs",
    "feedback",
    "humans",
    "inference",
    "metrics",
    "planning",
    "teaching",
]

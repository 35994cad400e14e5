"""rewardlearn: learn what people want from how they behave and what they say.

The subpackages are importable as attributes: ``envs``, ``planning``, ``data``, ``metrics``,
``algorithms``, ``feedback``, ``inference``, ``teachers``, ``active``, ``humans``, ``teaching``,
``web`` (the browser front end), ``rewards`` (neural reward models, needing torch),
``language`` (sentence encoders and reward models over text), ``plotting`` (matplotlib) and
``sweep`` (grids of experiments), the last five imported on first use. Importing
rewardlearn loads numpy and scipy only; plotting, the command line, the web app, gymnasium
and torch load when first used.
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
    teachers,
    teaching,
)
from rewardlearn.exceptions import ConvergenceWarning

__version__ = "0.1.0"


def __getattr__(name: str):
    if name in ("web", "rewards", "language", "plotting", "sweep"):  # extras: on first use
        import importlib

        return importlib.import_module(f"rewardlearn.{name}")
    raise AttributeError(f"module 'rewardlearn' has no attribute {name!r}")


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
    "language",
    "metrics",
    "planning",
    "rewards",
    "teachers",
    "teaching",
    "web",
]

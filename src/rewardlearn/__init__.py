"""rewardlearn: learn what people want from how they behave and what they say.

The subpackages are importable as attributes: ``rewardlearn.envs``, ``rewardlearn.planning``,
``rewardlearn.data`` and ``rewardlearn.metrics``. Importing rewardlearn loads only numpy and
scipy; plotting, the command line and gymnasium load when first used.
"""

from rewardlearn import algorithms, data, envs, metrics, planning, teaching
from rewardlearn.exceptions import ConvergenceWarning

__version__ = "0.1.0"

__all__ = [
    "ConvergenceWarning",
    "__version__",
    "algorithms",
    "data",
    "envs",
    "metrics",
    "planning",
    "teaching",
]

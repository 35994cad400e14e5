"""Posterior inference over reward weights: beliefs from feedback, modes, and the samplers."""

from rewardlearn.inference import mh
from rewardlearn.inference.belief import (
    GaussianPrior,
    SampleBelief,
    SpherePrior,
    gaussian,
    posterior,
    unit_sphere,
)
from rewardlearn.inference.mode import Laplace, Mode, laplace, map_estimate, torch_map

__all__ = [
    "GaussianPrior",
    "Laplace",
    "Mode",
    "SampleBelief",
    "SpherePrior",
    "gaussian",
    "laplace",
    "map_estimate",
    "mh",
    "posterior",
    "torch_map",
    "unit_sphere",
]

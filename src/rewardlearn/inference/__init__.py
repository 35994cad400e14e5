"""Posterior inference over reward weights: beliefs from feedback and the MH samplers."""

from rewardlearn.inference import mh
from rewardlearn.inference.belief import (
    GaussianPrior,
    SampleBelief,
    SpherePrior,
    gaussian,
    posterior,
    unit_sphere,
)

__all__ = [
    "GaussianPrior",
    "SampleBelief",
    "SpherePrior",
    "gaussian",
    "mh",
    "posterior",
    "unit_sphere",
]

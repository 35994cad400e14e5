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
from rewardlearn.inference.particles import (
    ParticleBelief,
    particle_belief,
    pool_feedback,
    systematic_resample,
)

__all__ = [
    "GaussianPrior",
    "Laplace",
    "Mode",
    "ParticleBelief",
    "SampleBelief",
    "SpherePrior",
    "gaussian",
    "laplace",
    "map_estimate",
    "mh",
    "particle_belief",
    "pool_feedback",
    "posterior",
    "systematic_resample",
    "torch_map",
    "unit_sphere",
]

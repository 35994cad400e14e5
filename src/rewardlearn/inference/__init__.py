"""Posterior inference over reward weights: beliefs from feedback, modes, and the samplers."""

from rewardlearn.inference import driver, mh
from rewardlearn.inference.belief import (
    GaussianPrior,
    SampleBelief,
    SpherePrior,
    gaussian,
    posterior,
    unit_sphere,
)
from rewardlearn.inference.driver import run_chains
from rewardlearn.inference.mode import Laplace, Mode, laplace, map_estimate, torch_map
from rewardlearn.inference.particles import (
    ParticleBelief,
    particle_belief,
    pool_feedback,
    systematic_resample,
)
from rewardlearn.inference.protocol import Belief
from rewardlearn.inference.target import log_posterior

__all__ = [
    "Belief",
    "GaussianPrior",
    "Laplace",
    "Mode",
    "ParticleBelief",
    "SampleBelief",
    "SpherePrior",
    "driver",
    "gaussian",
    "laplace",
    "log_posterior",
    "map_estimate",
    "mh",
    "particle_belief",
    "pool_feedback",
    "posterior",
    "run_chains",
    "systematic_resample",
    "torch_map",
    "unit_sphere",
]

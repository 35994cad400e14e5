"""Posterior inference over reward weights: Metropolis-Hastings samplers in init/step form."""

from rewardlearn.inference import mh

__all__ = ["mh"]

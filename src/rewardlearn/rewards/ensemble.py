"""Ensembles of reward models: the mean reward and the members' spread as uncertainty.

Christiano et al. (2017) train an ensemble of reward predictors, each on a bootstrap
resample of the labelled comparisons, and ask about the segment pairs on which the members
disagree most; the standard deviation of the members' rewards is the uncertainty used here.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from torch import nn

from rewardlearn.rewards.networks import RewardModel, RewardNet, ShapedRewardNet

__all__ = ["RewardEnsemble", "make_ensemble"]


class RewardEnsemble(RewardModel):
    """K reward models whose mean is the reward and whose spread is the uncertainty.

    Args:
        members: At least one :class:`~rewardlearn.rewards.networks.RewardModel`, all on the
            same spaces.

    Raises:
        ValueError: For no members or members on different spaces.
        TypeError: For a member that is not a reward model.
    """

    def __init__(self, members: Sequence[RewardModel]) -> None:
        super().__init__()
        members = list(members) if isinstance(members, (list, tuple, nn.ModuleList)) else members
        if not isinstance(members, list) or not members:
            raise ValueError(
                f"members: expected a non-empty list of reward models, got {members!r}"
            )
        for index, member in enumerate(members):
            if not isinstance(member, RewardModel) or isinstance(member, RewardEnsemble):
                raise TypeError(
                    f"members: item {index} is a {type(member).__name__}, not a reward model"
                )
        first = members[0]
        for index, member in enumerate(members[1:], start=1):
            if member.config["observation_space"] != first.config["observation_space"] or (
                member.config["action_space"] != first.config["action_space"]
            ):
                raise ValueError(f"members: item {index} is on other spaces than item 0")
        self.members = nn.ModuleList(members)
        self.observation_space = first.observation_space
        self.action_space = first.action_space
        self.uses_action = any(member.uses_action for member in members)
        self.uses_next_obs = any(member.uses_next_obs for member in members)

    def __len__(self) -> int:
        return len(self.members)

    @property
    def config(self) -> dict:
        """The members' settings, each tagged with its class name, JSON-able."""
        return {
            "members": [
                {"class": type(member).__name__, "config": member.config} for member in self.members
            ]
        }

    def member_rewards(self, obs, acts=None, next_obs=None, dones=None) -> torch.Tensor:
        """``(K, batch)`` every member's rewards."""
        obs, acts, next_obs, dones = self._prepare(obs, acts, next_obs, dones)
        return torch.stack([member(obs, acts, next_obs, dones) for member in self.members])

    def forward(self, obs, acts=None, next_obs=None, dones=None) -> torch.Tensor:
        """``(batch,)`` the members' mean reward."""
        return self.member_rewards(obs, acts, next_obs, dones).mean(0)

    def predict_std(self, obs, acts=None, next_obs=None, dones=None) -> np.ndarray:
        """``(batch,)`` the members' standard deviation of the reward (population std)."""
        return self.predict_mean_std(obs, acts, next_obs, dones)[1]

    def predict_mean_std(self, obs, acts=None, next_obs=None, dones=None):
        """``(mean, std)``, each ``(batch,)``, of the members' rewards, without gradients."""
        rewards = np.stack([member.predict(obs, acts, next_obs, dones) for member in self.members])
        return rewards.mean(0), rewards.std(0)


def make_ensemble(
    observation_space,
    action_space,
    n_members: int = 3,
    *,
    shaped: bool = False,
    seed: int = 0,
    **settings,
) -> RewardEnsemble:
    """An ensemble of ``n_members`` differently seeded reward networks.

    Args:
        observation_space: A gymnasium ``Box`` or ``Discrete`` space.
        action_space: A gymnasium ``Box`` or ``Discrete`` space.
        n_members: Ensemble size K.
        shaped: Members are :class:`ShapedRewardNet` instead of :class:`RewardNet`.
        seed: Member k is seeded with ``seed + k``.
        **settings: Passed to every member's constructor (``kind``, ``hidden``, ...).
    """
    if isinstance(n_members, bool) or not isinstance(n_members, (int, np.integer)) or n_members < 1:
        raise ValueError(f"n_members: expected a positive integer, got {n_members!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"seed: expected an integer, got {seed!r}")
    cls = ShapedRewardNet if shaped else RewardNet
    return RewardEnsemble(
        [
            cls(observation_space, action_space, seed=int(seed) + k, **settings)
            for k in range(int(n_members))
        ]
    )

"""A gymnasium view of a :class:`TabularMDP`, for code that expects ``reset``/``step``."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from rewardlearn._validation import as_float_array, check_optional_positive_int
from rewardlearn.envs.mdp import TabularMDP, check_tabular_mdp

__all__ = ["TabularEnv"]


class TabularEnv(gym.Env):
    """Run a tabular MDP through the gymnasium API.

    Observations and actions are ``Discrete``. ``step`` pays ``R(s, a)`` for the state the
    action is taken in; taking an action in a terminal state ends the episode
    (``terminated``), and reaching the horizon truncates it, matching the planners.

    Args:
        mdp: The MDP to simulate.
        reward: ``(S,)`` or ``(S, A)`` reward; defaults to ``mdp.reward(mdp.true_weights)``.
        horizon: Truncation length; defaults to ``mdp.horizon`` (None: never truncate).
    """

    metadata = {"render_modes": []}  # noqa: RUF012 - gymnasium's class attribute

    def __init__(self, mdp: TabularMDP, reward=None, horizon: int | None = None) -> None:
        check_tabular_mdp(mdp)
        horizon = check_optional_positive_int(horizon, "horizon")
        if reward is None:
            if mdp.true_weights is None:
                raise ValueError("reward: the MDP has no true_weights, so a reward must be given")
            reward = mdp.reward(mdp.true_weights)
        reward = as_float_array(reward, "reward", ndim=(1, 2))
        if reward.shape not in ((mdp.n_states,), (mdp.n_states, mdp.n_actions)):
            raise ValueError(
                f"reward: expected shape ({mdp.n_states},) or ({mdp.n_states}, {mdp.n_actions}), "
                f"got {reward.shape}"
            )
        self.mdp = mdp
        self._reward = np.broadcast_to(
            reward if reward.ndim == 2 else reward[:, None], (mdp.n_states, mdp.n_actions)
        )
        self.horizon = mdp.horizon if horizon is None else horizon
        self.observation_space = gym.spaces.Discrete(mdp.n_states)
        self.action_space = gym.spaces.Discrete(mdp.n_actions)
        self._state = 0
        self._t = 0

    def reset(self, *, seed: int | None = None, options=None):
        """Start an episode from the MDP's initial distribution."""
        super().reset(seed=seed)
        self._state = int(self.np_random.choice(self.mdp.n_states, p=self.mdp.initial))
        self._t = 0
        return self._state, {}

    def step(self, action):
        """Take ``action``; returns ``(state, reward, terminated, truncated, info)``."""
        if not self.action_space.contains(action):
            raise ValueError(
                f"action: expected an integer in [0, {self.mdp.n_actions}), got {action!r}"
            )
        s, a = self._state, int(action)
        reward = float(self._reward[s, a])
        terminated = bool(self.mdp.terminal[s])
        if not terminated:
            row = s * self.mdp.n_actions + a
            start, stop = self.mdp.transitions.indptr[row : row + 2]
            probabilities = self.mdp.transitions.data[start:stop]
            choice = self.np_random.choice(stop - start, p=probabilities / probabilities.sum())
            self._state = int(self.mdp.transitions.indices[start + choice])
        self._t += 1
        truncated = self.horizon is not None and self._t >= self.horizon and not terminated
        return self._state, reward, terminated, truncated, {}

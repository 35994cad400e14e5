"""Disturbance-based reward extrapolation, D-REX (Brown, Goo & Niekum, CoRL 2019).

"Better-than-demonstrator imitation learning via automatically-ranked demonstrations":
T-REX needs ranked demonstrations; D-REX makes the ranking itself. A behavioural-cloning
policy is fitted to the unranked demonstrations and rolled out with epsilon-greedy noise
over a schedule of noise levels (sec. 4: with probability epsilon a uniformly random
action, else the BC action). Rollouts with more noise are assumed worse (rank ``-epsilon``;
the demonstrations themselves, as in the paper, rank above every noise level), and
:class:`~rewardlearn.algorithms.trex.TREX` learns a reward from these automatic rankings
(Brown et al. 2019, eq. 1). The noise-performance data (true return against epsilon, their
fig. 2) shows how well the assumption held. Needs PyTorch and stable-baselines3 (the
``deep`` extra), imported by ``fit``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rewardlearn._validation import (
    as_float_array,
    as_rng,
    check_bool,
    check_optional_positive_int,
    check_positive,
    check_positive_int,
    check_positive_ints,
)
from rewardlearn.algorithms._base import EstimatorMixin
from rewardlearn.algorithms._trex_fit import (
    _seed,
    check_demonstrations,
    check_env,
    check_settings,
    predicted_returns,
)
from rewardlearn.algorithms.trex import TREX

__all__ = ["DREX"]

_TREX_SETTINGS = tuple(name for name in TREX().get_params() if name != "random_state")


def _check_schedule(schedule) -> np.ndarray:
    if isinstance(schedule, (str, bytes)) or not isinstance(schedule, (Sequence, np.ndarray)):
        raise TypeError(f"noise_schedule: expected a sequence of numbers, got {schedule!r}")
    levels = as_float_array(schedule, "noise_schedule", ndim=1)
    if len(levels) == 0 or levels.min() < 0 or levels.max() > 1:
        raise ValueError(
            f"noise_schedule: expected noise levels (probabilities) in [0, 1], got {schedule!r}"
        )
    if len(np.unique(levels)) != len(levels):
        raise ValueError(f"noise_schedule: expected distinct noise levels, got {schedule!r}")
    return levels


def _random_action(space, generator):
    """A uniformly random action of a Discrete or bounded Box space, drawn from ``generator``."""
    if hasattr(space, "n"):
        return int(space.start + generator.integers(space.n))
    if not (np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))):
        raise ValueError(f"env: epsilon-greedy noise needs a bounded Box action space, got {space}")
    return generator.uniform(space.low, space.high).astype(space.dtype)


def noisy_policy(bc, space, epsilon: float, generator):
    """``obs -> action``: a random action with probability ``epsilon``, else BC's (sec. 4)."""

    def act(observation):
        if generator.random() < epsilon:
            return _random_action(space, generator)
        action = bc.act(np.asarray(observation, dtype=np.float64))
        if hasattr(space, "n"):
            return action
        return np.clip(np.asarray(action, dtype=space.dtype), space.low, space.high)

    return act


class DREX(EstimatorMixin):
    """T-REX on rollouts of a noise-injected behavioural-cloning policy, ranked by noise.

    Args:
        noise_schedule: Noise levels epsilon, each in ``[0, 1]`` (the paper's five).
        n_rollouts: Rollouts K per noise level.
        include_demonstrations: Rank the demonstrations above every noise level (as the
            paper does) and draw snippets from them too.
        rollout_horizon: Cut rollouts after this many steps (None: the env's own limit).
        bc_hidden: Hidden widths of the BC policy.
        bc_epochs: BC training epochs.
        bc_lr: BC Adam learning rate.
        n_pairs, snippet_length, label_noise, pad_terminated, ensemble_size: As T-REX's.
        reward_kind, reward_hidden, reward_epochs, reward_batch_size, reward_lr: As T-REX's.
        reward_weight_decay, learner, total_timesteps, normalize_reward: As T-REX's.
        absorbing_reward, n_envs, learner_kwargs: As
            :class:`~rewardlearn.algorithms.trex.TREX`'s.
        random_state: Seed of BC, the rollouts, the snippets, the networks and the learner.

    Attributes:
        bc_: The fitted :class:`~rewardlearn.algorithms.neural_bc.NeuralBehavioralCloning`.
        rollouts_: The noisy rollouts (:class:`~rewardlearn.data.Trajectory`), level by level.
        noise_levels_: ``(n_levels,)`` the noise schedule.
        rollout_noise_: ``(n_rollouts,)`` the epsilon of each rollout.
        noise_returns_: ``(n_levels,)`` mean true return of the rollouts at each level
            (the noise-performance curve; NaN where rewards are unknown).
        ranks_: The automatic ranks: ``-epsilon`` per rollout, then 1 per demonstration.
        reward_, policy_, snippets_, labels_: As :class:`~rewardlearn.algorithms.trex.TREX`.
        reward_losses_, train_accuracy_, absorbing_rule_, reward_shift_: As
            :class:`~rewardlearn.algorithms.trex.TREX`.
    """

    def __init__(
        self,
        *,
        noise_schedule: Sequence[float] = (1.0, 0.75, 0.5, 0.25, 0.02),
        n_rollouts: int = 5,
        include_demonstrations: bool = True,
        rollout_horizon: int | None = None,
        bc_hidden: Sequence[int] = (64, 64),
        bc_epochs: int = 40,
        bc_lr: float = 3e-3,
        n_pairs: int = 2000,
        snippet_length: int = 20,
        label_noise: float = 0.0,
        pad_terminated: bool = True,
        ensemble_size: int = 3,
        reward_kind: str = "state",
        reward_hidden: Sequence[int] = (64, 64),
        reward_epochs: int = 10,
        reward_batch_size: int = 64,
        reward_lr: float = 1e-3,
        reward_weight_decay: float = 0.0,
        learner="ppo",
        total_timesteps: int = 0,
        normalize_reward: bool = True,
        absorbing_reward: str = "auto",
        n_envs: int = 4,
        learner_kwargs: dict | None = None,
        random_state=None,
    ) -> None:
        self.noise_schedule = noise_schedule
        self.n_rollouts = n_rollouts
        self.include_demonstrations = include_demonstrations
        self.rollout_horizon = rollout_horizon
        self.bc_hidden = bc_hidden
        self.bc_epochs = bc_epochs
        self.bc_lr = bc_lr
        self.n_pairs = n_pairs
        self.snippet_length = snippet_length
        self.label_noise = label_noise
        self.pad_terminated = pad_terminated
        self.ensemble_size = ensemble_size
        self.reward_kind = reward_kind
        self.reward_hidden = reward_hidden
        self.reward_epochs = reward_epochs
        self.reward_batch_size = reward_batch_size
        self.reward_lr = reward_lr
        self.reward_weight_decay = reward_weight_decay
        self.learner = learner
        self.total_timesteps = total_timesteps
        self.normalize_reward = normalize_reward
        self.absorbing_reward = absorbing_reward
        self.n_envs = n_envs
        self.learner_kwargs = learner_kwargs
        self.random_state = random_state

    def fit(self, env, demonstrations) -> DREX:
        """Clone, roll out with noise, rank by noise, and run T-REX on the rankings.

        Args:
            env: A gymnasium env id or env with ``Box`` or ``Discrete`` spaces (a Box action
                space must be bounded, for the random actions).
            demonstrations: Unranked :class:`rewardlearn.data.Trajectory` objects.

        Returns:
            self.

        Raises:
            ValueError: Naming ``noise_schedule`` (a level outside [0, 1]),
                ``snippet_length`` or another setting, or ``demonstrations``.
            TypeError: Naming ``env`` for spaces other than Box/Discrete.
        """
        from rewardlearn.algorithms.neural_bc import NeuralBehavioralCloning
        from rewardlearn.data.gym_rollouts import gym_rollouts

        levels = _check_schedule(self.noise_schedule)
        n_rollouts = check_positive_int(self.n_rollouts, "n_rollouts")
        include = check_bool(self.include_demonstrations, "include_demonstrations")
        horizon = check_optional_positive_int(self.rollout_horizon, "rollout_horizon")
        bc_hidden = check_positive_ints(self.bc_hidden, "bc_hidden")
        bc_epochs = check_positive_int(self.bc_epochs, "bc_epochs")
        bc_lr = check_positive(self.bc_lr, "bc_lr")
        rng = as_rng(self.random_state, "random_state")
        trex = TREX(**{name: getattr(self, name) for name in _TREX_SETTINGS}, random_state=0)
        check_settings(trex)  # before any rollout; TREX.fit checks them again
        if not include and len(levels) < 2:
            raise ValueError(
                "noise_schedule: without the demonstrations at least two noise levels are "
                f"needed to rank anything, got {self.noise_schedule!r}"
            )
        env, _ = check_env(env)
        demonstrations = check_demonstrations(env, demonstrations)
        self.bc_ = NeuralBehavioralCloning(
            hidden=bc_hidden, epochs=bc_epochs, lr=bc_lr, random_state=_seed(rng)
        ).fit(env, demonstrations)
        rollouts, noise = [], []
        for epsilon in levels:
            act = noisy_policy(self.bc_, env.action_space, float(epsilon), rng)
            rollouts += gym_rollouts(env, act, n_rollouts, horizon=horizon, rng=_seed(rng))
            noise += [float(epsilon)] * n_rollouts
        self.rollouts_, self.noise_levels_ = rollouts, levels
        self.rollout_noise_ = np.asarray(noise)
        returns = np.array([np.nan if t.rewards is None else t.rewards.sum() for t in rollouts])
        self.noise_returns_ = returns.reshape(len(levels), n_rollouts).mean(axis=1)
        ranked = rollouts + (list(demonstrations) if include else [])
        ranks = np.concatenate([-self.rollout_noise_, np.ones(len(ranked) - len(rollouts))])
        trex.random_state = _seed(rng)
        trex.fit(env, ranked, ranks)
        for name in ("reward_", "policy_", "snippets_", "labels_", "ranks_", "reward_losses_",
                     "absorbing_rule_", "reward_shift_"):  # fmt: skip
            setattr(self, name, getattr(trex, name))
        self.train_accuracy_ = trex.train_accuracy_
        return self

    def predict_returns(self, trajectories):
        """``(n,)`` the learned reward summed over each whole trajectory (for ranking them)."""
        if not hasattr(self, "reward_"):
            raise ValueError("DREX: not fitted yet; call fit first")
        return predicted_returns(self.reward_, trajectories)

"""Generative adversarial imitation learning (Ho & Ermon 2016), on stable-baselines3 learners.

A discriminator ``D(s, a) = sigmoid(d(s, a))`` is trained with the logistic loss to give
expert pairs 1 and the learner's pairs 0 (Ho & Ermon 2016, eq. 17, with the labels swapped),
and the learner maximises the reward ``-log(1 - D(s, a)) = softplus(d(s, a))``, the paper's
cost ``log D_pi(s, a)`` with ``D_pi = 1 - D``. That reward is positive, so its gradient does
not vanish where the learner is still far from the expert (``D`` near 0), which the
alternative ``log D - log(1 - D) = d(s, a)`` (unbounded below, the AIRL form) does not
promise; it is also a bonus for staying alive, which helps tasks whose episodes end on
failure (CartPole) and hurts those whose episodes end on success. Needs PyTorch, gymnasium
and stable-baselines3 (the ``deep`` extra).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rewardlearn.algorithms._adversarial import AdversarialEstimator, _modules

__all__ = ["GAIL"]


class GAIL(AdversarialEstimator):
    """GAIL: a learner trained on the rewards of a discriminator of expert transitions.

    Args:
        learner: ``"ppo"``, ``"a2c"`` (on-policy; rollouts collected by the learner),
            ``"sac"``, ``"td3"`` or ``"dqn"`` (off-policy; the replay buffer is relabelled
            after each discriminator update), a stable-baselines3 algorithm class, or a
            factory ``learner(venv, seed) -> BaseAlgorithm``.
        learner_kwargs: Keyword arguments of the algorithm class (with a name or class).
        total_timesteps: Environment steps of the learner.
        n_envs: Copies of the environment stepped together.
        round_timesteps: Learner steps between discriminator updates; by default one
            rollout of an on-policy learner (``n_steps * n_envs``), 1000 steps otherwise.
        hidden: Hidden layer widths of the discriminator.
        disc_lr: Adam learning rate of the discriminator.
        n_disc_updates_per_round: Discriminator minibatch steps per round.
        demo_batch_size: Expert transitions per minibatch (and as many of the learner's).
        random_state: Seed of the discriminator, the learner and the environments.

    Attributes:
        reward_: The learned reward, a ``rewardlearn.rewards.RewardModel`` whose ``predict(obs,
            acts, next_obs, dones)`` gives ``-log(1 - D(s, a))`` ``(n,)`` for numpy arrays
            ``(n, d)``, ``(n,)`` or ``(n, k)``, ``(n, d)``, ``(n,)``.
        discriminator_: The logit ``d(s, a)`` of ``D``, a ``rewardlearn.rewards.RewardNet``.
        policy_: The trained stable-baselines3 model.
        history_: ``timesteps``, ``disc_loss``, ``disc_accuracy`` and ``true_return`` (the
            mean environment return of the episodes finished in the round; NaN if none),
            one entry ``(rounds,)`` per round.
    """

    def __init__(
        self,
        *,
        learner="ppo",
        learner_kwargs: dict | None = None,
        total_timesteps: int = 100_000,
        n_envs: int = 8,
        round_timesteps: int | None = None,
        hidden: Sequence[int] = (32, 32),
        disc_lr: float = 1e-3,
        n_disc_updates_per_round: int = 4,
        demo_batch_size: int = 128,
        random_state=None,
    ) -> None:
        self.learner = learner
        self.learner_kwargs = learner_kwargs
        self.total_timesteps = total_timesteps
        self.n_envs = n_envs
        self.round_timesteps = round_timesteps
        self.hidden = hidden
        self.disc_lr = disc_lr
        self.n_disc_updates_per_round = n_disc_updates_per_round
        self.demo_batch_size = demo_batch_size
        self.random_state = random_state

    def _build(self, env, expert, seed, settings) -> None:
        torch, _, (RewardNet, _, SoftplusReward, _), _, _ = _modules()
        self._d = RewardNet(
            env.observation_space, env.action_space, kind="state_action",
            hidden=settings["hidden"], seed=seed,
        )  # fmt: skip
        self._reward = SoftplusReward(self._d)
        self._torch = torch

    def _discriminator_parameters(self):
        return self._d.parameters()

    def _logits(self, batch):
        return self._d(*(self._torch.as_tensor(batch[k]) for k in ("obs", "acts")))

    def _policy_reward(self, obs, acts, next_obs, dones) -> np.ndarray:
        return self._reward.predict(obs, acts, next_obs, dones)

    def _finish(self) -> None:
        self.discriminator_, self.reward_ = self._d, self._reward
        del self._d, self._reward, self._torch

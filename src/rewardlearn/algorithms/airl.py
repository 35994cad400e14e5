"""Adversarial inverse reinforcement learning (Fu, Luo & Levine 2018), on stable-baselines3.

The discriminator has the form of the learner's own likelihood ratio (Fu et al. 2018, eq. 3;
Finn et al. 2016):

    D(s, a, s') = exp f(s, a, s') / (exp f(s, a, s') + pi(a | s)),
    f(s, a, s') = g(s[, a]) + gamma h(s') (1 - done) - h(s)            (eq. 4)

so its logit is ``f - log pi(a | s)``, with ``log pi`` from the current stable-baselines3
policy (``policy.get_distribution(obs).log_prob(actions)``, held fixed in the discriminator
step). It is trained with the logistic loss, expert transitions labelled 1. By default the
learner maximises ``log D - log(1 - D) = f - log pi``, the entropy-regularised reward whose
optimum is the expert's policy (sec. 5). ``g`` is the reward recovered up to shaping: with
``state_only=True`` it depends on the state alone, the form the paper shows to be
disentangled from the dynamics and to transfer (sec. 5, Theorem 5.1). Needs PyTorch,
gymnasium and stable-baselines3 (the ``deep`` extra); the networks are those of
:mod:`rewardlearn.rewards`.

Unlike GAIL's ``-log(1 - D)``, ``f - log pi`` is negative where the learner is unlike the
expert, so in a task that ends an episode on failure (CartPole) ending early pays until the
learner is close to the expert; the paper's tasks have fixed horizons. ``policy_reward=
"softplus"`` gives the learner ``-log(1 - D)`` instead (the Jensen-Shannon rather than the
reverse-KL match of Ghasemipour et al. 2019), with the same discriminator and reward
``g``. The end of an episode is treated as an absorbing state with a learned reward, after
Kostrikov et al. (2019, sec. 4.2): with ``terminal_reward`` (the default) a learned constant
is added to ``g`` on transitions that end an episode, so ``g`` can say whether ending is
worse than going on.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rewardlearn._validation import (
    check_bool,
    check_choice,
    check_positive_ints,
    check_unit_interval,
)
from rewardlearn.algorithms._adversarial import AdversarialEstimator, _modules

__all__ = ["AIRL"]

POLICY_REWARDS = ("logit", "softplus")


class AIRL(AdversarialEstimator):
    """AIRL: a shaped reward ``f = g + gamma h' - h`` learned as a policy-ratio discriminator.

    Args:
        learner: ``"ppo"`` or ``"a2c"`` (an on-policy learner whose policy gives
            ``log pi(a | s)``), a stable-baselines3 on-policy algorithm class, or a factory
            ``learner(venv, seed) -> OnPolicyAlgorithm``.
        learner_kwargs: Keyword arguments of the algorithm class (with a name or class).
        total_timesteps: Environment steps of the learner.
        n_envs: Copies of the environment stepped together.
        round_timesteps: Learner steps between discriminator updates; by default one
            rollout (``n_steps * n_envs``).
        hidden: Hidden layer widths of the reward ``g``.
        potential_hidden: Hidden layer widths of the shaping potential ``h``.
        gamma: Discount of the shaping term; by default the learner's.
        state_only: Whether ``g`` depends on the state alone (``g(s)``) or on ``(s, a)``.
        terminal_reward: Learn a constant added to ``g`` on transitions that end the
            episode, the value of the absorbing state (Kostrikov et al. 2019), so ``reward_``
            tells a fresh learner that ending early costs what it cost the imitator
            (:class:`rewardlearn.rewards.ShapedRewardNet`).
        policy_reward: What the learner maximises: ``"logit"``, ``log D - log(1 - D) =
            f - log pi`` (the paper's, a reverse-KL match of occupancies; Ghasemipour et al.
            2019), or ``"softplus"``, ``-log(1 - D)`` (GAIL's, a Jensen-Shannon match),
            which is positive and so does not make ending an episode early pay.
        disc_lr: Adam learning rate of ``g`` and ``h``.
        n_disc_updates_per_round: Discriminator minibatch steps per round.
        demo_batch_size: Expert transitions per minibatch (and as many of the learner's).
        random_state: Seed of the networks, the learner and the environments.

    Attributes:
        reward_: The learned reward ``g`` (for transfer), a ``RewardModel`` whose
            ``predict(obs, acts, next_obs, dones)`` gives ``(n,)`` for numpy arrays
            ``(n, d)``, ``(n,)`` or ``(n, k)``, ``(n, d)``, ``(n,)``.
        shaped_reward_: ``f(s, a, s')``, a ``rewardlearn.rewards.ShapedRewardNet``.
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
        potential_hidden: Sequence[int] = (32, 32),
        gamma: float | None = None,
        state_only: bool = True,
        terminal_reward: bool = True,
        policy_reward: str = "logit",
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
        self.potential_hidden = potential_hidden
        self.gamma = gamma
        self.state_only = state_only
        self.terminal_reward = terminal_reward
        self.policy_reward = policy_reward
        self.disc_lr = disc_lr
        self.n_disc_updates_per_round = n_disc_updates_per_round
        self.demo_batch_size = demo_batch_size
        self.random_state = random_state

    def _check_settings(self) -> dict:
        settings = super()._check_settings()
        settings["potential_hidden"] = check_positive_ints(
            self.potential_hidden, "potential_hidden"
        )
        if self.gamma is not None:
            settings["gamma"] = check_unit_interval(self.gamma, "gamma")
        settings["state_only"] = check_bool(self.state_only, "state_only")
        settings["terminal_reward"] = check_bool(self.terminal_reward, "terminal_reward")
        check_choice(self.policy_reward, "policy_reward", POLICY_REWARDS)
        return settings

    def _check_learner(self, model) -> None:
        if not (hasattr(model, "rollout_buffer") and hasattr(model.policy, "get_distribution")):
            raise ValueError(
                f"learner: AIRL needs an on-policy learner with a stochastic policy (PPO, A2C), "
                f"got {type(model).__name__}"
            )

    def _build(self, env, expert, seed, settings) -> None:
        torch, _, (_, ShapedRewardNet, _, BaseReward), _, _ = _modules()
        self._f = ShapedRewardNet(
            env.observation_space,
            env.action_space,
            gamma=float(settings.get("gamma", self.policy_.gamma)),
            use_action=not settings["state_only"],
            terminal_reward=settings["terminal_reward"],
            hidden=settings["hidden"],
            potential_hidden=settings["potential_hidden"],
            seed=seed,
        )
        self._g, self._torch = BaseReward(self._f), torch

    def _discriminator_parameters(self):
        return self._f.parameters()

    def _log_pi(self, obs, acts):
        """``log pi(a | s)`` ``(n,)`` of the current policy, without gradient."""
        policy = self.policy_.policy
        with self._torch.no_grad():
            obs_tensor = policy.obs_to_tensor(np.asarray(obs, dtype=np.float32))[0]
            actions = self._torch.as_tensor(np.asarray(acts), device=policy.device)
            return policy.get_distribution(obs_tensor).log_prob(actions).double().cpu()

    def _logits(self, batch):
        tensors = [self._torch.as_tensor(batch[k]) for k in ("obs", "acts", "next_obs", "dones")]
        return self._f(*tensors).double() - self._log_pi(batch["obs"], batch["acts"])

    def _policy_reward(self, obs, acts, next_obs, dones) -> np.ndarray:
        logit = self._f.predict(obs, acts, next_obs, dones) - self._log_pi(obs, acts).numpy()
        return logit if self.policy_reward == "logit" else np.logaddexp(0.0, logit)

    def _finish(self) -> None:
        self.reward_, self.shaped_reward_ = self._g, self._f
        del self._f, self._g, self._torch

"""Self-supervised reward regression, SSRR (Chen, Paleja & Gombolay, CoRL 2020).

"Learning from suboptimal demonstration via self-supervised reward regression": D-REX
ranks noise-injected rollouts by their noise alone; SSRR also asks how much worse each
noise level is. An initial reward and policy come from AIRL on the suboptimal
demonstrations (sec. 4.1; :class:`~rewardlearn.algorithms.airl.AIRL`, whose reward is
``g(s)`` with a learned constant on terminating transitions). The initial policy is rolled
out with epsilon-greedy noise over a schedule of noise levels (sec. 4.2; as in D-REX, with
probability epsilon a uniformly random action), each rollout is scored by the initial
reward, and a sigmoid of the noise (eq. 4)

    R(eps) = c / (1 + exp(-k (eps - x0))) + y0

is fitted to these noise-return pairs: the noise-performance curve, which smooths the
noisy initial reward. A new reward network (an ensemble) is then regressed onto the curve
(sec. 4.3, eq. 5): the summed reward of a snippet of ``l`` steps of a rollout of ``T``
steps at noise ``eps`` is fitted by least squares to ``R(eps) l / T``. Optionally a policy
is trained on the learned reward by an SB3 learner (sec. 4.4). The numerical steps are in
:mod:`rewardlearn.algorithms._ssrr_fit`; :func:`fit_noise_curve` and :func:`noise_curve`
are public.

SSRR is only as good as the initial reward's noise-performance curve. In a task that ends
episodes on failure, AIRL's ``g`` is known only up to a constant (the shaping term absorbs
it; Fu et al. 2018, sec. 5) besides its learned terminal value, so a sum of ``g`` over
episodes of different lengths can rank them by length either way. On CartPole-v1 from
demonstrations that fall too, measured: ``g`` about -1 per step, a terminal value about
-0.1, AIRL's returns rising with noise, and SSRR as in the paper faithfully regressing onto
that inverted curve (``absorbing_reward="none"``: Spearman -0.94 to -0.97 with the true
returns of held-out episodes, random_state 0-2). By default (``"auto"``) the constant is
anchored as T-REX's is (:class:`~rewardlearn.algorithms.trex.TREX`), from the noise
ranking the method already assumes: noisier rollouts end sooner there, so every step
scored is shifted to earn at least what ending does, and the same runs rank the held-out
episodes with Spearman 0.94 to 0.96 (``tests/algorithms/test_ssrr.py``). Needs PyTorch and
stable-baselines3 (the ``deep`` extra), imported by ``fit``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rewardlearn._validation import (
    as_rng,
    check_bool,
    check_choice,
    check_nonnegative,
    check_nonnegative_int,
    check_optional_positive_int,
    check_positive,
    check_positive_int,
    check_positive_ints,
)
from rewardlearn.algorithms._base import EstimatorMixin
from rewardlearn.algorithms._ssrr_fit import (
    fit_noise_curve,
    noise_curve,
    regress_reward,
    regression_snippets,
)
from rewardlearn.algorithms._trex_fit import (
    _LEARNERS,
    ABSORBING_RULES,
    _seed,
    absorbing_rule,
    absorbing_shift,
    check_demonstrations,
    check_env,
    predicted_returns,
    step_rewards,
    train_policy,
)
from rewardlearn.algorithms.drex import _check_schedule, noisy_policy

__all__ = ["SSRR", "fit_noise_curve", "noise_curve"]

INITIAL_POLICIES = ("airl", "bc")


class _Greedy:
    """``act(obs)``: the deterministic action of a stable-baselines3 model."""

    def __init__(self, model, discrete: bool) -> None:
        self.model, self.discrete = model, discrete

    def act(self, observation):
        action = self.model.predict(observation, deterministic=True)[0]
        return int(action) if self.discrete else np.asarray(action)


class SSRR(EstimatorMixin):
    """A reward regressed onto the noise-performance curve of an AIRL reward.

    Args:
        airl_timesteps: Environment steps of the AIRL learner (the initial reward).
        airl_kwargs: Other settings of :class:`~rewardlearn.algorithms.airl.AIRL` (a dict;
            None: its defaults). Its ``random_state`` is drawn from this one's.
        absorbing_reward: Where the initial reward's 0 (the reward after an episode's end)
            sits before the rollouts are scored, since AIRL's ``g`` is known only up to a
            constant: as :class:`~rewardlearn.algorithms.trex.TREX`'s, with the rollouts
            ranked by their noise (less noise ranks higher), so ``"auto"`` is ``"lowest"``
            where noisier rollouts end sooner (falls) and ``"highest"`` where they end
            later (goals missed). ``"none"`` (the paper's) scores them by ``g`` as learned.
            Anchoring takes a constant ``g`` to 0, so it only helps a ``g`` that varies.
        initial_policy: ``"airl"`` (the AIRL learner, as the paper) or ``"bc"`` (a
            :class:`~rewardlearn.algorithms.neural_bc.NeuralBehavioralCloning` policy, as
            D-REX) to roll out with noise.
        noise_schedule: Noise levels epsilon in ``[0, 1]``, at least four distinct (the
            sigmoid has four parameters).
        n_rollouts: Rollouts per noise level.
        rollout_horizon: Cut rollouts after this many steps (None: the env's own limit).
        n_snippets: Snippets regressed on.
        snippet_length: Steps per snippet L; at most the length of every rollout that did
            not terminate (a terminated one is padded by absorbing steps without reward).
        ensemble_size: Reward networks K, each fitted to a bootstrap resample.
        reward_kind: ``"state"``, ``"state_action"`` or ``"transition"``.
        reward_hidden: Hidden widths of each network.
        reward_epochs: Passes over the snippets.
        reward_batch_size: Snippets per gradient step.
        reward_lr: Adam learning rate.
        reward_weight_decay: Adam's L2 penalty.
        learner: ``"ppo"``, ``"a2c"``, ``"sac"``, ``"td3"``, ``"dqn"`` or an SB3 class.
        total_timesteps: Steps of RL on the learned reward; 0 learns the reward only.
        normalize_reward: Divide the learned reward by a running std before the learner.
        n_envs: Parallel envs of the learner.
        learner_kwargs: Keyword arguments of the learner (None: its defaults).
        random_state: Seed of AIRL, the rollouts, the snippets, the networks and the learner.

    Attributes:
        airl_: The fitted :class:`~rewardlearn.algorithms.airl.AIRL`.
        initial_reward_: AIRL's ``reward_``.
        noise_levels_: ``(n_levels,)`` the noise schedule.
        rollouts_: The noisy rollouts (:class:`~rewardlearn.data.Trajectory`), level by level.
        rollout_noise_: ``(n,)`` the epsilon of each rollout.
        noise_returns_: ``(n,)`` each rollout's return under ``initial_reward_`` less
            ``initial_reward_shift_`` per step.
        absorbing_rule_: The rule ``absorbing_reward`` resolved to.
        initial_reward_shift_: The constant taken off every step of ``initial_reward_``.
        curve_params_: ``(4,)`` the fitted ``(c, k, x0, y0)`` of eq. 4.
        snippets_: The :class:`~rewardlearn.rewards.Segments` regressed on.
        snippet_targets_: ``(n_snippets,)`` their targets ``R(eps) l / T``.
        regression_losses_: ``(K, reward_epochs)`` mean squared error per snippet.
        reward_: The fitted :class:`~rewardlearn.rewards.RewardEnsemble`.
        policy_: The SB3 learner trained on ``reward_``, or None when ``total_timesteps`` is 0.
    """

    def __init__(
        self,
        *,
        airl_timesteps: int = 100_000,
        airl_kwargs: dict | None = None,
        absorbing_reward: str = "auto",
        initial_policy: str = "airl",
        noise_schedule: Sequence[float] = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0),
        n_rollouts: int = 5,
        rollout_horizon: int | None = None,
        n_snippets: int = 2000,
        snippet_length: int = 20,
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
        n_envs: int = 4,
        learner_kwargs: dict | None = None,
        random_state=None,
    ) -> None:
        self.airl_timesteps = airl_timesteps
        self.airl_kwargs = airl_kwargs
        self.absorbing_reward = absorbing_reward
        self.initial_policy = initial_policy
        self.noise_schedule = noise_schedule
        self.n_rollouts = n_rollouts
        self.rollout_horizon = rollout_horizon
        self.n_snippets = n_snippets
        self.snippet_length = snippet_length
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
        self.n_envs = n_envs
        self.learner_kwargs = learner_kwargs
        self.random_state = random_state

    def _check_settings(self) -> dict:
        from rewardlearn.rewards.networks import KINDS

        s = {
            "airl_timesteps": check_positive_int(self.airl_timesteps, "airl_timesteps"),
            "initial_policy": check_choice(self.initial_policy, "initial_policy", INITIAL_POLICIES),
            "absorbing_reward": check_choice(
                self.absorbing_reward, "absorbing_reward", ABSORBING_RULES
            ),
            "levels": _check_schedule(self.noise_schedule),
            "n_rollouts": check_positive_int(self.n_rollouts, "n_rollouts"),
            "horizon": check_optional_positive_int(self.rollout_horizon, "rollout_horizon"),
            "n_snippets": check_positive_int(self.n_snippets, "n_snippets"),
            "snippet_length": check_positive_int(self.snippet_length, "snippet_length"),
            "ensemble_size": check_positive_int(self.ensemble_size, "ensemble_size"),
            "reward_kind": check_choice(self.reward_kind, "reward_kind", KINDS),
            "reward_hidden": check_positive_ints(self.reward_hidden, "reward_hidden"),
            "reward_epochs": check_positive_int(self.reward_epochs, "reward_epochs"),
            "reward_batch_size": check_positive_int(self.reward_batch_size, "reward_batch_size"),
            "reward_lr": check_positive(self.reward_lr, "reward_lr"),
            "reward_weight_decay": check_nonnegative(
                self.reward_weight_decay, "reward_weight_decay"
            ),
            "total_timesteps": check_nonnegative_int(self.total_timesteps, "total_timesteps"),
            "normalize_reward": check_bool(self.normalize_reward, "normalize_reward"),
            "n_envs": check_positive_int(self.n_envs, "n_envs"),
        }
        if len(s["levels"]) < 4:
            raise ValueError(
                "noise_schedule: the sigmoid of eq. 4 has four parameters, so at least four "
                f"noise levels are needed, got {self.noise_schedule!r}"
            )
        if s["horizon"] is not None and s["snippet_length"] > s["horizon"]:
            raise ValueError(
                f"snippet_length: {s['snippet_length']} steps do not fit rollouts cut at "
                f"rollout_horizon {s['horizon']}"
            )
        for name in ("airl_kwargs", "learner_kwargs"):
            value = getattr(self, name)
            if value is not None and not isinstance(value, dict):
                raise TypeError(f"{name}: expected a dict or None, got {value!r}")
        for name in ("total_timesteps", "random_state"):
            if name in (self.airl_kwargs or {}):
                raise ValueError(
                    f"airl_kwargs: AIRL's {name} is set by SSRR (airl_timesteps, random_state)"
                )
        learner = self.learner
        if isinstance(learner, str):
            s["learner"] = check_choice(learner.lower(), "learner", _LEARNERS)
        elif isinstance(learner, type) and hasattr(learner, "learn"):
            s["learner"] = learner
        else:
            raise TypeError(
                f"learner: expected one of {_LEARNERS} or an SB3 class, got {learner!r}"
            )
        s["learner_kwargs"] = dict(self.learner_kwargs or {})
        return s

    def fit(self, env, demonstrations) -> SSRR:
        """AIRL, noise injection, the noise-performance curve, and reward regression.

        Args:
            env: A gymnasium env id or env with ``Box`` or ``Discrete`` spaces (a Box action
                space must be bounded, for the random actions).
            demonstrations: Suboptimal, unranked :class:`rewardlearn.data.Trajectory`
                objects (``states`` ``(T, *obs_shape)``, ``actions`` ``(T, ...)``).

        Returns:
            self.

        Raises:
            ValueError: Naming ``noise_schedule`` (a level outside [0, 1], fewer than four
                levels), ``snippet_length`` (longer than a rollout that did not
                terminate), ``demonstrations`` or another setting; naming ``returns``
                when the sigmoid cannot be fitted.
            TypeError: Naming ``env`` for spaces other than Box/Discrete.
        """
        from rewardlearn.algorithms.airl import AIRL
        from rewardlearn.data.gym_rollouts import gym_rollouts
        from rewardlearn.rewards.ensemble import make_ensemble

        s = self._check_settings()
        rng = as_rng(self.random_state, "random_state")
        env, env_id = check_env(env)
        limit = getattr(getattr(env, "spec", None), "max_episode_steps", None)
        if limit is not None and s["snippet_length"] > limit:
            raise ValueError(
                f"snippet_length: {s['snippet_length']} steps are longer than the env's "
                f"episodes ({limit} steps at most)"
            )
        demonstrations = check_demonstrations(env, demonstrations)
        airl_settings = {**(self.airl_kwargs or {}), "total_timesteps": s["airl_timesteps"]}
        self.airl_ = AIRL(**airl_settings, random_state=_seed(rng)).fit(env, demonstrations)
        self.initial_reward_ = self.airl_.reward_
        discrete = hasattr(env.action_space, "n")
        if s["initial_policy"] == "airl":
            base = _Greedy(self.airl_.policy_, discrete)
        else:
            from rewardlearn.algorithms.neural_bc import NeuralBehavioralCloning

            base = NeuralBehavioralCloning(random_state=_seed(rng)).fit(env, demonstrations)
        rollouts, noise = [], []
        for epsilon in s["levels"]:
            act = noisy_policy(base, env.action_space, float(epsilon), rng)
            rollouts += gym_rollouts(
                env, act, s["n_rollouts"], horizon=s["horizon"], rng=_seed(rng)
            )
            noise += [float(epsilon)] * s["n_rollouts"]
        self.noise_levels_, self.rollouts_ = s["levels"], rollouts
        self.rollout_noise_ = np.asarray(noise)
        self.absorbing_rule_ = absorbing_rule(rollouts, -self.rollout_noise_, s["absorbing_reward"])
        steps = step_rewards(self.initial_reward_, rollouts)  # one pass for the shift and returns
        shift = absorbing_shift(steps, self.absorbing_rule_)
        self.initial_reward_shift_ = shift
        self.noise_returns_ = np.array([r.sum() - shift * len(r) for r in steps], dtype=float)
        self.curve_params_ = fit_noise_curve(self.rollout_noise_, self.noise_returns_)
        targets = noise_curve(self.rollout_noise_, *self.curve_params_)
        self.snippets_, self.snippet_targets_ = regression_snippets(
            rollouts, targets, s["n_snippets"], s["snippet_length"], _seed(rng)
        )
        reward = make_ensemble(
            env.observation_space,
            env.action_space,
            s["ensemble_size"],
            seed=_seed(rng) % (2**31 - 1000),
            kind=s["reward_kind"],
            hidden=s["reward_hidden"],
        )
        self.regression_losses_ = regress_reward(
            reward,
            self.snippets_,
            self.snippet_targets_,
            epochs=s["reward_epochs"],
            batch_size=s["reward_batch_size"],
            lr=s["reward_lr"],
            weight_decay=s["reward_weight_decay"],
            rng=_seed(rng),
        )
        self.reward_ = reward
        self.policy_ = train_policy(env, env_id, reward, s, rng)
        return self

    def predict_returns(self, trajectories) -> np.ndarray:
        """``(n,)`` the learned reward summed over each whole trajectory (for ranking them)."""
        if not hasattr(self, "reward_"):
            raise ValueError("SSRR: not fitted yet; call fit first")
        return predicted_returns(self.reward_, trajectories)

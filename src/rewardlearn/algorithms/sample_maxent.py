"""Sample-based MaxEnt IRL for environments that cannot be solved exactly.

MaxEnt IRL models demonstrations as ``p(tau) ∝ exp(R_w(tau))``; here the partition function
is estimated from trajectories sampled in the environment by a policy q, with importance
weights ``exp(R_w(tau_j)) / q(tau_j)`` (relative entropy IRL, Boularias, Kober & Peters 2011;
guided cost learning, Finn, Levine & Abbeel 2016, Eq. 2-3). The dynamics cancel in the
weights, so only the policy's own action probabilities are needed. Reward updates
alternate with updates of the sampling policy towards the soft-optimal policy of the
current reward (entropy-regularised policy gradient), so that the samples concentrate
where the partition function has its mass. Samples of all past policies are kept and
weighted by the mixture of those policies (Finn et al. 2016, Section 4.1).

This is the trajectory-level model of Ziebart et al. (2008): the partition function sums
over start states too, so the start distribution is tilted by ``exp(V_0(s_0))``, whereas
:class:`rewardlearn.algorithms.MaxEntIRL` conditions on the start state (causal entropy).

The reward is linear in per-step features ``f(s, a)`` given as a function, and the
sampling policy is a table of logits, so the environment must have ``Discrete``
observation and action spaces.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from scipy.special import logsumexp

from rewardlearn._validation import (
    as_rng,
    check_callable,
    check_nonnegative,
    check_positive_int,
    check_unit_interval,
)
from rewardlearn.algorithms._base import EstimatorMixin, check_positive
from rewardlearn.algorithms._optimise import AdamAscent
from rewardlearn.data.gym_rollouts import gym_rollouts
from rewardlearn.data.trajectory import Trajectory, trajectory_list

__all__ = ["SampleMaxEntIRL"]

StepFeatures = Callable[[np.ndarray, np.ndarray], np.ndarray]
"""``features(states (T,), actions (T,)) -> (T, d)`` per-step reward features."""


class _Batch:
    """Trajectories flattened into pairs, with discounted features per trajectory."""

    def __init__(self, trajectories: Sequence[Trajectory], features: StepFeatures, discount: float):
        lengths = np.array([len(t) for t in trajectories])
        self.owner = np.repeat(np.arange(len(trajectories)), lengths)
        steps = np.arange(lengths.sum()) - np.repeat(np.cumsum(lengths) - lengths, lengths)
        self.states = np.concatenate([np.asarray(t.states, dtype=np.int64) for t in trajectories])
        self.actions = np.concatenate([np.asarray(t.actions, dtype=np.int64) for t in trajectories])
        self.steps = steps
        self.weights = discount**steps
        step_features = np.asarray(features(self.states, self.actions), dtype=np.float64)
        if step_features.ndim != 2 or len(step_features) != len(self.states):
            raise ValueError(
                f"features: expected an array (T, d) for T = {len(self.states)} steps, got shape "
                f"{step_features.shape}"
            )
        self.step_features = step_features
        self.features = np.zeros((len(trajectories), step_features.shape[1]))
        np.add.at(self.features, self.owner, self.weights[:, None] * step_features)
        self.n = len(trajectories)

    def log_probability(self, logits: np.ndarray) -> np.ndarray:
        """``log q(tau)`` of each trajectory under tabular logits ``(K, n_obs, n_actions)``."""
        log_policy = logits - logsumexp(logits, axis=-1, keepdims=True)
        per_step = log_policy[:, self.states, self.actions]  # (K, pairs)
        totals = np.zeros((len(logits), self.n))
        np.add.at(totals, (slice(None), self.owner), per_step)
        return totals


class SampleMaxEntIRL(EstimatorMixin):
    """MaxEnt IRL with an importance-sampled partition function, on a gymnasium environment.

    Args:
        features: ``features(states, actions) -> (T, d)`` per-step reward features.
        n_iter: Rounds of (sample, update reward, update policy).
        n_samples: Trajectories sampled per round.
        horizon: Episode length of the samples (default: the longest demonstration).
        discount: Weight of step t in returns and features is ``discount**t``.
        reward_steps: Adam steps on the reward per round.
        lr: Adam learning rate for the reward weights.
        policy_lr: Step size of the sampling policy's update.
        l2: Gaussian prior strength on the reward weights.
        random_state: Seed or ``numpy.random.Generator``.

    Attributes:
        weights_: ``(d,)`` learned reward weights (the reward is :meth:`reward`).
        policy_: ``(n_obs, n_actions)`` the final sampling policy (an estimate of the
            soft-optimal policy of the learned reward).
        log_likelihood_: ``(n_iter,)`` the estimated log-likelihood after each round.
    """

    def __init__(
        self,
        features: StepFeatures,
        *,
        n_iter: int = 60,
        n_samples: int = 40,
        horizon: int | None = None,
        discount: float = 1.0,
        reward_steps: int = 20,
        lr: float = 0.05,
        policy_lr: float = 1.0,
        l2: float = 0.01,
        random_state=None,
    ) -> None:
        self.features = features
        self.n_iter = n_iter
        self.n_samples = n_samples
        self.horizon = horizon
        self.discount = discount
        self.reward_steps = reward_steps
        self.lr = lr
        self.policy_lr = policy_lr
        self.l2 = l2
        self.random_state = random_state

    def fit(self, env, demonstrations: Sequence[Trajectory]) -> SampleMaxEntIRL:
        """Alternate sampling, reward and policy updates; returns self."""
        check_callable(self.features, "features")
        n_iter = check_positive_int(self.n_iter, "n_iter")
        n_samples = check_positive_int(self.n_samples, "n_samples")
        reward_steps = check_positive_int(self.reward_steps, "reward_steps")
        lr, policy_lr = check_positive(self.lr, "lr"), check_positive(self.policy_lr, "policy_lr")
        discount = check_unit_interval(self.discount, "discount")
        l2 = check_nonnegative(self.l2, "l2", "prior strength")
        rng = as_rng(self.random_state, "random_state")
        n_obs = getattr(getattr(env, "observation_space", None), "n", None)
        n_actions = getattr(getattr(env, "action_space", None), "n", None)
        if n_obs is None or n_actions is None:
            raise ValueError("env: SampleMaxEntIRL needs Discrete observation and action spaces")
        demonstrations = _check_discrete(demonstrations, int(n_obs), int(n_actions))
        horizon = (
            max(len(d) for d in demonstrations)
            if self.horizon is None
            else check_positive_int(self.horizon, "horizon")
        )
        demos = _Batch(demonstrations, self.features, discount)
        expert_features = demos.features.mean(axis=0)

        logits = np.zeros((int(n_obs), int(n_actions)))
        w = np.zeros(demos.features.shape[1])
        adam = AdamAscent(len(w))
        history, past_logits, pool = [], [], []
        for _ in range(n_iter):
            policy = _softmax(logits)
            samples = gym_rollouts(env, _sampler(policy, rng), n_samples, horizon=horizon, rng=rng)
            batch = _Batch(samples, self.features, discount)
            past_logits.append(logits.copy())
            pool.append(batch)
            features = np.concatenate([b.features for b in pool])
            # log of the mixture density of all sampling policies so far, per trajectory
            log_q = np.concatenate(
                [logsumexp(b.log_probability(np.array(past_logits)), axis=0) for b in pool]
            ) - np.log(len(past_logits))
            for _ in range(reward_steps):
                log_weights = features @ w - log_q
                weights = np.exp(log_weights - logsumexp(log_weights))
                gradient = expert_features - weights @ features - l2 * w
                w = adam.step(w, gradient, lr)
            log_weights = features @ w - log_q
            history.append(
                float(expert_features @ w - (logsumexp(log_weights) - np.log(len(log_weights))))
            )
            logits = logits + policy_lr * _policy_gradient(batch, policy, w, discount)
        self.weights_ = w
        self.policy_ = _softmax(logits)
        self.log_likelihood_ = np.array(history)
        return self

    def reward(self, states, actions) -> np.ndarray:
        """The learned per-step reward ``f(s, a) . w`` for arrays of states and actions."""
        return np.asarray(self.features(np.asarray(states), np.asarray(actions))) @ self.weights_


def _check_discrete(demonstrations, n_obs: int, n_actions: int) -> list[Trajectory]:
    """Demonstrations with integer observations and actions inside the Discrete spaces."""
    demonstrations = trajectory_list(demonstrations, "demonstrations")
    for i, d in enumerate(demonstrations):
        for name, values, bound in (("states", d.states, n_obs), ("actions", d.actions, n_actions)):
            if values.ndim != 1 or not np.issubdtype(values.dtype, np.integer):
                raise ValueError(
                    f"demonstrations[{i}]: Discrete spaces need integer {name}, got dtype "
                    f"{values.dtype} and shape {values.shape}"
                )
            if values.size and (values.min() < 0 or values.max() >= bound):
                raise ValueError(f"demonstrations[{i}]: {name} must lie in [0, {bound})")
    return demonstrations


def _softmax(logits: np.ndarray) -> np.ndarray:
    shifted = np.exp(logits - logits.max(axis=-1, keepdims=True))
    return shifted / shifted.sum(axis=-1, keepdims=True)


def _sampler(policy: np.ndarray, rng: np.random.Generator):
    cumulative = np.cumsum(policy, axis=1)

    def act(observation) -> int:
        return int(
            min(np.searchsorted(cumulative[int(observation)], rng.random()), policy.shape[1] - 1)
        )

    return act


def _policy_gradient(
    batch: _Batch, policy: np.ndarray, w: np.ndarray, discount: float
) -> np.ndarray:
    """Entropy-regularised REINFORCE direction for tabular logits, averaged over trajectories.

    Each step is credited with the discounted reward-to-go of ``R_w(s, a) - log q(a | s)``
    (the soft return), minus a per-step baseline (its mean over the batch at that step).
    """
    soft_reward = batch.step_features @ w - np.log(policy[batch.states, batch.actions])
    # reward-to-go g_t = r_t + discount g_{t+1}, backwards in time for all trajectories at once
    table = np.zeros((batch.n, batch.steps.max() + 2))
    table[batch.owner, batch.steps] = soft_reward
    for t in range(table.shape[1] - 2, -1, -1):
        table[:, t] += discount * table[:, t + 1]
    to_go = table[batch.owner, batch.steps]
    baseline = np.bincount(batch.steps, weights=to_go) / np.bincount(batch.steps)
    advantage = batch.weights * (to_go - baseline[batch.steps])
    gradient = np.zeros_like(policy)
    np.add.at(gradient, batch.states, -advantage[:, None] * policy[batch.states])
    np.add.at(gradient, (batch.states, batch.actions), advantage)
    return gradient / batch.n

"""
RLHF on CartPole with a simulated teacher
=========================================

Deep reinforcement learning from human preferences (Christiano et al., NeurIPS 2017)
learns a task whose reward nobody wrote: a teacher watches pairs of short clips of the
agent and says which is better, a neural reward model is fitted to those answers, and an
ordinary RL algorithm trains the policy on the learned reward. The three steps alternate
in rounds, so that later questions are about the behaviour the policy has now.

:class:`rewardlearn.algorithms.PreferenceRL` runs this loop over a stable-baselines3
learner. Here the teacher is simulated, Boltzmann-rational on the true returns of the
clips, and the task is CartPole-v1, so the result can be compared with PPO trained on the
true reward for the same number of environment steps. It needs the ``deep`` extra
(PyTorch and stable-baselines3).

This is a small setting, chosen to run in well under a minute on one core: 150 labels and
20,000 policy steps, one seed. Results at this size vary a lot from seed to seed; the
benchmark ``python benchmarks/deep_rlhf.py --labels 250 500 1000 --seeds 3`` compares
label budgets and ways of choosing queries over several seeds.
"""

# %%
# The model of the teacher and of the reward
# ------------------------------------------
#
# A segment :math:`\sigma = ((o_1, a_1), \dots, (o_k, a_k))` is :math:`k` consecutive
# steps of the agent. The reward model :math:`\hat r` judges a pair by the Bradley-Terry
# model over summed predicted rewards,
#
# .. math::
#
#    \hat P[\sigma^1 \succ \sigma^2] =
#    \frac{\exp \sum_t \hat r(o^1_t, a^1_t)}
#         {\exp \sum_t \hat r(o^1_t, a^1_t) + \exp \sum_t \hat r(o^2_t, a^2_t)},
#
# and is fitted by minimising the cross-entropy between these predictions and the
# teacher's answers (Christiano et al., Section 2.2.3). It is an ensemble of
# ``ensemble_size`` networks, each trained on all the answers so far, and the queries the
# teacher sees are the candidate pairs on which the members disagree most
# (``query_selection="disagreement"``, the default; ``"random"`` and the acquisition
# functions of :data:`rewardlearn.active.ACQUISITIONS` also work). The default teacher
# (``teacher=None``) answers with probability
# :math:`\sigma(\beta (R(\sigma^1) - R(\sigma^2)))` from the segments' true returns
# :math:`R`, with :math:`\beta` = ``teacher_beta`` = 1; a person can answer instead
# through :class:`rewardlearn.web.PersonTeacher`.
#
# CartPole pays 1 for every step the pole stays up, so two segments differ only when one
# of them holds a fall. 50-step segments hold more falls than the default 25, and a
# small weight decay keeps the networks from fitting the coin flips between equal
# segments (the settings of ``benchmarks/deep_rlhf.py``).

import time

import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor

from rewardlearn.algorithms import CARTPOLE_PPO, PreferenceRL

torch.set_num_threads(1)  # small networks: one thread is fastest

# rl-baselines3-zoo's PPO settings for CartPole-v1, shared by both learners
PPO_SETTINGS = CARTPOLE_PPO

# %%
# Preference RL
# -------------
#
# Five rounds share the 150 labels (``label_schedule="decreasing"``: more in the first
# rounds, when the reward model knows least) and the 20,000 policy steps. With
# ``segment_source="training"`` the segments of a round are cut from the episodes the
# learner played in the previous round, at no extra environment steps; only the first
# round rolls the initial policy out for its segments (the default, ``"fresh"``, rolls the
# current policy out every round). ``env_steps_`` counts every environment step taken,
# ``env_steps_by_round_`` the count at the end of each round, and ``history_`` the mean
# true return of the training episodes that ended in each round, which the learner
# itself never sees.

start = time.perf_counter()
rlhf = PreferenceRL(
    n_labels=150,
    n_rounds=5,
    segment_length=50,
    ensemble_size=3,
    total_timesteps=20_000,
    segment_source="training",
    reward_weight_decay=1e-2,
    n_envs=8,
    learner_kwargs=PPO_SETTINGS,
    random_state=0,
).fit("CartPole-v1")
rlhf_seconds = time.perf_counter() - start
print(f"{len(rlhf.labels_)} labels, {rlhf.env_steps_} environment steps, {rlhf_seconds:.1f} s")
print("labels per round:", rlhf.labels_per_round_)
print("reward loss per round:", np.round(rlhf.reward_losses_, 3))
print("seconds by phase:", {name: round(t, 2) for name, t in rlhf.timings_.items()})

# %%
# PPO on the true reward
# ----------------------
#
# The baseline is the same PPO with the environment's own reward, stopped at the same
# environment-step counts as the rounds above (its total includes the steps preference
# RL spent on its first segments), and judged the same way: the mean return of the
# training episodes that ended between two stops.

env = make_vec_env("CartPole-v1", n_envs=8, seed=0)  # each env wrapped in a Monitor
ppo = PPO("MlpPolicy", env, seed=0, **PPO_SETTINGS)
ppo_history, seen, done = [], 0, 0
start = time.perf_counter()
for steps in rlhf.env_steps_by_round_:
    ppo.learn(int(steps) - done, reset_num_timesteps=False)
    done = ppo.num_timesteps
    ended = [r for per_env in env.env_method("get_episode_rewards") for r in per_env]
    ppo_history.append(np.mean(ended[seen:]) if len(ended) > seen else np.nan)
    seen = len(ended)
print(f"PPO: {ppo.num_timesteps} environment steps, {time.perf_counter() - start:.1f} s")


def true_return(model) -> float:
    """Mean true return of 10 deterministic episodes."""
    mean, _ = evaluate_policy(
        model, Monitor(gym.make("CartPole-v1")), n_eval_episodes=10, deterministic=True
    )
    return float(mean)


final = {"preference RL": true_return(rlhf.policy_), "PPO, true reward": true_return(ppo)}
print("final policies, 10 deterministic episodes:", final)

# %%
# Returns by round
# ----------------

fig, ax = plt.subplots(figsize=(6.4, 3.8), layout="constrained")
ax.plot(
    rlhf.env_steps_by_round_,
    rlhf.history_,
    "o-",
    label=f"preference RL, 150 labels (final {final['preference RL']:.0f})",
)
ax.plot(
    rlhf.env_steps_by_round_,
    ppo_history,
    "s--",
    label=f"PPO on the true reward (final {final['PPO, true reward']:.0f})",
)
ax.axhline(500, color="grey", linestyle=":", label="maximum return (500)")
ax.set_xlabel("environment steps")
ax.set_ylabel("mean true return of training episodes")
ax.set_title("CartPole-v1: preferences against the true reward (seed 0)")
ax.legend(fontsize=8)
plt.show()

# %%
# The learner is told only which of two clips a noisy teacher preferred, yet its returns
# rise as PPO's do (in this run, faster): balancing longer is what the comparisons
# reward. Training episodes are
# played with a stochastic policy, so the deterministic final policy can do better than
# the last round suggests. In this run (seed 0) both final policies reach 500. Other
# seeds do much worse: the test suite records that with fresh segments and otherwise the
# same settings only 8 of seeds 0-19 reach 450 or more, the others 146 to 442. The spread
# between seeds is larger than the differences the benchmark measures between label
# budgets and query selections: once the policy balances, most segments are equally
# good, and the teacher's answers about them are coin flips.
#
# The same loop runs with a person: ``rewardlearn rlhf --env CartPole-v1 --teacher person
# --labels 100`` serves the segments in the browser, each answer stored before it is
# acknowledged, and a checkpoint (``--checkpoint``, the ``checkpoint_dir`` setting) lets
# an interrupted run continue without asking a question twice; ``--teacher boltzmann``
# runs this tutorial's simulated teacher.

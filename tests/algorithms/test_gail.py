"""GAIL (Ho & Ermon 2016) on CartPole-v1 from a hand-written expert, and its input checks."""

import gymnasium as gym
import numpy as np
import pytest
from cartpole import PPO_CARTPOLE, mean_return, sb3_policy

import rewardlearn as rl
from rewardlearn.algorithms import GAIL

pytestmark = pytest.mark.usefixtures("one_thread")


def test_gail_imitates_the_cartpole_expert(demos):
    env = gym.make("CartPole-v1")
    expert = np.mean([d.rewards.sum() for d in demos])
    assert expert == 500
    gail = GAIL(learner_kwargs=PPO_CARTPOLE, total_timesteps=50_000, random_state=0)
    assert gail.fit("CartPole-v1", demos) is gail
    assert mean_return(env, sb3_policy(gail.policy_)) >= 0.9 * expert
    rounds = len(gail.history_["timesteps"])
    assert rounds == 50_000 // (32 * 8) + (50_000 % 256 > 0)
    for key in ("disc_loss", "disc_accuracy", "true_return"):
        assert gail.history_[key].shape == (rounds,)
    assert np.nanmax(gail.history_["true_return"]) == 500
    # the reward is -log(1 - D) = softplus(logit): positive, higher on expert pairs
    obs = np.concatenate([d.states for d in demos])
    acts = np.concatenate([d.actions for d in demos])
    reward = gail.reward_.predict(obs, acts, obs, np.zeros(len(obs)))
    assert reward.shape == (len(obs),) and np.all(reward > 0)
    assert reward.mean() > gail.reward_.predict(obs, 1 - acts, obs, np.zeros(len(obs))).mean()


def test_gail_relabels_an_off_policy_learner(demos):
    gail = GAIL(
        learner="dqn",
        learner_kwargs={"learning_starts": 100, "buffer_size": 2000},
        total_timesteps=600,
        n_envs=1,
        round_timesteps=200,
        random_state=0,
    ).fit("CartPole-v1", demos)
    buffer = gail.policy_.replay_buffer
    n = buffer.pos
    obs, acts = buffer.observations[:n, 0], buffer.actions[:n, 0, 0]
    expected = gail.reward_.predict(obs, acts, buffer.next_observations[:n, 0], np.zeros(n))
    np.testing.assert_allclose(buffer.rewards[:n, 0], expected, rtol=1e-5)
    assert len(gail.history_["disc_loss"]) == 3


def test_gail_relabels_sac_with_unscaled_actions():
    env = gym.make("Pendulum-v1")

    def swing(observation):
        _, sin_theta, theta_dot = observation
        return np.clip([-2.0 * sin_theta - 0.5 * theta_dot], -2.0, 2.0)

    demos = rl.data.gym_rollouts(env, swing, 2, rng=0)
    gail = GAIL(
        learner="sac",
        learner_kwargs={"learning_starts": 50, "buffer_size": 1000},
        total_timesteps=300,
        n_envs=1,
        round_timesteps=100,
        random_state=0,
    ).fit(env, demos)
    buffer, n = gail.policy_.replay_buffer, gail.policy_.replay_buffer.pos
    actions = gail.policy_.policy.unscale_action(buffer.actions[:n, 0])  # the env's actions
    obs, next_obs = buffer.observations[:n, 0], buffer.next_observations[:n, 0]
    expected = gail.reward_.predict(obs, actions, next_obs, np.zeros(n))
    np.testing.assert_allclose(buffer.rewards[:n, 0], expected, rtol=1e-5)


def test_gail_on_discrete_observations():
    env = gym.make("FrozenLake-v1", is_slippery=False)
    path = [2, 2, 1, 1, 1, 2]  # right, right, down, down, down, right reaches the goal
    observation, _ = env.reset(seed=0)
    states = []
    for action in path:
        states.append(observation)
        observation, _, terminated, _, _ = env.step(action)
    demos = [rl.data.Trajectory(np.array(states), np.array(path), terminated=terminated)]
    gail = GAIL(
        learner_kwargs={"n_steps": 16, "batch_size": 32},
        total_timesteps=64,
        n_envs=2,
        demo_batch_size=8,
        random_state=0,
    ).fit(env, demos)
    assert gail.reward_.predict(np.array([0, 1]), np.array([2, 2]), None, None).shape == (2,)
    with pytest.raises(ValueError, match="Discrete observation_space needs integer states"):
        GAIL().fit(env, [rl.data.Trajectory(np.array([0.5, 1.0, 2.0]), np.array([2, 2, 1]))])


class DictObservations(gym.Env):
    observation_space = gym.spaces.Dict({"x": gym.spaces.Box(-1, 1, (2,))})
    action_space = gym.spaces.Discrete(2)


class TupleActions(gym.Env):
    observation_space = gym.spaces.Box(-1, 1, (4,))
    action_space = gym.spaces.Tuple((gym.spaces.Discrete(2), gym.spaces.Discrete(2)))


def test_bad_input(demos):
    with pytest.raises(
        ValueError, match=r"env: the observation_space must be Box or Discrete, got Dict"
    ):
        GAIL().fit(DictObservations(), demos)
    with pytest.raises(ValueError, match=r"action_space must be Box or Discrete, got Tuple"):
        GAIL().fit(TupleActions(), demos)
    with pytest.raises(TypeError, match="env: expected a gymnasium env"):
        GAIL().fit(3, demos)
    with pytest.raises(TypeError, match="demonstrations"):
        GAIL().fit("CartPole-v1", [d.states for d in demos])  # observations without actions
    no_actions = [rl.data.Trajectory(np.zeros((5, 4)), np.zeros((5, 0), dtype=int))]
    with pytest.raises(ValueError, match=r"demonstrations\[0\]: expected 1 number"):
        GAIL().fit("CartPole-v1", no_actions)
    other_size = [rl.data.Trajectory(np.zeros((5, 3)), np.zeros(5, dtype=int))]
    with pytest.raises(ValueError, match=r"demonstrations\[0\]: expected observations of shape"):
        GAIL().fit("CartPole-v1", other_size)
    with pytest.raises(ValueError, match=r"discrete actions must be integers in \[0, 2\)"):
        GAIL().fit("CartPole-v1", [rl.data.Trajectory(np.zeros((5, 4)), np.full(5, 2))])
    with pytest.raises(ValueError, match="learner: expected one of"):
        GAIL(learner="trpo").fit("CartPole-v1", demos)
    with pytest.raises(ValueError, match="demo_batch_size"):
        GAIL(demo_batch_size=0).fit("CartPole-v1", demos)
    with pytest.raises(TypeError, match="learner_kwargs"):
        GAIL(learner_kwargs=[1]).fit("CartPole-v1", demos)
    with pytest.raises(ValueError, match="GAIL: not fitted yet"):
        GAIL().retrain("CartPole-v1", total_timesteps=10)

"""Learner settings tuned for the small tasks the examples, tests and benchmarks use."""

__all__ = ["CARTPOLE_PPO"]

CARTPOLE_PPO = {
    "n_steps": 32,
    "batch_size": 256,
    "gae_lambda": 0.8,
    "gamma": 0.98,
    "n_epochs": 20,
    "ent_coef": 0.0,
    "learning_rate": 1e-3,
}
"""rl-baselines3-zoo's PPO settings for CartPole-v1 (constant learning rate): short rollouts
of 32 steps per env, 20 epochs of batches of 256. Pass them as ``learner_kwargs`` (or
``PPO(..., **CARTPOLE_PPO)``); copy the dict before changing it."""

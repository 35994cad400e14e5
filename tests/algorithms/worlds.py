"""The setting the IRL tests share: an 8x8 colour grid and Boltzmann-rational demonstrations."""

import rewardlearn as rl


def expert_world(seed, *, n_demos=20, slip=0.0):
    """8x8 grid, gamma 0.95, 8 features; demos of 30 steps from softmax(10 Q*)."""
    mdp = rl.envs.feature_gridworld(8, 8, gamma=0.95, slip=slip, rng=seed)
    reward = mdp.reward(mdp.true_weights)
    expert = rl.planning.boltzmann_policy(mdp, reward, beta=10)
    return mdp, reward, rl.data.rollouts(mdp, expert, n_demos, 30, rng=seed + 100)

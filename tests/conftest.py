import pytest

import rewardlearn as rl


@pytest.fixture
def grid():
    """An 8x8 colour grid with a planted reward."""
    return rl.envs.feature_gridworld(8, 6, gamma=0.9, rng=3)


@pytest.fixture
def garnet():
    """A small random MDP with stochastic transitions."""
    return rl.envs.random_mdp(30, 4, 5, branching=3, gamma=0.9, rng=7)

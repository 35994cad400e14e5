"""rewardlearn's environments in gymnasium's registry, under the ``rewardlearn/`` namespace.

Importing this module registers every tabular world of :mod:`rewardlearn.envs.registry` as
``rewardlearn/<name>`` (a :class:`~rewardlearn.envs.gym_env.TabularEnv` paying the planted
reward) and the Driver task of Sadigh et al. (RSS 2017) as ``rewardlearn/Driver-v0`` (a
:class:`~rewardlearn.envs.driver_env.DriverEnv`)::

    import gymnasium
    import rewardlearn.envs.gym_registry  # noqa: F401 - registers the environments

    env = gymnasium.make("rewardlearn/FeatureGrid-8x8-v0")

``import rewardlearn`` registers them too when gymnasium is already imported (it does not
import gymnasium itself, to stay light), and
``gymnasium.make("rewardlearn.envs.gym_registry:rewardlearn/Driver-v0")`` works with no
import at all, in subprocesses too. Gymnasium before 1.0 registers them on its own import
through the ``gymnasium.envs`` entry point in ``pyproject.toml``; gymnasium 1.x reads no
plugin entry points, so there it takes one of these imports. Worlds registered later with
:func:`rewardlearn.envs.register` join with another call of :func:`register_gym_envs`.
"""

from __future__ import annotations

import math

import gymnasium as gym

from rewardlearn._validation import check_optional_positive_int
from rewardlearn.envs import registry as _worlds
from rewardlearn.envs.gym_env import TabularEnv

__all__ = [
    "DRIVER_ID",
    "NAMESPACE",
    "discount_horizon",
    "gym_ids",
    "make_tabular_env",
    "register_gym_envs",
]

NAMESPACE = "rewardlearn"
DRIVER_ID = f"{NAMESPACE}/Driver-v0"
_TAIL = 0.01


def discount_horizon(gamma: float) -> int:
    """Steps after which the discount ``gamma ** t`` falls below 1% of the first reward's.

    Args:
        gamma: Discount factor in [0, 1).

    Returns:
        ``ceil(log(0.01) / log(gamma))``, e.g. 90 for 0.95 and 459 for 0.99 (1 for 0).
    """
    if isinstance(gamma, bool) or not isinstance(gamma, (int, float)):
        raise TypeError(f"gamma: expected a number, got {type(gamma).__name__}")
    if not 0.0 <= gamma < 1.0:
        raise ValueError(f"gamma: expected a discount in [0, 1), got {gamma}")
    if gamma == 0.0:
        return 1
    return max(1, math.ceil(math.log(_TAIL) / math.log(gamma)))


def make_tabular_env(
    name: str, *, horizon: int | None = None, render_mode: str | None = None, **overrides
) -> TabularEnv:
    """Build a registered tabular world as a gymnasium environment paying its planted reward.

    Observations are ``Discrete(S)`` states and actions ``Discrete(A)``; ``step`` pays
    ``R(s, a) = w* . phi(s, a)`` for the planted weights ``w*`` (``mdp.true_weights``).
    Finite-horizon worlds are truncated at their horizon; discounted ones, which have none,
    after :func:`discount_horizon` steps, past which rewards weigh under 1% of the first.
    The world itself is ``env.mdp``; train with the world's ``gamma`` as the discount. The
    coloured grids follow the IRL literature (Abbeel & Ng 2004; Levine et al. 2011).

    Args:
        name: A name of :func:`rewardlearn.envs.registered`, e.g. ``"FeatureGrid-8x8-v0"``.
        horizon: Truncation length replacing the one above.
        render_mode: Must be None: tabular worlds do not render.
        **overrides: Keyword arguments of the world's builder, e.g. ``rng=3``.

    Returns:
        A :class:`TabularEnv`.
    """
    if not isinstance(name, str):
        raise TypeError(f"name: expected a registered world name (str), got {type(name).__name__}")
    horizon = check_optional_positive_int(horizon, "horizon")
    if render_mode is not None:
        raise ValueError(f"render_mode: tabular worlds do not render, got {render_mode!r}")
    mdp = _worlds.make(name, **overrides)
    if horizon is None and mdp.horizon is None:
        horizon = discount_horizon(mdp.gamma)
    return TabularEnv(mdp, horizon=horizon)


def register_gym_envs() -> list[str]:
    """Register every rewardlearn environment with gymnasium; registers each id once.

    Returns:
        The ``rewardlearn/`` ids newly registered by this call, sorted.
    """
    new = []
    for spec in _worlds.registered():
        gym_id = f"{NAMESPACE}/{spec.id}"
        if gym_id not in gym.registry:
            gym.register(
                id=gym_id,
                entry_point=f"{__name__}:make_tabular_env",
                kwargs={"name": spec.id},
            )
            new.append(gym_id)
    if DRIVER_ID not in gym.registry:
        gym.register(
            id=DRIVER_ID,
            entry_point="rewardlearn.envs.driver_env:DriverEnv",
            max_episode_steps=50,
        )
        new.append(DRIVER_ID)
    return sorted(new)


def gym_ids() -> list[str]:
    """Every id registered in gymnasium under the ``rewardlearn/`` namespace, sorted."""
    return sorted(key for key in gym.registry if key.startswith(f"{NAMESPACE}/"))


register_gym_envs()

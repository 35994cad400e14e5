"""The Driver task as a continuous-control gymnasium environment, step by step.

After Sadigh et al., "Active Preference-Based Learning of Reward Functions" (RSS 2017), and
Biyik et al. (CoRL 2019). :class:`rewardlearn.envs.DriverTask` treats a trajectory as one
sequence of 10 held controls; here a policy picks steering and acceleration at every one
of the task's 50 steps, with the same dynamics, start states, scripted car and features.

The reward is the planted linear reward of the task, ``r(s, a) = w . phi(s, a)``, where the
step features ``phi(s, a)`` are the Driver features of the state the action leads to,
divided by the task's normalisers and by the 50 steps. An episode's return is therefore
exactly ``w . driver_features(states)``, the quantity people's answers are modelled on.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from rewardlearn._validation import as_float_array, check_positive_int
from rewardlearn.envs.driver import (
    DRIVER_FEATURES,
    DT,
    LANES,
    OTHER_START,
    ROBOT_START,
    STEPS,
    driver_normalisers,
    other_car_states,
)

__all__ = ["DRIVER_WEIGHTS", "DriverEnv", "driver_step_features"]

DRIVER_WEIGHTS = np.array([0.5, -0.5, 0.5, -0.5])
"""Planted weights ``(4,)`` of the features (lane keeping, speed, heading, collision):
keep to a lane, drive at speed 1, head up the road and keep clear of the other car."""
DRIVER_WEIGHTS.setflags(write=False)

_REACH = STEPS * DT * 1.0  # |speed| <= 1, so no coordinate moves further than this
_MARGIN = 0.5
_CAR_LOW = np.array([-_REACH, -_REACH, np.pi / 2 - _REACH, -1.0]) - _MARGIN
_CAR_HIGH = np.array([_REACH, _REACH, np.pi / 2 + _REACH, 1.0]) + _MARGIN
_ROAD_HALF_WIDTH = 0.255


def driver_step_features(robot, other_xy) -> np.ndarray:
    """Normalised Driver features of single states, one step's share of the time average.

    Args:
        robot: ``(4,)`` or ``(n, 4)`` robot states (x, y, heading, speed).
        other_xy: ``(2,)`` or ``(n, 2)`` positions of the scripted car at the same times.

    Returns:
        ``(4,)`` or ``(n, 4)`` features (lane keeping, speed, heading, collision), each
        divided by its normaliser and by the 50 steps, so that the sum over an episode's
        states after each step equals :func:`rewardlearn.envs.driver_features`.
    """
    robot = as_float_array(robot, "robot", ndim=(1, 2))
    other_xy = as_float_array(other_xy, "other_xy", ndim=(1, 2))
    if robot.shape[-1] != 4:
        raise ValueError(f"robot: expected 4 numbers per state, got shape {robot.shape}")
    if other_xy.shape[-1] != 2 or other_xy.shape[:-1] != robot.shape[:-1]:
        raise ValueError(f"other_xy: expected shape {(*robot.shape[:-1], 2)}, got {other_xy.shape}")
    x, y, theta, v = np.moveaxis(robot, -1, 0)
    lane = np.exp(-30.0 * np.min((x[..., None] - LANES) ** 2, axis=-1))
    dx, dy = x - other_xy[..., 0], y - other_xy[..., 1]
    collision = np.exp(-(7.0 * dx**2 + 3.0 * dy**2))
    raw = np.stack([lane, (v - 1.0) ** 2, np.sin(theta), collision], axis=-1)
    return raw / driver_normalisers() / STEPS


class DriverEnv(gym.Env):
    """The Driver task of Sadigh et al. (RSS 2017) with a control at every step.

    Observations are ``Box(8,)`` float32: the robot car's (x, y, heading, speed) followed by
    the scripted car's, whose position along the road tells the time. Actions are
    ``Box(2,)`` (steer, acceleration) in [-1, 1], the Driver task's control bounds; an
    action outside them raises ``ValueError``. The robot follows the task's Euler dynamics
    with dt = 0.1 from (0, -0.3, pi/2, 0.4); every episode is truncated after 50 steps and
    never terminates. The task is deterministic, so every seed gives the same episode.

    ``step`` pays ``w . phi(s, a)`` with ``phi`` from :func:`driver_step_features` of the
    next state and returns ``phi`` as ``info["features"]`` ``(4,)``; the features' names are
    :data:`rewardlearn.envs.driver.DRIVER_FEATURES`.

    Args:
        weights: ``(4,)`` reward weights; defaults to :data:`DRIVER_WEIGHTS`.
        render_mode: None, or ``"rgb_array"`` for top-down frames ``(height, width, 3)``
            uint8 that follow the robot (grey road, white lanes, orange robot, blue car).
        width: Frame width in pixels.
        height: Frame height in pixels.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}  # noqa: RUF012 - gymnasium's

    feature_names = DRIVER_FEATURES
    horizon = STEPS

    def __init__(
        self, weights=None, render_mode: str | None = None, width: int = 120, height: int = 200
    ) -> None:
        weights = DRIVER_WEIGHTS if weights is None else weights
        weights = as_float_array(weights, "weights", ndim=1)
        if weights.shape != (len(DRIVER_FEATURES),):
            raise ValueError(
                f"weights: expected {len(DRIVER_FEATURES)} weights (one per Driver feature), "
                f"got shape {weights.shape}"
            )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        self.true_weights = weights.copy()
        self.true_weights.setflags(write=False)
        self.render_mode = render_mode
        self.width = check_positive_int(width, "width")
        self.height = check_positive_int(height, "height")
        low = np.concatenate([_CAR_LOW, _CAR_LOW]).astype(np.float32)
        high = np.concatenate([_CAR_HIGH, _CAR_HIGH]).astype(np.float32)
        self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._other = other_car_states()
        self._robot = ROBOT_START.copy()
        self._t = 0
        self._started = False

    @property
    def robot_state(self) -> np.ndarray:
        """``(4,)`` float64 state of the robot car (x, y, heading, speed), a copy."""
        return self._robot.copy()

    @property
    def t(self) -> int:
        """Steps taken in the current episode."""
        return self._t

    def _observation(self) -> np.ndarray:
        other = [*self._other[self._t], OTHER_START[2], OTHER_START[3]]
        return np.concatenate([self._robot, other]).astype(np.float32)

    def reset(self, *, seed: int | None = None, options=None):
        """Start an episode at the task's start states; returns ``(observation, info)``."""
        super().reset(seed=seed)
        if options is not None and not isinstance(options, dict):
            raise TypeError(f"options: expected a dict or None, got {type(options).__name__}")
        self._robot = ROBOT_START.copy()
        self._t = 0
        self._started = True
        return self._observation(), {}

    def step(self, action):
        """Apply ``(steer, acceleration)``; returns ``(obs, reward, terminated, truncated, info)``.

        Raises:
            ValueError: If ``action`` is not two finite numbers in [-1, 1].
            RuntimeError: If no episode is running (call ``reset`` first).
        """
        u = as_float_array(action, "action", ndim=(1,))
        if u.shape != (2,):
            raise ValueError(f"action: expected (steer, acceleration), got shape {u.shape}")
        if np.any(np.abs(u) > 1.0 + 1e-6):
            raise ValueError(f"action: steer and acceleration must lie in [-1, 1], got {u}")
        if not self._started:
            raise RuntimeError("step: no episode is running; call reset first")
        steer, acc = np.clip(u, -1.0, 1.0)
        x, y, theta, v = self._robot
        self._robot = np.array(
            [x + DT * v * np.cos(theta), y + DT * v * np.sin(theta),
             theta + DT * v * steer, v + DT * (acc - v)]
        )  # fmt: skip
        self._t += 1
        features = driver_step_features(self._robot, self._other[self._t])
        reward = float(self.true_weights @ features)
        truncated = self._t >= STEPS
        self._started = not truncated
        return self._observation(), reward, False, truncated, {"features": features}

    def render(self):
        """Top-down frame ``(height, width, 3)`` uint8, or None without ``render_mode``."""
        if self.render_mode is None:
            return None
        return _frame(self._robot, self._other[self._t], self.width, self.height)


def _frame(robot: np.ndarray, other_xy: np.ndarray, width: int, height: int) -> np.ndarray:
    """Draw one top-down frame, camera on the robot, as in ``driver.render_frames``."""
    x_span, y_span = 0.5, 0.5 * height / width  # world units across and along the frame
    world_x = ((np.arange(width) + 0.5) / width * 2 * x_span - x_span)[None, :]
    world_y = robot[1] + (y_span - (np.arange(height) + 0.5) / height * 2 * y_span)[:, None]
    image = np.full((height, width, 3), (90, 90, 90), dtype=np.uint8)
    image[np.broadcast_to(np.abs(world_x) >= _ROAD_HALF_WIDTH, (height, width))] = (60, 130, 60)
    for boundary in (-_ROAD_HALF_WIDTH, -0.085, 0.085, _ROAD_HALF_WIDTH):
        line = np.broadcast_to(np.abs(world_x - boundary) < 0.004, (height, width))
        image[line] = (235, 235, 235)
    cars = (
        ((robot[0], robot[1], robot[2]), (240, 140, 30)),
        ((other_xy[0], other_xy[1], np.pi / 2), (40, 90, 220)),
    )
    for (cx, cy, angle), colour in cars:  # footprint 0.06 wide, 0.12 long, along the heading
        dx, dy = world_x - cx, world_y - cy
        along = dx * np.cos(angle) + dy * np.sin(angle)
        across = -dx * np.sin(angle) + dy * np.cos(angle)
        image[(np.abs(along) < 0.06) & (np.abs(across) < 0.03)] = colour
    return image

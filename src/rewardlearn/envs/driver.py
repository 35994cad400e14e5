"""The Driver task of preference-based reward learning, many control sequences at once.

After Sadigh et al. (RSS 2017) and Biyik et al. (CoRL 2019).

A car with state (x, y, heading, speed) follows, with dt = 0.1 and Euler steps,

    x' = v cos(theta),  y' = v sin(theta),  theta' = v u_steer,  v' = u_acc - v,

for 50 steps, with its controls held over 5 intervals of 10 steps (10 numbers in [-1, 1]:
steer and acceleration per interval). Three lanes run along x in {-0.17, 0, 0.17}; the robot
starts at (0, -0.3, pi/2, 0.4) and a scripted car drives straight up the right lane from
(0.17, 0, pi/2, 0.41) at constant speed. A trajectory's features are time averages of lane
keeping ``exp(-30 min_c (x - c)^2)``, speed ``(v - 1)^2``, heading ``sin(theta)`` and
collision ``exp(-(7 dx^2 + 3 dy^2))`` with the other car, each divided by a fixed
normaliser: its standard deviation over 10,000 random control sequences (seed 0), so that
the differences between trajectories, which a person compares, are of order one.
"""

from __future__ import annotations

import functools

import numpy as np

from rewardlearn._validation import as_float_array, as_rng, check_positive_int

__all__ = [
    "DRIVER_FEATURES",
    "DriverTask",
    "driver_features",
    "driver_normalisers",
    "driver_states",
    "other_car_states",
    "render_frames",
]

DT = 0.1
STEPS = 50
INTERVALS = 5
LANES = np.array([-0.17, 0.0, 0.17])
ROBOT_START = np.array([0.0, -0.3, np.pi / 2, 0.4])
OTHER_START = np.array([0.17, 0.0, np.pi / 2, 0.41])
DRIVER_FEATURES = ("lane keeping", "speed", "heading", "collision")


def driver_states(controls) -> np.ndarray:
    """Simulate the robot car for a batch of control sequences.

    Args:
        controls: ``(n, 10)`` (or ``(10,)``): steer and acceleration for each of the 5
            intervals, interleaved ``(steer_0, acc_0, steer_1, acc_1, ...)``, in [-1, 1].

    Returns:
        ``(n, 51, 4)`` states (x, y, heading, speed), the start included.
    """
    u = as_float_array(controls, "controls", ndim=(1, 2))
    u = u[None] if u.ndim == 1 else u
    if u.shape[1] != 2 * INTERVALS:
        raise ValueError(f"controls: expected {2 * INTERVALS} numbers per sequence, got {u.shape}")
    if np.any(np.abs(u) > 1.0 + 1e-12):
        raise ValueError("controls: every control must lie in [-1, 1]")
    per_step = np.repeat(u.reshape(len(u), INTERVALS, 2), STEPS // INTERVALS, axis=1)
    states = np.empty((len(u), STEPS + 1, 4))
    states[:, 0] = ROBOT_START
    for t in range(STEPS):  # a loop over time; every sequence advances together
        x, y, theta, v = states[:, t].T
        steer, acc = per_step[:, t].T
        states[:, t + 1] = np.stack(
            [x + DT * v * np.cos(theta), y + DT * v * np.sin(theta),
             theta + DT * v * steer, v + DT * (acc - v)],
            axis=1,
        )  # fmt: skip
    return states


def other_car_states() -> np.ndarray:
    """``(51, 2)`` positions of the scripted car: straight up its lane at constant speed."""
    t = np.arange(STEPS + 1)
    return np.stack(
        [np.full(STEPS + 1, OTHER_START[0]), OTHER_START[1] + DT * OTHER_START[3] * t], 1
    )


def _raw_features(states: np.ndarray) -> np.ndarray:
    x, y, theta, v = np.moveaxis(states[:, 1:], -1, 0)  # the 50 states after each step
    other = other_car_states()[1:]
    lane = np.exp(-30.0 * np.min((x[..., None] - LANES) ** 2, axis=-1))
    dx, dy = x - other[:, 0], y - other[:, 1]
    collision = np.exp(-(7.0 * dx**2 + 3.0 * dy**2))
    return np.stack(
        [lane.mean(axis=1), ((v - 1.0) ** 2).mean(axis=1), np.sin(theta).mean(axis=1),
         collision.mean(axis=1)],
        axis=1,
    )  # fmt: skip


@functools.cache
def driver_normalisers() -> np.ndarray:
    """Standard deviation of each raw feature over 10,000 random control sequences (seed 0)."""
    controls = np.random.default_rng(0).uniform(-1.0, 1.0, size=(10_000, 2 * INTERVALS))
    normalisers = _raw_features(driver_states(controls)).std(axis=0)
    normalisers.setflags(write=False)
    return normalisers


def driver_features(states) -> np.ndarray:
    """Normalised time-averaged features ``(n, 4)`` of robot trajectories ``(n, 51, 4)``."""
    return _raw_features(as_float_array(states, "states", ndim=3)) / driver_normalisers()


class DriverTask:
    """Query domain for the Driver task: trajectories are control sequences.

    Args:
        rng: Seed or ``numpy.random.Generator`` for random controls.
    """

    n_features = len(DRIVER_FEATURES)
    n_controls = 2 * INTERVALS

    def __init__(self, rng=None) -> None:
        self.rng = as_rng(rng)

    def features(self, controls) -> np.ndarray:
        """``(n, 4)`` normalised features of control sequences ``(n, 10)``."""
        return driver_features(driver_states(controls))

    def random_controls(self, n: int) -> np.ndarray:
        """``(n, 10)`` controls uniform in [-1, 1]."""
        return self.rng.uniform(-1.0, 1.0, size=(check_positive_int(n, "n"), self.n_controls))

    def candidate_pairs(self, n_trajectories: int, n_pairs: int) -> np.ndarray:
        """Features ``(n_pairs, 2, 4)`` of distinct pairs of random trajectories.

        Never pairs a trajectory with itself; wrap the result in
        ``rewardlearn.feedback.Comparison`` to get a pool of queries.

        Args:
            n_trajectories: Random control sequences to simulate.
            n_pairs: Distinct pairs to draw from them.
        """
        n_trajectories = check_positive_int(n_trajectories, "n_trajectories")
        n_pairs = check_positive_int(n_pairs, "n_pairs")
        features = self.features(self.random_controls(n_trajectories))
        first, second = np.triu_indices(n_trajectories, k=1)
        if n_pairs > len(first):
            raise ValueError(f"n_pairs: at most {len(first)} distinct pairs of {n_trajectories}")
        chosen = self.rng.choice(len(first), size=n_pairs, replace=False)
        return np.stack([features[first[chosen]], features[second[chosen]]], axis=1)


def render_frames(controls, *, width: int = 120, height: int = 200) -> np.ndarray:
    """Top-down frames ``(51, height, width, 3)`` (uint8) of the robot car and the other car.

    The camera follows the robot along the road; lanes are white lines on grey asphalt, the
    robot is orange and the scripted car blue. For showing a trajectory to a person.
    """
    width, height = check_positive_int(width, "width"), check_positive_int(height, "height")
    robot = driver_states(controls)
    if len(robot) != 1:
        raise ValueError(f"controls: expected one control sequence, got {len(robot)}")
    robot = robot[0]
    other = other_car_states()
    x_span, y_span = 0.5, 0.5 * height / width  # world units across and along the frame
    frames = np.empty((len(robot), height, width, 3), dtype=np.uint8)
    columns = (np.arange(width) + 0.5) / width * 2 * x_span - x_span
    rows = y_span - (np.arange(height) + 0.5) / height * 2 * y_span
    for t, (x, y, theta, _) in enumerate(robot):
        world_x = columns[None, :]
        world_y = y + rows[:, None]
        image = np.full((height, width, 3), (90, 90, 90), dtype=np.uint8)
        road = np.abs(world_x) < 0.255
        image[~np.broadcast_to(road, (height, width))] = (60, 130, 60)
        for boundary in (-0.255, -0.085, 0.085, 0.255):
            line = np.broadcast_to(np.abs(world_x - boundary) < 0.004, (height, width))
            image[line] = (235, 235, 235)
        for (cx, cy, angle), colour in (
            ((x, y, theta), (240, 140, 30)),
            ((other[t, 0], other[t, 1], np.pi / 2), (40, 90, 220)),
        ):
            # car footprint: 0.06 wide, 0.12 long, rotated to its heading
            dx, dy = world_x - cx, world_y - cy
            along = dx * np.cos(angle) + dy * np.sin(angle)
            across = -dx * np.sin(angle) + dy * np.cos(angle)
            image[(np.abs(along) < 0.06) & (np.abs(across) < 0.03)] = colour
        frames[t] = image
    return frames

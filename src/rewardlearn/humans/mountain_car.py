"""The ``mountain_car`` query domain: MountainCarContinuous-v0 runs shown as rendered frames."""

from __future__ import annotations

import base64
import io

import numpy as np

from rewardlearn._validation import as_rng
from rewardlearn.humans.domains import _Offers

__all__ = ["MountainCarDomain"]


def _png(frame: np.ndarray) -> str:
    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(frame).save(buffer, format="PNG", optimize=True)
    return "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode("ascii")


class MountainCarDomain(_Offers):
    """MountainCarContinuous-v0 trajectories of held controls, shown as rendered frames.

    Args:
        seed: Seed of the pool.
        n_trajectories: Pool size N.
        horizon: Steps per trajectory.
        frame_every: Render every k-th step.
        frame_width: Width in pixels of the frames sent to the page.
    """

    name = "mountain_car"
    feature_names = ("final position", "highest position", "mean speed", "effort")
    default_beta = 1.0

    def __init__(
        self,
        seed: int = 0,
        n_trajectories: int = 24,
        horizon: int = 200,
        frame_every: int = 10,
        frame_width: int = 240,
    ) -> None:
        import os

        os.environ.setdefault("SDL_AUDIODRIVER", "dummy")  # frames only: no sound device,
        os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # and no window
        import gymnasium

        from rewardlearn.envs.gym_domain import GymQueryDomain, mountain_car_features

        try:
            env = gymnasium.make("MountainCarContinuous-v0", render_mode="rgb_array")
            env.reset(seed=0)
            env.render()
        except Exception as error:  # gymnasium raises its own DependencyNotInstalled
            raise ImportError(
                f"mountain_car frames are rendered with pygame: pip install pygame ({error})"
            ) from None
        domain = GymQueryDomain(env, mountain_car_features, horizon=horizon, rng=seed)
        rng = as_rng(seed)
        self.controls = rng.uniform(-1.0, 1.0, size=(n_trajectories, domain.n_controls))
        self.features = domain.features(self.controls, seed=seed)
        self._display = []
        for index, controls in enumerate(self.controls):
            env.reset(seed=seed + index)  # the seeds GymQueryDomain.features used
            frames = []
            for t, action in enumerate(domain.actions(controls)):
                if t % frame_every == 0:
                    frames.append(_png(_shrink(env.render(), frame_width)))
                *_, terminated, truncated, _ = env.step(action.astype(np.float32))
                if terminated or truncated:
                    break
            frames.append(_png(_shrink(env.render(), frame_width)))
            self._display.append({"frames": frames})
        env.close()

    def describe(self) -> dict:
        """Frames carry everything; nothing else to draw."""
        return {
            "kind": "frames", "fps": 10,
            "task": "The car tries to climb the hill on the right. Choose the run you prefer.",
        }  # fmt: skip

    def display(self, index: int) -> dict:
        """PNG data URLs of the frames of trajectory ``index``."""
        return self._display[index]

    def text(self, index: int) -> str:
        """The features, in words."""
        values = ", ".join(
            f"{name} {value:+.2f}"
            for name, value in zip(self.feature_names, self.features[index], strict=True)
        )
        return f"normalised {values}"


def _shrink(frame: np.ndarray, width: int) -> np.ndarray:
    step = max(1, frame.shape[1] // width)
    return np.ascontiguousarray(frame[::step, ::step])

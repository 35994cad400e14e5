"""A MuJoCo task's segments render offscreen (EGL) into the frames a person compares."""

import base64
import io
import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

pytest.importorskip("mujoco")
PIL = pytest.importorskip("PIL.Image")

from rewardlearn.humans.segment_frames import segment_display  # noqa: E402

# MUJOCO_GL is read when MuJoCo first makes a GL context, so the rendering runs in a process
# of its own with the variable set from the start
RENDER = textwrap.dedent(
    """
    import sys
    import gymnasium as gym
    import numpy as np
    from rewardlearn.rewards import collect_segments

    env = gym.make("InvertedPendulum-v5", render_mode="rgb_array", width=96, height=96)
    segments = collect_segments(
        env, lambda obs: np.array([3.0 * obs[1]]), 2, 12, rng=0, render=True
    )
    np.savez(sys.argv[1], frames=segments.frames, valid=segments.valid)
    """
)


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    path = tmp_path_factory.mktemp("mujoco") / "frames.npz"
    done = subprocess.run(
        [sys.executable, "-c", RENDER, str(path)],
        env=dict(os.environ, MUJOCO_GL="egl"),
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    if done.returncode and os.environ.get("REWARDLEARN_RENDER_TESTS") != "required":
        last = (done.stderr.strip().splitlines() or ["no message"])[-1]
        pytest.skip(f"no offscreen MuJoCo rendering here (Debian's libegl1 and Mesa): {last}")
    assert done.returncode == 0, done.stderr
    data = np.load(path)
    return data["frames"], data["valid"]


def test_frames_are_offscreen_renders_that_move(rendered):
    frames, valid = rendered
    assert frames.dtype == np.uint8 and frames.shape == (2, 12, 96, 96, 3)
    first = frames[0, 0].astype(float)
    assert first.std() > 5, "a blank image is not a render"
    moved = np.abs(frames[0, valid[0]].astype(float) - first).max(axis=(1, 2, 3))
    assert moved[1:].max() > 0, "the pendulum's frames change as it moves"


def test_the_page_gets_the_mujoco_frames_as_images(rendered):
    frames, valid = rendered
    shown = segment_display(frames[0], valid[0], max_frames=6)
    assert len(shown["frames"]) <= 6 and shown["steps"] == int(valid[0].sum())
    header, encoded = shown["frames"][0].split(",", 1)
    assert header == "data:image/png;base64"
    image = np.asarray(PIL.open(io.BytesIO(base64.b64decode(encoded))).convert("RGB"))
    np.testing.assert_array_equal(image, frames[0, 0])
    json.dumps(shown)  # what the page is sent

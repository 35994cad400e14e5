"""Segments rolled out from a policy, in one env or several stepped together.

:func:`collect_segments` runs whole episodes of a policy and cuts them into the fixed-length
windows of :mod:`rewardlearn.rewards.segments`. Given several copies of an env it steps them
in lockstep and asks an SB3 policy for all their actions in one ``predict`` call, which is
where a rollout of a small policy spends most of its time; one env gives exactly the
segments of the one-env loop.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rewardlearn._validation import as_rng, check_bool, check_positive_int
from rewardlearn.rewards.segments import Segments, _stack, _windows

__all__ = ["collect_segments"]


def _act(policy, obs):
    if hasattr(policy, "predict"):
        action = policy.predict(obs, deterministic=False)
        return action[0] if isinstance(action, tuple) else action
    return policy(obs)


def _act_all(policy, observations: list) -> list:
    """One action per env: a single batched ``predict`` for an SB3 policy on array spaces."""
    if len(observations) == 1:
        return [_act(policy, observations[0])]
    if hasattr(policy, "predict") and all(isinstance(o, np.ndarray) for o in observations):
        actions = _act(policy, np.stack(observations))
        return list(actions)
    return [_act(policy, obs) for obs in observations]


def _frame(env, width: int) -> np.ndarray:
    """``env.render()`` subsampled by a whole stride to at most ``width`` pixels across."""
    image = np.asarray(env.render(), dtype=np.uint8)
    stride = -(-image.shape[1] // width)
    return np.ascontiguousarray(image[::stride, ::stride, :3])


def _check_envs(env) -> list:
    import gymnasium as gym

    envs = [env] if isinstance(env, gym.Env) else env
    if (
        not isinstance(envs, Sequence)
        or isinstance(envs, str)
        or not envs
        or not all(isinstance(e, gym.Env) for e in envs)
    ):
        raise TypeError(
            f"env: expected a gymnasium Env or a non-empty sequence of them, got "
            f"{type(env).__name__}"
        )
    first = envs[0]
    for other in envs[1:]:
        if (other.observation_space, other.action_space) != (
            first.observation_space,
            first.action_space,
        ):
            raise ValueError("env: expected envs with the same observation and action spaces")
    return list(envs)


def collect_segments(
    env,
    policy,
    n_segments: int,
    length: int,
    *,
    rng=None,
    max_episodes: int = 10_000,
    render: bool = False,
    frame_width: int = 160,
) -> Segments:
    """Roll ``policy`` out in ``env`` and cut the episodes into segments of ``length`` steps.

    Each episode is cut into consecutive windows from a random offset; a window that runs
    past a termination is padded with absorbing steps (``valid`` False, true reward 0), one
    that runs past a time-limit truncation is dropped unless the episode is shorter than
    ``length``. Episodes are cut in the order they start, so several envs give segments
    distributed as one env's.

    Args:
        env: A gymnasium env, or a sequence of copies of one (same spaces) stepped together,
            one batched ``policy.predict`` per step (SB3 VecEnvs are not taken: pass their
            envs, or record a VecEnv's episodes with
            :class:`~rewardlearn.rewards.wrappers.LearnedRewardVecEnv` and cut them with
            :func:`~rewardlearn.rewards.segments.segments_from_episodes`).
        policy: An SB3 model or policy (anything with ``predict(obs)``) or a callable
            ``obs -> action``.
        n_segments: Number of segments n.
        length: Steps per segment T.
        rng: Seed or generator of the episode seeds and the offsets.
        max_episodes: Give up (ValueError) after this many episodes.
        render: Also record ``env.render()`` before each step as the segments' ``frames``
            (the envs must be made with ``render_mode="rgb_array"``).
        frame_width: Most pixels across a recorded frame: the render is subsampled by the
            smallest whole stride that fits (a 600-pixel CartPole frame by 4, to 150).

    Returns:
        :class:`~rewardlearn.rewards.segments.Segments` with true rewards (and frames if
        ``render``).
    """
    envs = _check_envs(env)
    if not (hasattr(policy, "predict") or callable(policy)):
        raise TypeError(
            f"policy: expected an object with predict(obs) or a callable, got {policy!r}"
        )
    n_segments = check_positive_int(n_segments, "n_segments")
    length = check_positive_int(length, "length")
    max_episodes = check_positive_int(max_episodes, "max_episodes")
    render = check_bool(render, "render")
    frame_width = check_positive_int(frame_width, "frame_width")
    if render and any(e.render_mode != "rgb_array" for e in envs):
        raise ValueError(
            f"env: render=True needs envs made with render_mode='rgb_array', got "
            f"render_mode={envs[0].render_mode!r}"
        )
    generator = as_rng(rng)
    windows: list = []
    # episodes are numbered as they start and cut in that order, as one env would run them:
    # taking them as they end would favour short episodes, which end first
    number = list(range(len(envs)))
    started, next_cut, ended = len(envs), 0, {}
    observations = [e.reset(seed=int(generator.integers(2**31 - 1)))[0] for e in envs]
    episodes: list = [[] for _ in envs]
    running = list(range(len(envs)))
    while running:
        frames = {i: _frame(envs[i], frame_width) if render else None for i in running}
        actions = _act_all(policy, [observations[i] for i in running])
        for i, action in zip(list(running), actions, strict=True):
            next_obs, reward, terminated, truncated, _ = envs[i].step(action)
            step = (observations[i], np.asarray(action), next_obs, bool(terminated))
            episodes[i].append((*step, float(reward), frames[i]))
            observations[i] = next_obs
            if not (terminated or truncated):
                continue
            ended[number[i]] = (episodes[i], bool(terminated))
            while next_cut in ended:
                for window in _windows(*ended.pop(next_cut), length, generator):
                    windows.append(window)
                    if len(windows) == n_segments:
                        return _stack(windows)
                next_cut += 1
            episodes[i] = []
            if started == max_episodes:
                running.remove(i)
                continue
            number[i], started = started, started + 1
            observations[i] = envs[i].reset(seed=int(generator.integers(2**31 - 1)))[0]
    raise ValueError(
        f"max_episodes: {max_episodes} episodes gave {len(windows)} of {n_segments} segments"
    )

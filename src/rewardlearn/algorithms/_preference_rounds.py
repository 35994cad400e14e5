"""The loop of :class:`rewardlearn.algorithms.PreferenceRL`, run by its ``fit``."""

from __future__ import annotations

import time
from collections import defaultdict
from contextlib import contextmanager

import gymnasium as gym
import numpy as np
from stable_baselines3.common.env_util import make_vec_env

from rewardlearn.algorithms._preference_checkpoint import PreferenceCheckpoint, batch_key
from rewardlearn.algorithms._preference_loop import ask_teacher, select_pairs
from rewardlearn.rewards.ensemble import make_ensemble
from rewardlearn.rewards.preference import SegmentFeedback, train_reward_model
from rewardlearn.rewards.relabel import relabel_replay_buffer
from rewardlearn.rewards.rollouts import collect_segments
from rewardlearn.rewards.segments import Segments, segments_from_episodes
from rewardlearn.rewards.wrappers import LearnedRewardVecEnv
from rewardlearn.teachers.returns import ReturnsTeacher

PHASES = (
    "segments",
    "queries",
    "teacher",
    "reward_training",
    "relabelling",
    "policy",
    "checkpoint",
)


def _seed(rng) -> int:
    return int(rng.integers(2**31 - 1))


def _round_return(earlier: list, now: list) -> float:
    """Mean true return (Monitor's ``"r"``) of the episodes finished since ``earlier``.

    Falls back to all episodes in SB3's buffer when none finished in the round, and NaN
    when there are none at all.
    """
    new = [info for info in now if not any(info is old for old in earlier)]
    episodes = [info["r"] for info in (new or now)]
    return float(np.mean(episodes)) if episodes else float("nan")


class _StepCounter(gym.Wrapper):
    """Counts the steps taken in the env it wraps."""

    def __init__(self, env) -> None:
        super().__init__(env)
        self.steps = 0

    def step(self, action):
        self.steps += 1
        return self.env.step(action)


class _Clock:
    """Wall seconds spent in each phase of the loop."""

    def __init__(self, start: dict | None = None) -> None:
        self.seconds = defaultdict(float, start or {})

    @contextmanager
    def __call__(self, phase: str):
        began = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[phase] += time.perf_counter() - began

    def as_dict(self) -> dict:
        return {phase: float(self.seconds[phase]) for phase in PHASES}


def _check_teacher(teacher, settings: dict, rng):
    if teacher is None:
        return ReturnsTeacher(settings["teacher_beta"], rng=_seed(rng))
    if not any(hasattr(teacher, name) for name in ("compare_segments", "compare", "answer")):
        raise TypeError(
            "teacher: expected compare_segments(segments, pairs, key=), compare(returns) or "
            f"answer(query), got {teacher!r}"
        )
    return teacher


def _new_batch(state: dict, round_index: int, n_asked: int):
    """Fresh segments and the chosen pairs of this round, as ``(used segments, pairs)``."""
    settings, rng, clock = state["settings"], state["rng"], state["clock"]
    n_segments = settings["segments_per_round"] or max(16, 4 * n_asked)
    fresh = None
    with clock("segments"):
        if settings["segment_source"] == "training" and not state["renders"]:
            fresh = segments_from_episodes(
                state["wrapped"].pop_episodes(),
                n_segments,
                settings["segment_length"],
                rng=_seed(rng),
            )
        if fresh is None or len(fresh) < 2:
            before = sum(probe.steps for probe in state["probes"])
            fresh = collect_segments(
                state["probes"], state["policy"], n_segments, settings["segment_length"],
                rng=_seed(rng), render=state["renders"],
            )  # fmt: skip
            # every step the rollouts took, whole episodes and not only the windows
            state["env_steps"] += sum(probe.steps for probe in state["probes"]) - before
    with clock("queries"):
        pool = n_asked * settings["candidates_per_query"]
        pairs = select_pairs(
            state["reward"], fresh, n_asked, pool, settings["query_selection"], rng
        )
    used, inverse = np.unique(pairs, return_inverse=True)
    return fresh.subset(used), inverse.reshape(pairs.shape)


def _round_labels(state: dict, round_index: int, n_asked: int):
    """This round's segments and answers (kept ones, or asked and kept now); None if skipped."""
    checkpoint, settings, clock = state["checkpoint"], state["settings"], state["clock"]
    kept = checkpoint.load_batch(round_index) if checkpoint else None
    if kept is not None and kept["answered"]:
        return _labelled(kept["segments"], kept["pairs"], kept["answers"])
    if kept is not None:  # asked before an interruption, never answered
        segments, pairs = kept["segments"], kept["pairs"]
    else:
        segments, pairs = _new_batch(state, round_index, n_asked)
        if checkpoint:
            with clock("checkpoint"):
                checkpoint.save_pending(round_index, segments, pairs)
    with clock("teacher"):
        pairs, answered = ask_teacher(
            state["teacher"], segments, pairs, model=settings["comparison_model"], beta=1.0,
            key=batch_key(round_index),
        )  # fmt: skip
    if checkpoint:
        with clock("checkpoint"):
            checkpoint.save_answers(round_index, pairs, answered)
    return _labelled(segments, pairs, answered)


def _labelled(segments: Segments, pairs: np.ndarray, answered):
    """``(segments, SegmentFeedback)`` of the answered pairs, or None if there are none."""
    if answered is None:
        return None
    return segments, SegmentFeedback(pairs, answered)


def _indexed_labels(state: dict) -> list:
    """Each round's labels with indices into all rounds' segments together."""
    offsets = np.cumsum([0] + [len(s) for s in state["segments"]])
    return [
        SegmentFeedback(labels.indices + offset, labels.feedback)
        for labels, offset in zip(state["labels"], offsets[:-1], strict=True)
    ]


def _train_reward(state: dict, round_index: int) -> float:
    settings, rng = state["settings"], state["rng"]
    labels = _indexed_labels(state)
    with state["clock"]("reward_training"):
        history = train_reward_model(
            state["reward"],
            Segments.concatenate(state["segments"]),
            labels,
            steps=settings["reward_steps"],
            batch_size=settings["reward_batch_size"] or sum(len(label) for label in labels),
            lr=settings["reward_lr"],
            weight_decay=settings["reward_weight_decay"],
            rng=_seed(rng),
        )
    if getattr(state["policy"], "replay_buffer", None) is not None and settings["relabel"]:
        with state["clock"]("relabelling"):
            wrapped = state["wrapped"]
            relabel_replay_buffer(state["policy"], state["reward"], scale=wrapped.reward_scale)
    return float(np.mean([member[-1] for member in history]))


def _setup(env_id: str, teacher, settings: dict, learner_kwargs: dict, rng, checkpoint_dir):
    teacher = _check_teacher(teacher, settings, rng)
    renders = bool(getattr(teacher, "renders", False))
    probes = [  # copies of the env the segments are rolled out in, stepped together
        _StepCounter(gym.make(env_id, render_mode="rgb_array") if renders else gym.make(env_id))
        for _ in range(settings["n_envs"])
    ]
    reward = make_ensemble(
        probes[0].observation_space,
        probes[0].action_space,
        settings["ensemble_size"],
        seed=_seed(rng),
        kind=settings["reward_kind"],
        hidden=settings["reward_hidden"],
    )
    venv = make_vec_env(env_id, n_envs=settings["n_envs"], seed=_seed(rng))
    wrapped = LearnedRewardVecEnv(
        venv,
        reward,
        normalize_reward=settings["normalize_reward"],
        record_episodes=settings["segment_source"] == "training",
    )
    policy = settings["learner"]("MlpPolicy", wrapped, seed=_seed(rng), verbose=0, **learner_kwargs)
    state = {
        "settings": settings, "rng": rng, "teacher": teacher, "renders": renders,
        "probes": probes, "reward": reward, "wrapped": wrapped, "policy": policy,
        "segments": [], "labels": [], "history": [], "losses": [], "env_steps": 0, "steps": [],
        "first_round": 0, "checkpoint": None, "clock": _Clock(),
    }  # fmt: skip
    if checkpoint_dir is not None:
        fingerprint = {**settings, "env": env_id, "learner_kwargs": learner_kwargs}
        checkpoint = state["checkpoint"] = PreferenceCheckpoint(checkpoint_dir, fingerprint)
        progress = checkpoint.progress()
        if progress is not None:
            state["policy"], state["reward"] = checkpoint.load_round(
                progress, settings["learner"], wrapped, rng
            )
            state.update(
                first_round=progress["rounds_done"],
                history=list(progress["history"]),
                losses=list(progress["losses"]),
                steps=list(progress["steps"]),
                env_steps=int(progress["env_steps"]),
                clock=_Clock(progress["timings"]),
            )
            for round_index in range(progress["rounds_done"]):
                kept = checkpoint.load_batch(round_index)
                if kept is not None and kept["answers"] is not None:
                    state["segments"].append(kept["segments"])
                    state["labels"].append(SegmentFeedback(kept["pairs"], kept["answers"]))
    return state


def run_preference_rl(
    env_id: str, teacher, settings: dict, learner_kwargs: dict, rng, checkpoint_dir=None
) -> dict:
    """Rounds of segments, queries, answers, reward training and policy training.

    With ``checkpoint_dir``, every batch of answers is kept the moment it arrives and the
    whole state after every round; a run that finds a checkpoint there continues from it.

    Returns:
        The learned attributes of :class:`PreferenceRL`, by name.
    """
    state = _setup(env_id, teacher, settings, learner_kwargs, rng, checkpoint_dir)
    steps = np.diff(np.linspace(0, settings["total_timesteps"], settings["n_rounds"] + 1).round())
    policy, clock = state["policy"], state["clock"]
    for round_index in range(state["first_round"], settings["n_rounds"]):
        n_asked = int(settings["labels"][round_index])
        labelled = _round_labels(state, round_index, n_asked) if n_asked else None
        if labelled is not None:
            state["segments"].append(labelled[0])
            state["labels"].append(labelled[1])
        if state["labels"] and labelled is not None:
            state["losses"].append(_train_reward(state, round_index))
        else:
            state["losses"].append(state["losses"][-1] if state["losses"] else np.nan)
        earlier = list(policy.ep_info_buffer or [])
        if steps[round_index]:
            state["wrapped"].pop_episodes()  # segments come from the episodes of this round only
            with clock("policy"):
                policy.learn(int(steps[round_index]), reset_num_timesteps=round_index == 0)
            state["env_steps"] += int(steps[round_index])
        state["history"].append(_round_return(earlier, list(policy.ep_info_buffer or [])))
        state["steps"].append(state["env_steps"])
        if state["checkpoint"]:
            with clock("checkpoint"):
                state["checkpoint"].save_round(
                    round_index, policy=policy, reward=state["reward"], wrapper=state["wrapped"],
                    rng=rng, results={
                        "history": state["history"], "losses": state["losses"],
                        "env_steps": state["env_steps"], "steps": state["steps"],
                        "timings": clock.as_dict(),
                    },
                )  # fmt: skip
    return _results(state)


def _results(state: dict) -> dict:
    labels = _indexed_labels(state)
    return {
        "reward_": state["reward"],
        "policy_": state["policy"],
        "labels_": SegmentFeedback.concatenate(labels) if labels else None,
        "segments_": Segments.concatenate(state["segments"]) if state["segments"] else None,
        "history_": np.asarray(state["history"], dtype=float),
        "reward_losses_": np.asarray(state["losses"], dtype=float),
        "env_steps_": state["env_steps"],
        "env_steps_by_round_": np.asarray(state["steps"], dtype=int),
        "labels_per_round_": np.asarray(state["settings"]["labels"], dtype=int),
        "timings_": state["clock"].as_dict(),
    }

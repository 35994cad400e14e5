"""The loop of :class:`rewardlearn.algorithms.PreferenceRL`, run by its ``fit``."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from stable_baselines3.common.env_util import make_vec_env

from rewardlearn.algorithms._preference_loop import ask_teacher, select_pairs
from rewardlearn.rewards.ensemble import make_ensemble
from rewardlearn.rewards.preference import SegmentFeedback, train_reward_model
from rewardlearn.rewards.segments import Segments, collect_segments, segments_from_episodes
from rewardlearn.rewards.wrappers import LearnedRewardVecEnv
from rewardlearn.teachers.returns import ReturnsTeacher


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


def run_preference_rl(env_id: str, teacher, settings: dict, learner_kwargs: dict, rng) -> dict:
    """Rounds of segments, queries, answers, reward training and policy training.

    Returns:
        The learned attributes of :class:`PreferenceRL`, by name.
    """
    if teacher is None:
        teacher = ReturnsTeacher(settings["teacher_beta"], rng=_seed(rng))
    elif not (hasattr(teacher, "compare") or hasattr(teacher, "answer")):
        raise TypeError(f"teacher: expected compare(returns) or answer(query), got {teacher!r}")
    probe = gym.make(env_id)
    reward = make_ensemble(
        probe.observation_space,
        probe.action_space,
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
    n_rounds = settings["n_rounds"]
    steps = np.diff(np.linspace(0, settings["total_timesteps"], n_rounds + 1).round()).astype(int)
    all_segments: list[Segments] = []
    all_labels: list[SegmentFeedback] = []
    n_kept = 0
    history, losses, env_steps = [], [], 0
    for round_index in range(n_rounds):
        n_asked = int(settings["labels"][round_index])
        if n_asked:
            n_segments = settings["segments_per_round"] or max(16, 4 * n_asked)
            fresh = None
            if settings["segment_source"] == "training":  # the learner's last round's episodes
                fresh = segments_from_episodes(
                    wrapped.pop_episodes(), n_segments, settings["segment_length"], rng=_seed(rng)
                )
            if fresh is None or len(fresh) < 2:
                fresh = collect_segments(
                    probe, policy, n_segments, settings["segment_length"], rng=_seed(rng)
                )
                env_steps += int(fresh.valid.sum())
            pool = n_asked * settings["candidates_per_query"]
            pairs = select_pairs(reward, fresh, n_asked, pool, settings["query_selection"], rng)
            answered = ask_teacher(
                teacher, fresh, pairs, model=settings["comparison_model"], beta=1.0
            )
            used, inverse = np.unique(pairs, return_inverse=True)
            all_segments.append(fresh.subset(used))
            indices = inverse.reshape(pairs.shape) + n_kept
            all_labels.append(SegmentFeedback(indices, answered))
            n_kept += len(used)
            segments = Segments.concatenate(all_segments)
            history_losses = train_reward_model(
                reward,
                segments,
                all_labels,
                epochs=settings["reward_epochs"],
                batch_size=max(64, sum(len(label) for label in all_labels)),
                lr=settings["reward_lr"],
                rng=_seed(rng),
            )
            losses.append(float(np.mean([member[-1] for member in history_losses])))
        else:
            losses.append(losses[-1] if losses else np.nan)
        earlier = list(policy.ep_info_buffer or [])
        if steps[round_index]:
            wrapped.pop_episodes()  # segments come from the episodes of this round only
            policy.learn(int(steps[round_index]), reset_num_timesteps=round_index == 0)
            env_steps += int(steps[round_index])
        history.append(_round_return(earlier, list(policy.ep_info_buffer or [])))
    return {
        "reward_": reward,
        "policy_": policy,
        "labels_": SegmentFeedback.concatenate(all_labels) if all_labels else None,
        "segments_": Segments.concatenate(all_segments) if all_segments else None,
        "history_": np.asarray(history),
        "reward_losses_": np.asarray(losses),
        "env_steps_": env_steps,
        "labels_per_round_": np.asarray(settings["labels"], dtype=int),
    }

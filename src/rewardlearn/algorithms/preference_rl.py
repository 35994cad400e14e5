"""Deep reinforcement learning from human preferences (Christiano et al. 2017).

Three processes take turns: the policy acts in the environment on the learned reward; pairs
of segments of its rollouts are chosen (by ensemble disagreement, at random, or by any
acquisition function of :data:`rewardlearn.active.ACQUISITIONS`) and shown to a teacher who
says which is better; and an ensemble of reward networks is fitted to all answers so far by
the Bradley-Terry (or Thurstone) likelihood of :class:`rewardlearn.feedback.Comparison`.
The policy is any stable-baselines3 learner, trained through
:class:`rewardlearn.rewards.LearnedRewardVecEnv`. Needs PyTorch and stable-baselines3 (the
``deep`` extra); they are imported by ``fit``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

from rewardlearn._validation import (
    as_rng,
    check_bool,
    check_choice,
    check_nonnegative,
    check_positive,
    check_positive_int,
    check_positive_ints,
)
from rewardlearn.algorithms._base import EstimatorMixin

__all__ = ["PreferenceRL"]

_LEARNERS = ("ppo", "a2c", "sac", "td3", "dqn")


def _learner_class(learner):
    import stable_baselines3 as sb3

    if isinstance(learner, str):
        name = check_choice(learner.lower(), "learner", _LEARNERS)
        return getattr(sb3, name.upper())
    if isinstance(learner, type) and hasattr(learner, "learn"):
        return learner
    raise TypeError(f"learner: expected one of {_LEARNERS} or an SB3 class, got {learner!r}")


class PreferenceRL(EstimatorMixin):
    """A policy and a reward ensemble learned from a teacher's comparisons of segments.

    Args:
        learner: ``"ppo"``, ``"a2c"``, ``"sac"``, ``"td3"``, ``"dqn"`` or an SB3 algorithm class.
        n_labels: Comparisons asked in all.
        segment_length: Steps per segment.
        ensemble_size: Reward networks K.
        query_selection: ``"disagreement"``, ``"random"`` or another name in
            :data:`rewardlearn.active.ACQUISITIONS`.
        teacher: Answers the comparisons: anything with ``compare_segments(segments,
            pairs, key=)`` (it sees the segments, with their rendered ``frames`` when it has
            ``renders = True``: a person, :class:`rewardlearn.web.PersonTeacher`),
            ``compare(returns, model=, beta=)``
            (:class:`rewardlearn.teachers.ReturnsTeacher`) or ``answer(Comparison)`` over
            one-feature (true return) options; None: a Boltzmann teacher of rationality
            ``teacher_beta`` on the true segment returns.
        total_timesteps: Environment steps of policy training in all.
        n_rounds: Rounds of (segments, labels, reward training, policy training).
        label_schedule: ``"constant"``, ``"decreasing"`` or ``n_rounds`` fractions.
        candidates_per_query: Random candidate pairs scored per pair asked.
        segments_per_round: Segments drawn each round (None: four per label of the
            round, at least 16).
        segment_source: ``"fresh"``: each round rolls the current policy out for its
            segments, in ``n_envs`` envs stepped together (steps counted in
            ``env_steps_``); ``"training"``: segments are cut
            from the learner's episodes of the previous round, at no extra steps (fresh
            rollouts only in the first round).
        teacher_beta: Rationality of the default teacher.
        comparison_model: ``"bradley_terry"`` or ``"thurstone"``, the learner's likelihood.
        reward_kind: ``"state"``, ``"state_action"`` or ``"transition"``.
        reward_hidden: Hidden widths of each reward network.
        reward_steps: Gradient steps of each reward network per round.
        reward_batch_size: Answers per step, drawn afresh each step from all the answers
            so far (all of them while there are no more); each step evaluates only the
            segments it compares, so a round's reward training costs the same however
            many answers there are. None (the default): every step on all the answers,
            which learned better on CartPole with 150 labels (mean return over seeds 0-9
            367 against 265 with 64) but costs in proportion to the answers.
        reward_lr: Adam learning rate of the reward networks.
        reward_weight_decay: Adam's L2 penalty on the reward networks (Christiano et al.
            regularise theirs so that they do not fit the noise of near-equal comparisons).
        normalize_reward: Divide the learned reward by a running std before the learner.
        relabel: After each reward update, recompute the rewards of the transitions in an
            off-policy learner's replay buffer (PEBBLE; Lee, Smith & Abbeel 2021).
        checkpoint_dir: A folder that keeps every batch of answers as soon as it arrives
            and the learner, reward and random state after every round; ``fit`` on a folder
            that holds a checkpoint continues from it, asking no answered question again
            (a folder of a run with other settings is refused). None: no checkpoints.
        n_envs: Parallel environments of the learner, and of the segment rollouts.
        learner_kwargs: Keyword arguments of the SB3 learner (None: its defaults).
        random_state: Seed of everything (segments, queries, teacher, networks, learner).

    Attributes:
        reward_: The learned :class:`rewardlearn.rewards.RewardEnsemble`.
        policy_: The trained SB3 model.
        labels_: :class:`rewardlearn.rewards.SegmentFeedback` of all answers.
        segments_: The :class:`rewardlearn.rewards.Segments` the labels index.
        history_: ``(n_rounds,)`` mean true return of the learner's training episodes that
            ended in each round (the environment's own reward, which the learner never
            sees; SB3's buffer of recent episodes where none ended in a round).
        env_steps_: Environment steps taken: policy training plus the rollouts made for
            segments.
        env_steps_by_round_: ``(n_rounds,)`` ``env_steps_`` at the end of each round.
        reward_losses_: ``(n_rounds,)`` final mean reward-training loss of each round.
        labels_per_round_: ``(n_rounds,)`` labels asked in each round (the schedule).
        timings_: Wall seconds by phase: ``"segments"`` (rollouts for segments),
            ``"queries"`` (pair selection), ``"teacher"``, ``"reward_training"``,
            ``"relabelling"``, ``"policy"`` (the SB3 learner) and ``"checkpoint"``; summed
            over the rounds of an interrupted and resumed run.
    """

    def __init__(
        self,
        *,
        learner="ppo",
        n_labels: int = 200,
        segment_length: int = 25,
        ensemble_size: int = 3,
        query_selection: str = "disagreement",
        teacher=None,
        total_timesteps: int = 20_000,
        n_rounds: int = 4,
        label_schedule="decreasing",
        candidates_per_query: int = 4,
        segments_per_round: int | None = None,
        segment_source: str = "fresh",
        teacher_beta: float = 1.0,
        comparison_model: str = "bradley_terry",
        reward_kind: str = "state",
        reward_hidden: Sequence[int] = (32, 32),
        reward_steps: int = 30,
        reward_batch_size: int | None = None,
        reward_lr: float = 3e-3,
        reward_weight_decay: float = 0.0,
        normalize_reward: bool = True,
        relabel: bool = True,
        checkpoint_dir=None,
        n_envs: int = 4,
        learner_kwargs: dict | None = None,
        random_state=None,
    ) -> None:
        self.learner = learner
        self.n_labels = n_labels
        self.segment_length = segment_length
        self.ensemble_size = ensemble_size
        self.query_selection = query_selection
        self.teacher = teacher
        self.total_timesteps = total_timesteps
        self.n_rounds = n_rounds
        self.label_schedule = label_schedule
        self.candidates_per_query = candidates_per_query
        self.segments_per_round = segments_per_round
        self.segment_source = segment_source
        self.teacher_beta = teacher_beta
        self.comparison_model = comparison_model
        self.reward_kind = reward_kind
        self.reward_hidden = reward_hidden
        self.reward_steps = reward_steps
        self.reward_batch_size = reward_batch_size
        self.reward_lr = reward_lr
        self.reward_weight_decay = reward_weight_decay
        self.normalize_reward = normalize_reward
        self.relabel = relabel
        self.checkpoint_dir = checkpoint_dir
        self.n_envs = n_envs
        self.learner_kwargs = learner_kwargs
        self.random_state = random_state

    def _check_settings(self) -> dict:
        from rewardlearn.active.acquisition import ACQUISITIONS
        from rewardlearn.algorithms._preference_loop import labels_per_round
        from rewardlearn.feedback.choices import COMPARISON_MODELS
        from rewardlearn.rewards.networks import KINDS

        settings = {
            "n_labels": check_positive_int(self.n_labels, "n_labels"),
            "segment_length": check_positive_int(self.segment_length, "segment_length"),
            "ensemble_size": check_positive_int(self.ensemble_size, "ensemble_size"),
            "total_timesteps": check_positive_int(self.total_timesteps, "total_timesteps"),
            "n_rounds": check_positive_int(self.n_rounds, "n_rounds"),
            "candidates_per_query": check_positive_int(
                self.candidates_per_query, "candidates_per_query"
            ),
            "teacher_beta": check_positive(self.teacher_beta, "teacher_beta", "rationality"),
            "reward_hidden": check_positive_ints(self.reward_hidden, "reward_hidden"),
            "reward_steps": check_positive_int(self.reward_steps, "reward_steps"),
            "reward_batch_size": (
                None
                if self.reward_batch_size is None
                else check_positive_int(self.reward_batch_size, "reward_batch_size")
            ),
            "reward_lr": check_positive(self.reward_lr, "reward_lr"),
            "reward_weight_decay": check_nonnegative(
                self.reward_weight_decay, "reward_weight_decay"
            ),
            "normalize_reward": check_bool(self.normalize_reward, "normalize_reward"),
            "relabel": check_bool(self.relabel, "relabel"),
            "n_envs": check_positive_int(self.n_envs, "n_envs"),
            "comparison_model": check_choice(
                self.comparison_model, "comparison_model", COMPARISON_MODELS
            ),
            "reward_kind": check_choice(self.reward_kind, "reward_kind", KINDS),
            "segment_source": check_choice(
                self.segment_source, "segment_source", ("fresh", "training")
            ),
            "learner": _learner_class(self.learner),
        }
        names = ("random", *ACQUISITIONS)
        selection = self.query_selection
        if not isinstance(selection, str) or selection not in names:
            raise ValueError(f"query_selection: expected one of {names}, got {selection!r}")
        settings["query_selection"] = selection
        settings["segments_per_round"] = (
            None
            if self.segments_per_round is None
            else check_positive_int(self.segments_per_round, "segments_per_round")
        )
        if self.checkpoint_dir is not None and not isinstance(
            self.checkpoint_dir, (str, os.PathLike)
        ):
            raise TypeError(
                f"checkpoint_dir: expected a folder path or None, got {self.checkpoint_dir!r}"
            )
        if self.learner_kwargs is not None and not isinstance(self.learner_kwargs, dict):
            raise TypeError(f"learner_kwargs: expected a dict or None, got {self.learner_kwargs!r}")
        settings["labels"] = labels_per_round(
            settings["n_labels"], settings["n_rounds"], self.label_schedule
        )
        return settings

    def fit(self, env, teacher=None) -> PreferenceRL:
        """Run the loop of Christiano et al. (2017) on ``env``.

        Args:
            env: A gymnasium env id (``"CartPole-v1"``) or a registered gymnasium env (its
                ``spec.id`` makes the learner's envs).
            teacher: Overrides the ``teacher`` setting for this fit.

        Returns:
            self.
        """
        from rewardlearn.algorithms._preference_rounds import run_preference_rl

        settings = self._check_settings()
        rng = as_rng(self.random_state, "random_state")
        env_id = env if isinstance(env, str) else getattr(getattr(env, "spec", None), "id", None)
        if not isinstance(env_id, str):
            raise TypeError(f"env: expected a gymnasium env id or a registered env, got {env!r}")
        teacher = teacher if teacher is not None else self.teacher
        result = run_preference_rl(
            env_id, teacher, settings, dict(self.learner_kwargs or {}), rng, self.checkpoint_dir
        )
        for name, value in result.items():
            setattr(self, name, value)
        return self

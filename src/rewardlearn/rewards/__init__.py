"""Neural reward models and what trains and uses them: deep RL from human preferences.

Reward networks on gymnasium spaces (``r(s)``, ``r(s, a)``, ``r(s, a, s')`` and the shaped
AIRL form; Christiano et al. 2017; Fu et al. 2018), ensembles with their spread as
uncertainty, saving and loading, fixed-length segments of rollouts, the comparison loss on
segments (the feedback module's own likelihood), and env wrappers that hand an SB3 learner
the learned reward. Needs PyTorch, gymnasium and stable-baselines3 (the ``deep`` extra);
``import rewardlearn`` does not import this package until ``rewardlearn.rewards`` is used.
"""

from rewardlearn.rewards.ensemble import RewardEnsemble, make_ensemble
from rewardlearn.rewards.networks import KINDS, RewardModel, RewardNet, ShapedRewardNet
from rewardlearn.rewards.preference import (
    SegmentFeedback,
    preference_log_likelihood,
    segment_comparisons,
    segment_returns,
    train_reward_model,
)
from rewardlearn.rewards.relabel import relabel_replay_buffer
from rewardlearn.rewards.rollouts import collect_segments
from rewardlearn.rewards.segments import (
    SCHEMA_VERSION,
    Segments,
    load_segments,
    save_segments,
    segments_from_episodes,
)
from rewardlearn.rewards.serialization import load_reward_model, save_reward_model
from rewardlearn.rewards.snippets import ranked_snippet_comparisons, trajectory_snippets
from rewardlearn.rewards.spaces import RunningNormalizer, SpaceEncoder
from rewardlearn.rewards.wrappers import LearnedRewardVecEnv, LearnedRewardWrapper

__all__ = [
    "KINDS",
    "SCHEMA_VERSION",
    "LearnedRewardVecEnv",
    "LearnedRewardWrapper",
    "RewardEnsemble",
    "RewardModel",
    "RewardNet",
    "RunningNormalizer",
    "SegmentFeedback",
    "Segments",
    "ShapedRewardNet",
    "SpaceEncoder",
    "collect_segments",
    "load_reward_model",
    "load_segments",
    "make_ensemble",
    "preference_log_likelihood",
    "ranked_snippet_comparisons",
    "relabel_replay_buffer",
    "save_reward_model",
    "save_segments",
    "segment_comparisons",
    "segment_returns",
    "segments_from_episodes",
    "train_reward_model",
    "trajectory_snippets",
]

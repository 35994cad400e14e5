"""PreferenceRL's checkpoints: an interrupted run resumes with no answer lost or asked twice."""

import json

import numpy as np
import pytest
import torch

from rewardlearn.algorithms import PreferenceRL, _preference_rounds
from rewardlearn.teachers import ReturnsTeacher

SMALL = {
    "n_labels": 9,
    "n_rounds": 3,
    "label_schedule": "constant",
    "segment_length": 10,
    "ensemble_size": 2,
    "total_timesteps": 768,
    "reward_steps": 3,
    "n_envs": 2,
    "learner_kwargs": {"n_steps": 32, "batch_size": 64, "n_epochs": 2},
    "random_state": 0,
}


class KilledError(Exception):
    """Stands for the process being killed."""


class RecordingTeacher:
    """A Boltzmann teacher on the true returns that remembers what it was asked."""

    def __init__(self, fail_on_call: int | None = None) -> None:
        self.calls = []
        self.fail_on_call = fail_on_call
        self.teacher = ReturnsTeacher(2.0, rng=1)

    def compare_segments(self, segments, pairs, *, key):
        self.calls.append({"key": key, "pairs": pairs.copy(), "obs": segments.obs.copy()})
        if len(self.calls) == self.fail_on_call:
            raise KilledError(key)
        return self.teacher.compare(segments.true_returns()[pairs], model="bradley_terry")


@pytest.fixture(autouse=True)
def one_torch_thread():
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def test_a_run_interrupted_while_asking_resumes_with_the_same_question(tmp_path):
    first = RecordingTeacher(fail_on_call=2)
    with pytest.raises(KilledError):
        PreferenceRL(checkpoint_dir=tmp_path, **SMALL).fit("CartPole-v1", teacher=first)
    progress = json.loads((tmp_path / "progress.json").read_text())
    assert progress["rounds_done"] == 1
    second = RecordingTeacher()
    resumed = PreferenceRL(checkpoint_dir=tmp_path, **SMALL).fit("CartPole-v1", teacher=second)
    # the unanswered batch is asked again, identically; the answered one never
    assert [call["key"] for call in second.calls] == ["round-0001", "round-0002"]
    np.testing.assert_array_equal(second.calls[0]["pairs"], first.calls[1]["pairs"])
    np.testing.assert_array_equal(second.calls[0]["obs"], first.calls[1]["obs"])
    assert len(resumed.labels_) == SMALL["n_labels"]
    assert resumed.history_.shape == (3,) and resumed.reward_losses_.shape == (3,)
    # the first round's answers are the ones given before the interruption
    stored = json.loads((tmp_path / "labels" / "round-0000.json").read_text())
    np.testing.assert_array_equal(resumed.labels_.feedback.chosen[:3], stored["chosen"])
    assert resumed.timings_["policy"] > 0 and resumed.timings_["reward_training"] > 0


def test_answers_that_arrived_before_a_crash_are_not_asked_again(tmp_path, monkeypatch):
    train = _preference_rounds.train_reward_model
    calls = []

    def crash_on_second_round(*args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            raise KilledError("killed while training")
        return train(*args, **kwargs)

    monkeypatch.setattr(_preference_rounds, "train_reward_model", crash_on_second_round)
    first = RecordingTeacher()
    with pytest.raises(KilledError):
        PreferenceRL(checkpoint_dir=tmp_path, **SMALL).fit("CartPole-v1", teacher=first)
    assert [call["key"] for call in first.calls] == ["round-0000", "round-0001"]
    monkeypatch.setattr(_preference_rounds, "train_reward_model", train)
    second = RecordingTeacher()
    resumed = PreferenceRL(checkpoint_dir=tmp_path, **SMALL).fit("CartPole-v1", teacher=second)
    assert [call["key"] for call in second.calls] == ["round-0002"]
    stored = json.loads((tmp_path / "labels" / "round-0001.json").read_text())
    np.testing.assert_array_equal(resumed.labels_.feedback.chosen[3:6], stored["chosen"])
    assert len(resumed.labels_) == 9 and len(resumed.segments_) >= 2


def test_a_finished_run_reloads_without_asking_anything(tmp_path):
    done = PreferenceRL(checkpoint_dir=tmp_path, **SMALL).fit(
        "CartPole-v1", teacher=RecordingTeacher()
    )
    again_teacher = RecordingTeacher()
    again = PreferenceRL(checkpoint_dir=tmp_path, **SMALL).fit("CartPole-v1", teacher=again_teacher)
    assert again_teacher.calls == []
    np.testing.assert_array_equal(again.labels_.feedback.chosen, done.labels_.feedback.chosen)
    np.testing.assert_array_equal(again.history_, done.history_)
    obs = np.zeros((4, 4), dtype=np.float32)
    np.testing.assert_allclose(again.reward_.predict(obs), done.reward_.predict(obs), rtol=1e-6)
    np.testing.assert_array_equal(again.policy_.predict(obs, deterministic=True)[0],
                                  done.policy_.predict(obs, deterministic=True)[0])  # fmt: skip


def test_a_folder_of_a_run_with_other_settings_is_refused(tmp_path):
    PreferenceRL(checkpoint_dir=tmp_path, **SMALL).fit("CartPole-v1")
    other = {**SMALL, "n_labels": 12}
    with pytest.raises(ValueError, match=r"checkpoint_dir: .* other settings .*n_labels"):
        PreferenceRL(checkpoint_dir=tmp_path, **other).fit("CartPole-v1")
    with pytest.raises(TypeError, match="checkpoint_dir"):
        PreferenceRL(checkpoint_dir=3, **SMALL).fit("CartPole-v1")
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match=r"checkpoint_dir: .* not a folder"):
        PreferenceRL(checkpoint_dir=tmp_path / "file", **SMALL).fit("CartPole-v1")


def test_an_off_policy_run_keeps_and_relabels_its_replay_buffer(tmp_path):
    settings = {
        **SMALL, "learner": "sac", "total_timesteps": 300, "n_envs": 1,
        "reward_kind": "state_action",
        "learner_kwargs": {"learning_starts": 50, "buffer_size": 1000, "batch_size": 32},
    }  # fmt: skip
    learned = PreferenceRL(checkpoint_dir=tmp_path, **settings).fit("Pendulum-v1")
    assert learned.timings_["relabelling"] > 0
    assert (tmp_path / "state" / "round-0002" / "replay_buffer.pkl").exists()
    plain = PreferenceRL(**{**settings, "relabel": False}).fit("Pendulum-v1")
    assert plain.timings_["relabelling"] == 0

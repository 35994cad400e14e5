"""Checkpoints of :class:`rewardlearn.algorithms.PreferenceRL`: no answer is ever asked twice.

A checkpoint folder holds two kinds of files:

- ``labels/round-RRRR.*``, one batch of comparisons per round: the segments the batch
  compares (``.parquet``, with their frames in ``.frames.npz`` when a person watched them)
  and ``.json`` with the pairs, written *before* the teacher is asked, then rewritten with
  the answers as soon as they come back, before anything is trained on them.
- ``state/round-RRRR/``, everything else after a round's policy training: the SB3 learner
  (``policy.zip``, and ``replay_buffer.pkl`` for off-policy learners), the reward ensemble
  (:func:`rewardlearn.rewards.save_reward_model`), the reward normaliser, and
  ``progress.json`` at the top, which names the latest complete round, the random state
  and the history so far.

Every file is written to a temporary name and renamed into place, so a crash leaves the old
checkpoint or the new one. A resumed run loads the latest round state, reuses every answered
batch, and asks again only a batch whose answers never arrived, with the same key and pairs.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np

from rewardlearn.data.io import atomic_write_text
from rewardlearn.feedback.choices import Comparison
from rewardlearn.feedback.weak_comparisons import WeakComparison
from rewardlearn.rewards.segments import Segments, load_segments, save_segments

PROGRESS = "progress.json"
FORMAT_VERSION = 1


def batch_key(round_index: int) -> str:
    """The name of round ``round_index``'s batch, given to the teacher as ``key``."""
    return f"round-{round_index:04d}"


def _replace_file(write, target: Path) -> None:
    """``write(temporary_path)``, then rename it over ``target``."""
    temporary = target.with_name(f".{target.name}.tmp")
    write(temporary)
    os.replace(temporary, target)


def _save_frames(path: Path, frames: np.ndarray) -> None:
    with open(path, "wb") as handle:
        np.savez_compressed(handle, frames=frames)


def _fingerprint(settings: dict) -> dict:
    return {name: repr(value) for name, value in sorted(settings.items())}


class PreferenceCheckpoint:
    """The checkpoint folder of one run.

    Args:
        folder: Where the checkpoint lives (created if needed).
        settings: The run's settings; a folder holding a run with other settings is refused.

    Raises:
        ValueError: If ``folder`` holds a checkpoint of a run with other settings, or of an
            unknown format.
    """

    def __init__(self, folder, settings: dict) -> None:
        if not isinstance(folder, (str, os.PathLike)):
            raise TypeError(f"checkpoint_dir: expected a path, got {type(folder).__name__}")
        self.folder = Path(folder)
        if self.folder.exists() and not self.folder.is_dir():
            raise ValueError(f"checkpoint_dir: {self.folder} exists and is not a folder")
        (self.folder / "labels").mkdir(parents=True, exist_ok=True)
        (self.folder / "state").mkdir(exist_ok=True)
        self.fingerprint = _fingerprint(settings)
        progress = self.progress()
        saved = self._read_json(self.folder / "labels" / "settings.json")
        if saved is None:
            atomic_write_text(
                self.folder / "labels" / "settings.json", json.dumps(self.fingerprint)
            )
        elif saved != self.fingerprint:
            differ = sorted(
                k for k in {*saved, *self.fingerprint} if saved.get(k) != self.fingerprint.get(k)
            )
            raise ValueError(
                f"checkpoint_dir: {self.folder} holds a run with other settings "
                f"({', '.join(differ)}); use another folder or the same settings"
            )
        if progress is not None and progress.get("format") != FORMAT_VERSION:
            raise ValueError(
                f"checkpoint_dir: unknown checkpoint format {progress.get('format')!r}"
            )

    @staticmethod
    def _read_json(path: Path):
        if not path.exists():
            return None
        try:
            return json.loads(path.read_text(encoding="utf-8"))
        except json.JSONDecodeError as error:
            raise ValueError(f"checkpoint_dir: {path} is not valid JSON ({error})") from None

    def progress(self) -> dict | None:
        """What ``progress.json`` says (None before the first round ends)."""
        return self._read_json(self.folder / PROGRESS)

    # batches of comparisons --------------------------------------------------------------

    def _batch_path(self, round_index: int, suffix: str) -> Path:
        return self.folder / "labels" / f"{batch_key(round_index)}{suffix}"

    def save_pending(self, round_index: int, segments: Segments, pairs: np.ndarray) -> None:
        """Keep the segments and pairs of a batch before the teacher sees them."""
        _replace_file(
            lambda p: save_segments(segments, p), self._batch_path(round_index, ".parquet")
        )
        if segments.frames is not None:
            _replace_file(
                lambda p: _save_frames(p, segments.frames),
                self._batch_path(round_index, ".frames.npz"),
            )
        self._write_batch(round_index, {"pairs": pairs.tolist()})

    def save_answers(self, round_index: int, pairs: np.ndarray, answered) -> None:
        """Keep the teacher's answers of a batch, before anything is trained on them."""
        record = {
            "pairs": pairs.tolist(),
            "chosen": answered.chosen.tolist(),
            "beta": answered.beta,
        }
        if isinstance(answered, WeakComparison):
            record.update(kind="weak", tie=answered.tie)
        else:
            record.update(kind="strict", model=answered.model)
        self._write_batch(round_index, record)

    def _write_batch(self, round_index: int, record: dict) -> None:
        atomic_write_text(self._batch_path(round_index, ".json"), json.dumps(record))

    def load_batch(self, round_index: int) -> dict | None:
        """A kept batch, or None if there is none.

        Returns:
            ``segments``, ``pairs`` ``(m, 2)``, ``answers`` (None if the teacher skipped
            every pair or was never heard from) and ``answered`` (whether it answered).
        """
        record = self._read_json(self._batch_path(round_index, ".json"))
        if record is None:
            return None
        segments = load_segments(self._batch_path(round_index, ".parquet"))
        frames_path = self._batch_path(round_index, ".frames.npz")
        if frames_path.exists():
            with np.load(frames_path) as stored:
                segments = Segments(
                    segments.obs, segments.acts, segments.next_obs, segments.dones,
                    segments.true_rewards, segments.valid, stored["frames"],
                )  # fmt: skip
        pairs = np.asarray(record["pairs"], dtype=int).reshape(-1, 2)
        batch = {"segments": segments, "pairs": pairs, "answers": None, "answered": False}
        if "chosen" not in record:
            return batch
        batch["answered"] = True
        if record["kind"] == "skipped":
            return batch
        options = segments.true_returns()[pairs][..., None]
        if record["kind"] == "weak":
            batch["answers"] = WeakComparison(
                options, record["chosen"], beta=record["beta"], tie=record["tie"]
            )
        else:
            batch["answers"] = Comparison(
                options, record["chosen"], beta=record["beta"], model=record["model"]
            )
        return batch

    # round states ------------------------------------------------------------------------

    def save_round(self, round_index: int, *, policy, reward, wrapper, rng, results: dict) -> None:
        """Keep everything after round ``round_index``'s policy training, then drop older states."""
        from rewardlearn.rewards.serialization import save_reward_model

        name = batch_key(round_index)
        final = self.folder / "state" / name
        building = self.folder / "state" / f".{name}.tmp"
        shutil.rmtree(building, ignore_errors=True)
        building.mkdir()
        policy.save(building / "policy.zip")
        if hasattr(policy, "replay_buffer") and policy.replay_buffer is not None:
            policy.save_replay_buffer(building / "replay_buffer.pkl")
        save_reward_model(reward, building / "reward")
        (building / "normalizer.json").write_text(json.dumps(wrapper.normalizer_state()))
        shutil.rmtree(final, ignore_errors=True)
        os.replace(building, final)
        progress = {
            "format": FORMAT_VERSION,
            "rounds_done": round_index + 1,
            "state": f"state/{name}",
            "rng": rng.bit_generator.state,
            **{
                key: value if isinstance(value, dict) else np.asarray(value).tolist()
                for key, value in results.items()
            },
        }
        atomic_write_text(self.folder / PROGRESS, json.dumps(progress))
        for old in (self.folder / "state").iterdir():
            if old.name != name:
                shutil.rmtree(old, ignore_errors=True)

    def load_round(self, progress: dict, learner_class, wrapper, rng):
        """The learner and reward of ``progress``'s round; restores the normaliser and ``rng``."""
        from rewardlearn.rewards.serialization import load_reward_model

        state = self.folder / progress["state"]
        reward = load_reward_model(state / "reward")
        wrapper.reward_model = reward
        wrapper.load_normalizer_state(json.loads((state / "normalizer.json").read_text()))
        policy = learner_class.load(state / "policy.zip", env=wrapper, device="cpu")
        if (state / "replay_buffer.pkl").exists():
            policy.load_replay_buffer(state / "replay_buffer.pkl")
        rng.bit_generator.state = progress["rng"]
        return policy, reward

"""A person who compares the segments of deep RL from human preferences, answers stored.

:class:`SegmentTeacher` is a teacher for :class:`rewardlearn.algorithms.PreferenceRL`
(Christiano et al. 2017): it asks for rendered segments (``renders = True``), and its
:meth:`SegmentTeacher.compare_segments` poses each batch of pairs and blocks until every pair
is answered. Each answer is committed to the SQLite store
(:mod:`rewardlearn.humans.segment_batches`) before :meth:`SegmentTeacher.answer` returns, so
nothing a person answered is lost if the process dies; a run that resumes asks the same batch
under the same key and gets the stored answers back, and the person is asked only the rest.

It serves no page: a front end shows what :meth:`SegmentTeacher.state` says and hands the
person's answers to :meth:`SegmentTeacher.answer` (as :class:`rewardlearn.web.PersonTeacher`
does in the browser); a test can answer the same way without one.
"""

from __future__ import annotations

import os
import threading
from dataclasses import dataclass, field

import numpy as np

from rewardlearn.feedback.choices import Comparison
from rewardlearn.feedback.weak_comparisons import WeakComparison
from rewardlearn.humans.kinds.base import InvalidAnswerError, check_fields, is_integer
from rewardlearn.humans.segment_batches import KIND, SegmentBatches
from rewardlearn.humans.segment_frames import segment_display
from rewardlearn.humans.store import (
    AlreadyAnsweredError,
    OutOfOrderAnswerError,
    SessionStore,
    UnknownQueryError,
)
from rewardlearn.humans.store_postgres import open_store

__all__ = ["SegmentTeacher", "TeacherClosedError", "UnknownPairError", "check_settings"]


class UnknownPairError(UnknownQueryError):
    """No batch of this key is being asked, or it has no pair of this id (the message says)."""

    def __str__(self) -> str:
        return str(self.args[0])


class TeacherClosedError(RuntimeError):
    """The teacher was closed while a batch was waiting for answers (those given are kept)."""


@dataclass
class _Batch:
    """The batch on the page: its pairs, the segments' frames and the answers so far."""

    key: str
    token: str
    pairs: list
    frames: np.ndarray  # (n, T, H, W, 3)
    valid: np.ndarray  # (n, T)
    choices: list
    shown: dict = field(default_factory=dict)  # segment index -> its display


class SegmentTeacher:
    """Segment comparisons answered by a person through a front end, stored durably.

    Args:
        store: The SQLite file of the answers (created if missing), or a
            :class:`rewardlearn.humans.SessionStore`.
        ties: Offer "about the same"; the answers are then a
            :class:`rewardlearn.feedback.WeakComparison` (choice 2 for a tie).
        tie: Davidson's tie propensity nu of those answers.
        max_frames: Most frames sent of one segment (more are subsampled evenly).
        fps: Frames per second of the page's animation.

    Attributes:
        renders: True: :class:`~rewardlearn.algorithms.PreferenceRL` collects segments with
            rendered frames for this teacher.
        store: The session store.

    Raises:
        TypeError, ValueError: For a bad setting, naming it (nothing is left open).
    """

    renders = True

    def __init__(
        self,
        store: str | os.PathLike | SessionStore,
        *,
        ties: bool = False,
        tie: float = 1.0,
        max_frames: int = 50,
        fps: float = 10.0,
    ) -> None:
        check_settings(store, ties=ties, tie=tie, max_frames=max_frames, fps=fps)
        self.ties, self.tie = ties, float(tie)
        self.max_frames, self.fps = int(max_frames), float(fps)
        self._owns_store = not isinstance(store, SessionStore)
        self.store = open_store(store) if self._owns_store else store
        self._batches = SegmentBatches(self.store)
        self._changed = threading.Condition()
        self._batch: _Batch | None = None
        self._closed = False

    # -- PreferenceRL's side ----------------------------------------------------------------

    def compare_segments(self, segments, pairs, *, key: str):
        """Ask the person which segment of each pair is better; blocks until all are answered.

        Args:
            segments: :class:`rewardlearn.rewards.Segments` of n segments with ``frames``
                ``(n, T, H, W, 3)`` (``collect_segments(..., render=True)``).
            pairs: ``(m, 2)`` integer indices into ``segments``; each row two different
                segments, shown left and right.
            key: The batch's name ("round-0003"); a batch asked again under the same key
                returns the answers stored for it and asks only the rest.

        Returns:
            A :class:`rewardlearn.feedback.Comparison` of the m answers (chosen 0: the left,
            first segment is better; 1: the right), or a
            :class:`rewardlearn.feedback.WeakComparison` (2: about the same) when ties are
            offered or stored. Its options ``(m, 2, 1)`` are zeros: the caller supplies
            the features.

        Raises:
            ValueError, TypeError: Naming ``segments``, ``pairs`` or ``key``.
            TeacherClosedError: If the teacher is closed before every pair is answered.
        """
        frames, valid = self._check_segments(segments)
        pairs = self._check_pairs(pairs, len(frames))
        if not isinstance(key, str) or not key.strip():
            raise ValueError(f"key: expected a non-empty batch name, got {key!r}")
        with self._changed:
            if self._closed:
                raise TeacherClosedError("the teacher is closed: open a new one on the store")
            if self._batch is not None:
                raise RuntimeError(
                    f"key: batch {self._batch.key!r} is still being asked; ask one at a time"
                )
            token, choices = self._batches.open(key, pairs, ties=self.ties)
            if len(choices) < len(pairs):
                batch = _Batch(key, token, pairs.tolist(), frames, valid, choices)
                self._batch = batch
                self._changed.notify_all()
                try:
                    while len(batch.choices) < len(pairs) and not self._closed:
                        self._changed.wait(timeout=1.0)
                finally:
                    self._batch = None
                    self._changed.notify_all()
                if len(batch.choices) < len(pairs):
                    raise TeacherClosedError(
                        f"the teacher was closed with {len(batch.choices)} of {len(pairs)} "
                        f"pairs of batch {key!r} answered; they are stored, and the rest "
                        "are asked when the batch is asked again"
                    )
                choices = batch.choices
        return self._feedback(np.asarray(choices, dtype=int))

    @staticmethod
    def _check_segments(segments) -> tuple[np.ndarray, np.ndarray]:
        if not all(hasattr(segments, name) for name in ("frames", "valid", "obs")):
            raise TypeError(
                f"segments: expected rewardlearn.rewards.Segments, got {type(segments).__name__}"
            )
        if segments.frames is None:
            raise ValueError(
                "segments: these segments have no frames to show; collect them with "
                "collect_segments(env, policy, n, T, render=True) from an env made with "
                'render_mode="rgb_array"'
            )
        frames, valid = np.asarray(segments.frames), np.asarray(segments.valid, dtype=bool)
        if frames.dtype != np.uint8 or frames.ndim != 5 or frames.shape[-1] < 3:
            raise ValueError(
                f"segments: expected frames of uint8 images (n, T, H, W, 3), got "
                f"{frames.dtype} of shape {frames.shape}"
            )
        return frames, valid

    @staticmethod
    def _check_pairs(pairs, n: int) -> np.ndarray:
        array = np.asarray(pairs)
        if array.ndim != 2 or array.shape[1] != 2 or array.shape[0] < 1:
            raise ValueError(f"pairs: expected an integer array of shape (m, 2), m >= 1, got "
                             f"shape {array.shape}")  # fmt: skip
        if not np.issubdtype(array.dtype, np.integer):
            raise TypeError(f"pairs: expected integer indices, got dtype {array.dtype}")
        if array.min() < 0 or array.max() >= n:
            raise ValueError(
                f"pairs: expected indices of the {n} segments in [0, {n}), got "
                f"{int(array.min())} to {int(array.max())}"
            )
        same = np.flatnonzero(array[:, 0] == array[:, 1])
        if same.size:
            raise ValueError(f"pairs: row {int(same[0])} compares segment "
                             f"{int(array[same[0], 0])} with itself")  # fmt: skip
        return array.astype(int)

    def _feedback(self, chosen: np.ndarray):
        options = np.zeros((len(chosen), 2, 1))
        if self.ties or (chosen == 2).any():
            return WeakComparison(options, chosen, tie=self.tie)
        return Comparison(options, chosen)

    # -- the page's side --------------------------------------------------------------------

    def state(self) -> dict:
        """What the page shows: the batch's progress and its next pair, or that none waits.

        Returns:
            A dict: ``waiting`` (bool), ``key`` (str or None), ``answered`` and ``total``
            (counts), ``ties`` (bool), ``fps`` (float) and ``query``: None, or
            ``{"id", "key", "kind": "segment_comparison", "ties", "options", "texts"}``
            with the left and right options, each ``{"frames": [PNG data URL, ...],
            "steps": valid steps, "ended": bool}``.
        """
        with self._changed:
            batch = self._batch
            if batch is None or len(batch.choices) == len(batch.pairs):
                return {"waiting": True, "key": None, "answered": 0, "total": 0,
                        "ties": self.ties, "fps": self.fps, "query": None}  # fmt: skip
            k = len(batch.choices)
            options = [self._shown(batch, index) for index in batch.pairs[k]]
            query = {
                "id": k, "key": batch.key, "kind": KIND, "ties": self.ties, "options": options,
                "texts": [_words(side, option) for side, option in zip(
                    ("left", "right"), options, strict=True)],
            }  # fmt: skip
            return {"waiting": False, "key": batch.key, "answered": k, "total": len(batch.pairs),
                    "ties": self.ties, "fps": self.fps, "query": query}  # fmt: skip

    def _shown(self, batch: _Batch, index: int) -> dict:
        if index not in batch.shown:
            batch.shown[index] = segment_display(
                batch.frames[index], batch.valid[index], self.max_frames
            )
        return batch.shown[index]

    def answer(self, key, query_id, answer) -> dict:
        """Store the person's answer to pair ``query_id`` of batch ``key``; the new :meth:`state`.

        The answer is committed to the store before this returns.

        Args:
            key: The batch on the page.
            query_id: The pair's position in the batch (the pending one).
            answer: ``{"choice": 0}`` (left better), ``{"choice": 1}`` (right better) or,
                with ties, ``{"choice": "equal"}``.

        Raises:
            UnknownPairError: For a batch that is not being asked, or a pair it lacks.
            AlreadyAnsweredError, OutOfOrderAnswerError: For a pair that is not the pending
                one (nothing changes).
            InvalidAnswerError: For an answer that is not one of the above.
            StoreError: When the store cannot take it (nothing was stored).
        """
        with self._changed:
            batch = None if self._closed else self._batch
            if batch is None or batch.key != key:
                if isinstance(key, str) and self._batches.token(key) is not None:
                    raise AlreadyAnsweredError(f"key: batch {key!r} is not being asked now")
                raise UnknownPairError(f"key: no batch {key!r} is being asked")
            if isinstance(query_id, bool) or not is_integer(query_id):
                raise InvalidAnswerError(f"query_id: expected an integer, got {query_id!r}")
            if not 0 <= query_id < len(batch.pairs):
                raise UnknownPairError(
                    f"query_id: batch {key!r} has no pair {query_id} (it has {len(batch.pairs)})"
                )
            answered = len(batch.choices)
            if query_id < answered:
                raise AlreadyAnsweredError(f"pair {query_id} of batch {key!r} is answered already")
            if query_id > answered:
                raise OutOfOrderAnswerError(query_id, answered)
            choice = self._choice(answer)
            self._batches.answer(batch.token, int(query_id), choice)  # committed here
            batch.choices.append(choice)
            self._changed.notify_all()
        return self.state()

    def _choice(self, answer) -> int:
        check_fields(answer, {"choice"})
        choice = answer["choice"]
        if choice == "equal" and isinstance(choice, str):
            if not self.ties:
                raise InvalidAnswerError(
                    'answer.choice: "equal" is not offered (the teacher takes no ties); '
                    "expected 0 (left) or 1 (right)"
                )
            return 2
        if not (is_integer(choice) and choice in (0, 1)):
            expected = '0 (left), 1 (right) or "equal"' if self.ties else "0 (left) or 1 (right)"
            raise InvalidAnswerError(f"answer.choice: expected {expected}, got {choice!r}")
        return int(choice)

    # -- life -------------------------------------------------------------------------------

    def close(self) -> None:
        """Close the store; a waiting :meth:`compare_segments` raises (answers are kept)."""
        with self._changed:
            if self._closed:
                return
            self._closed = True
            self._changed.notify_all()
        if self._owns_store:
            self.store.close()

    def __enter__(self) -> SegmentTeacher:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"{type(self).__name__}({str(self.store.path)!r}, ties={self.ties})"


def check_settings(store, *, ties, tie, max_frames, fps) -> None:
    """Refuse a :class:`SegmentTeacher` setting that does not fit, by name.

    Args:
        store: A path or a :class:`rewardlearn.humans.SessionStore`.
        ties: True or False.
        tie: A number > 0.
        max_frames: An integer >= 2.
        fps: A number > 0.

    Raises:
        TypeError, ValueError: Naming the first setting at fault.
    """
    if not isinstance(store, (str, os.PathLike, SessionStore)):
        raise TypeError(
            f"store: expected a path to an SQLite file or a SessionStore, got "
            f"{type(store).__name__}"
        )
    if not isinstance(ties, bool):
        raise TypeError(f"ties: expected True or False, got {ties!r}")
    if not is_integer(max_frames) or max_frames < 2:
        raise ValueError(f"max_frames: expected an integer >= 2, got {max_frames!r}")
    for name, value in (("tie", tie), ("fps", fps)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
            raise ValueError(f"{name}: expected a number > 0, got {value!r}")


def _words(side: str, option: dict) -> str:
    steps = option["steps"]
    ended = ", then the episode ended" if option["ended"] else ""
    return f"{side}: {steps} step{'s' if steps != 1 else ''}{ended}"

"""Feedback types register where they are defined; saving, loading and pooling go through it."""

import json
from dataclasses import dataclass

import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn.feedback import (
    Choice,
    Feedback,
    Field,
    feedback_types,
    load_feedback,
    save_feedback,
)
from rewardlearn.inference import pool_feedback


def test_every_built_in_type_is_registered_with_a_record():
    types = feedback_types()
    for name in rl.feedback.__all__:
        cls = getattr(rl.feedback, name)
        if isinstance(cls, type) and issubclass(cls, Feedback) and cls is not Feedback:
            assert types[name] is cls
            assert cls.record_fields, name


def test_a_second_type_of_a_registered_name_is_refused():
    with pytest.raises(TypeError, match=r"^Choice: a feedback type of this name is already"):
        type("Choice", (Feedback,), {})
    assert feedback_types()["Choice"] is Choice


@dataclass(frozen=True, eq=False)
class ScaledChoice(Choice):
    """A type defined outside the package: its fields decide its record and its pooling."""

    scale: float = 1.0
    record_fields = (*Choice.record_fields, Field("scale", optional=True))
    pool_fields = ("beta", "scale")

    def _utilities(self, W):
        utilities, single = super()._utilities(W)
        return self.scale * utilities, single


def test_a_new_type_saves_loads_and_pools_by_its_own_fields(tmp_path):
    options = np.random.default_rng(1).normal(size=(2, 3, 2))
    items = [ScaledChoice(options, [0, 1], scale=2.0), ScaledChoice(options, [2, 2], scale=3.0)]
    items.append(ScaledChoice(options, [1, 1], scale=2.0))
    path = tmp_path / "scaled.jsonl"
    save_feedback(path, items)
    assert json.loads(path.read_text().splitlines()[1])["scale"] == 2.0
    loaded = load_feedback(path)
    assert [item.scale for item in loaded] == [2.0, 3.0, 2.0]
    pooled = pool_feedback(loaded)
    assert sorted(item.scale for item in pooled) == [2.0, 3.0]
    W = np.random.default_rng(2).normal(size=(3, 2))
    total = sum(item.log_likelihood(W) for item in items)
    np.testing.assert_allclose(sum(item.log_likelihood(W) for item in pooled), total)

"""Saving and loading reward models without pickling classes.

A model is saved as a folder holding ``config.json`` (the class name, the constructor's
settings and a format version) and ``state_dict.pt`` (the torch state dict, loaded with
``weights_only=True``), so loading needs only the classes named in the JSON, never pickled
Python objects.
"""

from __future__ import annotations

import json
from pathlib import Path

import torch

from rewardlearn.rewards.ensemble import RewardEnsemble
from rewardlearn.rewards.networks import RewardModel, RewardNet, ShapedRewardNet

__all__ = ["FORMAT_VERSION", "load_reward_model", "model_from_config", "save_reward_model"]

FORMAT_VERSION = 1
_CLASSES = {"RewardNet": RewardNet, "ShapedRewardNet": ShapedRewardNet}


def _config(model: RewardModel) -> dict:
    return {"class": type(model).__name__, "config": model.config}


def model_from_config(description: dict) -> RewardModel:
    """A fresh (untrained) model from ``{"class": name, "config": settings}``."""
    if not isinstance(description, dict) or "class" not in description:
        raise ValueError(
            f"description: expected {{'class': ..., 'config': ...}}, got {description!r}"
        )
    name, config = description["class"], description.get("config", {})
    if name == "RewardEnsemble":
        return RewardEnsemble([model_from_config(member) for member in config["members"]])
    if name not in _CLASSES:
        raise ValueError(f"description: unknown reward model class {name!r}")
    config = dict(config)
    return _CLASSES[name](config.pop("observation_space"), config.pop("action_space"), **config)


def save_reward_model(model: RewardModel, path) -> Path:
    """Write ``model`` to the folder ``path`` (created if needed); returns the folder."""
    if not isinstance(model, RewardModel):
        raise TypeError(f"model: expected a reward model, got {type(model).__name__}")
    if not isinstance(path, (str, Path)):
        raise TypeError(f"path: expected a str or Path, got {type(path).__name__}")
    folder = Path(path)
    folder.mkdir(parents=True, exist_ok=True)
    description = {"format_version": FORMAT_VERSION, **_config(model)}
    (folder / "config.json").write_text(json.dumps(description, indent=2))
    torch.save(model.state_dict(), folder / "state_dict.pt")
    return folder


def load_reward_model(path) -> RewardModel:
    """The model :func:`save_reward_model` wrote to the folder ``path``."""
    if not isinstance(path, (str, Path)):
        raise TypeError(f"path: expected a str or Path, got {type(path).__name__}")
    folder = Path(path)
    if not (folder / "config.json").is_file():
        raise ValueError(f"path: {folder} holds no config.json of a saved reward model")
    description = json.loads((folder / "config.json").read_text())
    version = description.get("format_version")
    if version != FORMAT_VERSION:
        raise ValueError(f"path: format version {version!r}, expected {FORMAT_VERSION}")
    model = model_from_config(description)
    state = torch.load(folder / "state_dict.pt", weights_only=True)
    model.load_state_dict(state)
    model.eval()
    return model

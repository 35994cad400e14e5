"""Encoding gymnasium spaces as flat network inputs, and running input normalisation.

A ``Box`` input is flattened to ``prod(shape)`` floats and standardised by a running mean
and standard deviation (updated only while the module is in training mode); a ``Discrete``
input is one-hot encoded to ``n`` floats and left unnormalised.
"""

from __future__ import annotations

import numpy as np
import torch
from gymnasium import spaces
from torch import nn

__all__ = ["RunningNormalizer", "SpaceEncoder", "space_from_config", "space_to_config"]


def space_to_config(space) -> dict:
    """A JSON-able description of a ``Box`` or ``Discrete`` space.

    Raises:
        ValueError: For any other space, naming it.
    """
    if isinstance(space, spaces.Discrete):
        return {"type": "Discrete", "n": int(space.n), "start": int(space.start)}
    if isinstance(space, spaces.Box):
        return {
            "type": "Box",
            "shape": list(space.shape),
            "low": np.asarray(space.low, dtype=float).ravel().tolist(),
            "high": np.asarray(space.high, dtype=float).ravel().tolist(),
        }
    raise ValueError(
        f"space: expected a gymnasium Box or Discrete space, got {type(space).__name__} ({space!r})"
    )


def space_from_config(config: dict):
    """The space :func:`space_to_config` described."""
    if not isinstance(config, dict) or config.get("type") not in ("Box", "Discrete"):
        raise ValueError(f"config: expected a Box or Discrete space description, got {config!r}")
    if config["type"] == "Discrete":
        return spaces.Discrete(config["n"], start=config.get("start", 0))
    shape = tuple(config["shape"])
    low = np.asarray(config["low"], dtype=np.float32).reshape(shape)
    high = np.asarray(config["high"], dtype=np.float32).reshape(shape)
    return spaces.Box(low=low, high=high, shape=shape, dtype=np.float32)


class RunningNormalizer(nn.Module):
    """Standardises inputs by a running mean and variance (Chan et al. 1979 update).

    The statistics are buffers (saved with the state dict) and change only in
    ``forward`` while ``self.training`` is true.

    Args:
        size: Input width.
        epsilon: Added to the variance before the square root.
        clip: Standardised values are clipped to ``[-clip, clip]``.
    """

    def __init__(self, size: int, *, epsilon: float = 1e-8, clip: float = 10.0) -> None:
        if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or size < 1:
            raise ValueError(f"size: expected a positive integer, got {size!r}")
        for name, value in (("epsilon", epsilon), ("clip", clip)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or value <= 0:
                raise ValueError(f"{name}: expected a positive number, got {value!r}")
        super().__init__()
        self.epsilon = epsilon
        self.clip = clip
        self.register_buffer("mean", torch.zeros(size))
        self.register_buffer("var", torch.ones(size))
        self.register_buffer("count", torch.zeros(()))

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        """Fold a ``(batch, size)`` batch into the running statistics."""
        if len(x) == 0:
            return
        batch_mean = x.mean(0)
        batch_var = x.var(0, unbiased=False)
        n = torch.tensor(float(len(x)))
        total = self.count + n
        delta = batch_mean - self.mean
        new_mean = self.mean + delta * n / total
        m2 = self.var * self.count + batch_var * n + delta.square() * self.count * n / total
        self.mean.copy_(new_mean)
        self.var.copy_(m2 / total)
        self.count.copy_(total)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """``(x - mean) / sqrt(var + epsilon)``, clipped; ``x`` is ``(batch, size)``."""
        if self.training:
            self.update(x)
        if self.count == 0:
            return x
        scaled = (x - self.mean) / torch.sqrt(self.var + self.epsilon)
        return scaled.clamp(-self.clip, self.clip)


class SpaceEncoder(nn.Module):
    """Turns a batch of a space's elements into ``(batch, size)`` floats.

    Args:
        space: A gymnasium ``Box`` or ``Discrete`` space.
        name: What the input is called in error messages (``"obs"``, ``"acts"``).
        normalize: Standardise ``Box`` inputs by running statistics.

    Raises:
        ValueError: For a space other than ``Box`` or ``Discrete``, naming it.
    """

    def __init__(self, space, name: str, *, normalize: bool = True) -> None:
        super().__init__()
        self.config = space_to_config(space)
        self.name = name
        self.discrete = self.config["type"] == "Discrete"
        if self.discrete:
            self.n = self.config["n"]
            self.start = self.config["start"]
            self.size = self.n
            self.shape: tuple[int, ...] = ()
        else:
            self.shape = tuple(self.config["shape"])
            self.size = int(np.prod(self.shape)) if self.shape else 1
        self.normalizer = RunningNormalizer(self.size) if normalize and not self.discrete else None

    def check(self, x: torch.Tensor, name: str | None = None) -> torch.Tensor:
        """``x`` as a ``(batch, size)`` float tensor, raising ValueError on the wrong size."""
        name = name or self.name
        if self.discrete:
            flat = x.reshape(-1) if x.ndim == 2 and x.shape[1] == 1 else x
            if flat.ndim != 1:
                raise ValueError(
                    f"{name}: expected a batch of integer actions or states of shape (batch,), "
                    f"got shape {tuple(x.shape)}"
                )
            index = flat.long() - self.start
            if len(index) and (index.min() < 0 or index.max() >= self.n):
                raise ValueError(
                    f"{name}: expected integers in [{self.start}, {self.start + self.n}), got "
                    f"values from {int(flat.min())} to {int(flat.max())}"
                )
            return nn.functional.one_hot(index, self.n).float()
        if x.ndim == 0 or int(np.prod(x.shape[1:])) != self.size:
            raise ValueError(
                f"{name}: expected inputs of size {self.size} (shape (batch, "
                f"{', '.join(map(str, self.shape))})), got shape {tuple(x.shape)}"
            )
        return x.reshape(len(x), self.size).float()

    def forward(self, x: torch.Tensor, name: str | None = None, *, update: bool = True):
        """The encoded, normalised ``(batch, size)`` inputs."""
        encoded = self.check(x, name)
        if self.normalizer is None:
            return encoded
        if update:
            return self.normalizer(encoded)
        was_training = self.normalizer.training
        self.normalizer.eval()
        try:
            return self.normalizer(encoded)
        finally:
            self.normalizer.train(was_training)

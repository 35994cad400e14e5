"""Behavioural cloning with a neural policy, for gymnasium environments.

Supervised learning of the demonstrated action from the observation (Pomerleau 1989;
Bain & Sammut 1995): cross-entropy on the logits for ``Discrete`` action spaces, squared
error on the mean action for ``Box`` ones (the maximum-likelihood fit of a Gaussian policy
with fixed variance). Needs PyTorch (the ``deep`` extra).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rewardlearn._validation import (
    as_float_array,
    as_rng,
    check_nonnegative,
    check_positive_int,
    check_positive_ints,
)
from rewardlearn.algorithms._base import EstimatorMixin, check_positive
from rewardlearn.algorithms.deep_maxent import _torch, mlp
from rewardlearn.data.trajectory import Trajectory, trajectory_list

__all__ = ["NeuralBehavioralCloning"]


def _space_kind(action_space) -> tuple[str, int]:
    """``("discrete", n)`` or ``("continuous", dim)`` for a gymnasium action space."""
    n = getattr(action_space, "n", None)
    if n is not None:
        if not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"action_space: expected a positive number of actions, got {n!r}")
        return "discrete", int(n)
    shape = getattr(action_space, "shape", None)
    if shape is None or len(shape) != 1:
        raise ValueError(
            f"action_space: expected Discrete or a 1-D Box, got {type(action_space).__name__}"
        )
    return "continuous", int(shape[0])


class NeuralBehavioralCloning(EstimatorMixin):
    """An MLP policy fitted to demonstrated (observation, action) pairs.

    Args:
        hidden: Hidden layer widths.
        lr: Adam learning rate.
        epochs: Passes over the data.
        batch_size: Minibatch size.
        weight_decay: L2 penalty on the weights.
        random_state: Seed of the initial weights and the minibatch order.

    Attributes:
        network_: The trained ``torch.nn.Module``.
        kind_: ``"discrete"`` or ``"continuous"``.
        observation_mean_, observation_scale_: The input standardisation.
        losses_: ``(epochs,)`` mean training loss per epoch.
    """

    def __init__(
        self,
        *,
        hidden: Sequence[int] = (64, 64),
        lr: float = 3e-3,
        epochs: int = 40,
        batch_size: int = 64,
        weight_decay: float = 0.0,
        random_state=None,
    ) -> None:
        self.hidden = hidden
        self.lr = lr
        self.epochs = epochs
        self.batch_size = batch_size
        self.weight_decay = weight_decay
        self.random_state = random_state

    def fit(self, env, demonstrations: Sequence[Trajectory]) -> NeuralBehavioralCloning:
        """Fit the policy network; ``env`` (or anything with ``action_space``) sets its head."""
        lr = check_positive(self.lr, "lr")
        epochs = check_positive_int(self.epochs, "epochs")
        batch_size = check_positive_int(self.batch_size, "batch_size")
        hidden = check_positive_ints(self.hidden, "hidden")
        weight_decay = check_nonnegative(self.weight_decay, "weight_decay")
        rng = as_rng(self.random_state, "random_state")
        if not hasattr(env, "action_space"):
            raise TypeError(f"env: expected an environment with an action_space, got {env!r}")
        demonstrations = trajectory_list(demonstrations, "demonstrations")
        torch = _torch()
        self.kind_, width = _space_kind(env.action_space)
        observations = np.concatenate([d.states for d in demonstrations]).astype(np.float64)
        actions = np.concatenate([d.actions for d in demonstrations])
        if self.kind_ == "discrete" and not np.issubdtype(actions.dtype, np.integer):
            raise ValueError(
                f"demonstrations: a Discrete action space needs integer actions, got dtype "
                f"{actions.dtype}"
            )
        if self.kind_ == "continuous" and actions.size != len(actions) * width:
            raise ValueError(
                f"demonstrations: expected {width} numbers per action for the Box action "
                f"space, got actions of shape {actions.shape[1:]}"
            )
        if observations.ndim != 2:
            raise ValueError(
                "demonstrations: expected flat observation vectors, got shape "
                f"{observations.shape[1:]}"
            )
        if self.kind_ == "discrete" and (actions.min() < 0 or actions.max() >= width):
            raise ValueError(f"demonstrations: discrete actions must lie in [0, {width})")
        # inputs are standardised with the demonstrations' statistics
        self.observation_mean_ = observations.mean(axis=0)
        self.observation_scale_ = np.where(
            observations.std(axis=0) > 0, observations.std(axis=0), 1.0
        )
        observations = (observations - self.observation_mean_) / self.observation_scale_
        self.network_ = mlp(observations.shape[1], hidden, width, seed=int(rng.integers(2**31)))
        optimiser = torch.optim.Adam(self.network_.parameters(), lr=lr, weight_decay=weight_decay)
        x = torch.as_tensor(observations)
        if self.kind_ == "discrete":
            y = torch.as_tensor(actions.astype(np.int64))
            criterion = torch.nn.CrossEntropyLoss()
        else:
            y = torch.as_tensor(actions.astype(np.float64).reshape(len(actions), width))
            criterion = torch.nn.MSELoss()
        losses = []
        for _ in range(epochs):
            order = torch.as_tensor(rng.permutation(len(x)))
            total = 0.0
            for batch in order.split(batch_size):
                optimiser.zero_grad()
                loss = criterion(self.network_(x[batch]), y[batch])
                loss.backward()
                optimiser.step()
                total += loss.item() * len(batch)
            losses.append(total / len(x))
        self.losses_ = np.array(losses)
        return self

    def _outputs(self, observations) -> np.ndarray:
        if not hasattr(self, "network_"):
            raise ValueError(f"{type(self).__name__}: not fitted yet; call fit first")
        raw = np.atleast_2d(as_float_array(observations, "observations", ndim=(1, 2)))
        if raw.shape[1] != len(self.observation_mean_):
            raise ValueError(
                f"observations: expected {len(self.observation_mean_)} numbers per observation, "
                f"got shape {raw.shape}"
            )
        torch = _torch()
        with torch.no_grad():
            batch = torch.as_tensor((raw - self.observation_mean_) / self.observation_scale_)
            return self.network_(batch).numpy()

    def predict_proba(self, observations) -> np.ndarray:
        """Action probabilities ``(n, A)`` (discrete action spaces)."""
        if getattr(self, "kind_", "discrete") != "discrete":
            raise ValueError("predict_proba: the action space is continuous")
        logits = self._outputs(observations)
        logits -= logits.max(axis=1, keepdims=True)
        probabilities = np.exp(logits)
        return probabilities / probabilities.sum(axis=1, keepdims=True)

    def predict(self, observations) -> np.ndarray:
        """Most likely action (discrete) or mean action (continuous) for each observation."""
        outputs = self._outputs(observations)
        return outputs.argmax(axis=1) if self.kind_ == "discrete" else outputs

    def act(self, observation):
        """One action for one observation, in the form ``env.step`` takes."""
        action = self.predict(observation)[0]
        return int(action) if self.kind_ == "discrete" else action

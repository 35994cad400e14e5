"""Deep maximum entropy IRL (Wulfmeier, Ondruska & Posner 2015).

The reward is a neural network of the state features, ``R(s) = f_theta(phi(s))``. The
MaxEnt log-likelihood is the same as for linear rewards, and so is its exact gradient with
respect to the reward table, ``dL/dR(s)`` (demonstrated minus expected discounted
visitation, computed by :func:`rewardlearn.algorithms.maxent.reward_gradient`); back-
propagating it through the network gives ``dL/dtheta`` (Algorithm 1 of the paper). Needs
PyTorch (the ``deep`` extra); it is imported only when a model is fitted.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

from rewardlearn._validation import check_nonnegative, check_positive_int, check_positive_ints
from rewardlearn.algorithms._base import (
    EstimatorMixin,
    check_positive,
    optional_import,
)
from rewardlearn.algorithms.maxent import _adjoint_start, _check_horizon, reward_gradient
from rewardlearn.data.trajectory import Trajectory, demonstration_pairs
from rewardlearn.envs.mdp import TabularMDP, check_tabular_mdp
from rewardlearn.envs.shapes import check_value_range, resolve_horizon
from rewardlearn.planning import value_iteration

__all__ = ["DeepMaxEntIRL", "mlp"]


def _torch():
    return optional_import("torch", "this model", "pip install torch==2.13.0 ('rewardlearn[deep]')")


def mlp(n_inputs: int, hidden: Sequence[int], n_outputs: int = 1, *, seed: int | None = None):
    """A ReLU multilayer perceptron in double precision, initialised from ``seed``."""
    sizes = [
        check_positive_int(n_inputs, "n_inputs"),
        *check_positive_ints(hidden, "hidden"),
        check_positive_int(n_outputs, "n_outputs"),
    ]
    seed = check_seed(seed)
    torch = _torch()
    generator = torch.Generator().manual_seed(seed)
    layers = []
    for i, (fan_in, fan_out) in enumerate(itertools.pairwise(sizes)):
        layer = torch.nn.Linear(fan_in, fan_out, dtype=torch.float64)
        bound = 1.0 / np.sqrt(fan_in)
        with torch.no_grad():
            layer.weight.uniform_(-bound, bound, generator=generator)
            layer.bias.uniform_(-bound, bound, generator=generator)
        layers.append(layer)
        if i < len(sizes) - 2:
            layers.append(torch.nn.ReLU())
    return torch.nn.Sequential(*layers)


def check_seed(seed, name: str = "random_state") -> int:
    """None (seed 0) or a non-negative int seed for torch, which takes no Generator."""
    if seed is None:
        return 0
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"{name}: expected None or an int seed, got {type(seed).__name__}")
    if not 0 <= seed < 2**63:
        raise ValueError(f"{name}: expected a seed in [0, 2**63), got {seed}")
    return int(seed)


class DeepMaxEntIRL(EstimatorMixin):
    """MaxEnt IRL with a neural reward over state features.

    Args:
        hidden: Hidden layer widths of the reward network.
        horizon: Finite horizon; by default the MDP's (None: discounted, stationary).
        lr: Adam learning rate.
        max_iter: Gradient steps.
        weight_decay: L2 penalty on the network weights.
        random_state: Seed of the network's initial weights.

    Attributes:
        network_: The trained ``torch.nn.Module`` mapping ``(S, d)`` features to ``(S, 1)``.
        reward_: ``(S,)`` learned reward.
        soft_policy_: Soft-optimal policy of the learned reward (the model of the expert).
        policy_: Optimal (greedy) policy of the learned reward.
        log_likelihood_: ``(max_iter,)`` the log-likelihood along training.
    """

    def __init__(
        self,
        *,
        hidden: Sequence[int] = (32, 32),
        horizon: int | None = None,
        lr: float = 0.01,
        max_iter: int = 300,
        weight_decay: float = 1e-4,
        random_state=None,
    ) -> None:
        self.hidden = hidden
        self.horizon = horizon
        self.lr = lr
        self.max_iter = max_iter
        self.weight_decay = weight_decay
        self.random_state = random_state

    def fit(self, mdp: TabularMDP, demonstrations: Sequence[Trajectory]) -> DeepMaxEntIRL:
        """Train the reward network on demonstrations; returns self."""
        lr = check_positive(self.lr, "lr")
        max_iter = check_positive_int(self.max_iter, "max_iter")
        hidden = check_positive_ints(self.hidden, "hidden")
        weight_decay = check_nonnegative(self.weight_decay, "weight_decay")
        seed = check_seed(self.random_state)
        check_tabular_mdp(mdp)
        torch = _torch()
        if mdp.state_action_features:
            raise ValueError("mdp: DeepMaxEntIRL learns rewards of state features (S, d)")
        pairs = demonstration_pairs(mdp, demonstrations)
        H = resolve_horizon(mdp, self.horizon)
        _check_horizon(pairs, H)
        start = _adjoint_start(mdp, pairs, H)
        network = mlp(mdp.n_features, hidden, seed=seed)
        optimiser = torch.optim.Adam(network.parameters(), lr=lr, weight_decay=weight_decay)
        features = torch.as_tensor(mdp.features)
        history, V = [], None
        for step in range(max_iter):
            reward = network(features)[:, 0]
            _check_outputs(mdp, reward.detach().numpy(), H, step)
            value, by_reward, soft = reward_gradient(
                mdp, pairs, reward.detach().numpy(), H, start, V0=V
            )
            V = soft.V if H is None else None
            history.append(value)
            optimiser.zero_grad()
            # ascend L: d(-L)/dtheta = -sum_s dL/dR(s) dR(s)/dtheta
            (-(torch.as_tensor(by_reward.sum(axis=1)) * reward).sum()).backward()
            optimiser.step()
        with torch.no_grad():
            self.reward_ = network(features)[:, 0].numpy().copy()
        _check_outputs(mdp, self.reward_, H, max_iter)
        self.network_ = network
        self.log_likelihood_ = np.array(history)
        self.soft_policy_ = reward_gradient(mdp, pairs, self.reward_, H, start)[2].policy
        self.policy_ = value_iteration(mdp, self.reward_, horizon=H).policy
        return self


def _check_outputs(mdp: TabularMDP, reward: np.ndarray, H: int | None, step: int) -> None:
    """Refuse network outputs (NaN included) whose soft values would overflow float64.

    Before the first step the network is as initialised, so only the features can be at
    fault; after it, the optimiser's steps are.
    """
    if step == 0:
        name, advice = "mdp", "the features are too large for the network; rescale them"
    else:
        name = "lr, weight_decay"
        advice = f"training diverged within {step} steps; use a smaller lr"
    check_value_range(mdp, reward, H, beta=1.0, name=name, advice=advice)

"""Confidence-aware imitation learning, CAIL (Zhang, Cao, Sadigh & Sui, NeurIPS 2021).

Demonstrations of varying optimality, each with a confidence ``beta_i`` in ``[0, 1]``
learned together with the reward and the policy ("Confidence-aware imitation learning from
demonstrations with varying optimality", sec. 4). The inner problem is GAIL on the
confidence-weighted demonstrations: the expert term of the discriminator's logistic loss
``L_in(theta, beta)`` weighs each transition of demonstration ``i`` by ``beta_i /
mean(beta)`` (eq. 3), and the learner maximises ``softplus(d_theta)``. The outer problem
updates ``beta`` so that the learned reward agrees with a partial ranking of the
demonstrations, through a one-step look-ahead of the inner update (eqs. 5-6):

    theta'(beta) = theta - eta grad_theta L_in(theta, beta)
    L_out(beta)  = mean_{(i, j): tau_i > tau_j} log(1 + exp(-(R_theta'(tau_i) - R_theta'(tau_j))))

a Bradley-Terry ranking loss, where ``R_theta(tau)`` is the mean of the discriminator's
logit ``d_theta(s, a)`` (the reward ``log D - log(1 - D)``) over the steps of ``tau``: the
mean rather than the sum, so that a demonstration is not ranked by its length. The gradient
of ``L_out`` reaches ``beta`` through ``theta'`` (second order, by ``torch.autograd``); an
Adam step on ``beta``, then a clamp to ``[0, 1]``, follows each round of discriminator
updates. Raising ``beta_i`` makes the next step fit demonstration ``i`` more, so it pays
where demonstration ``i``'s transitions pull the reward the way the ranking asks: the
demonstrations outside the ranking get their confidences through that shared reward.
Needs PyTorch, gymnasium and stable-baselines3 (the ``deep`` extra).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rewardlearn._validation import check_positive, check_positive_int
from rewardlearn.algorithms._adversarial import _modules, make_env, transitions
from rewardlearn.algorithms._weighted_adversarial import (
    check_confidences,
    check_ranking,
    demo_index,
)
from rewardlearn.algorithms.gail import GAIL
from rewardlearn.data.trajectory import Trajectory, trajectory_list

__all__ = ["CAIL"]


class CAIL(GAIL):
    """CAIL: GAIL on confidence-weighted demonstrations, confidences fit to a ranking.

    Args:
        confidence_lr: Adam learning rate of the confidences ``beta``.
        lookahead_lr: Step size ``eta`` of the look-ahead inner update (eq. 5).
        n_confidence_updates_per_round: Outer steps after each round's discriminator updates.
        **GAIL settings: ``learner``, ``learner_kwargs``, ``total_timesteps``, ``n_envs``,
            ``round_timesteps``, ``hidden``, ``disc_lr``, ``n_disc_updates_per_round``,
            ``demo_batch_size``, ``random_state``, as in :class:`GAIL`.

    Attributes:
        confidences_: ``(n_demos,)`` the learned ``beta`` in ``[0, 1]``.
        reward_, discriminator_, policy_: As in :class:`GAIL`.
        history_: That of :class:`GAIL`, and ``ranking_loss`` ``(rounds,)`` (``L_out``
            before each round's last outer step) and ``confidences`` ``(rounds, n_demos)``.
    """

    def __init__(
        self,
        *,
        confidence_lr: float = 0.01,
        lookahead_lr: float = 0.1,
        n_confidence_updates_per_round: int = 1,
        learner="ppo",
        learner_kwargs: dict | None = None,
        total_timesteps: int = 100_000,
        n_envs: int = 8,
        round_timesteps: int | None = None,
        hidden: Sequence[int] = (32, 32),
        disc_lr: float = 1e-3,
        n_disc_updates_per_round: int = 4,
        demo_batch_size: int = 128,
        random_state=None,
    ) -> None:
        super().__init__(
            learner=learner, learner_kwargs=learner_kwargs, total_timesteps=total_timesteps,
            n_envs=n_envs, round_timesteps=round_timesteps, hidden=hidden, disc_lr=disc_lr,
            n_disc_updates_per_round=n_disc_updates_per_round,
            demo_batch_size=demo_batch_size, random_state=random_state,
        )  # fmt: skip
        self.confidence_lr = confidence_lr
        self.lookahead_lr = lookahead_lr
        self.n_confidence_updates_per_round = n_confidence_updates_per_round

    def fit(self, env, demonstrations: Sequence[Trajectory], ranking, *, confidences=None):
        """Learn the reward, the policy and the confidences together.

        Args:
            env: A gymnasium env id or env with ``Box`` or ``Discrete`` spaces.
            demonstrations: :class:`Trajectory` objects of varying optimality.
            ranking: ``(P, 2)`` pairs ``(better, worse)`` of demonstration indices, a
                partial ranking (not every demonstration need appear).
            confidences: ``(n_demos,)`` initial ``beta`` in ``[0, 1]``, not all 0; 0.5 each
                by default.

        Returns:
            self, with ``confidences_``, ``reward_``, ``discriminator_``, ``policy_`` and
            ``history_`` set.
        """
        self._check_settings()
        torch = _modules()[0]
        settings = (
            check_positive(self.confidence_lr, "confidence_lr"),
            check_positive(self.lookahead_lr, "lookahead_lr"),
            check_positive_int(
                self.n_confidence_updates_per_round, "n_confidence_updates_per_round"
            ),
        )
        demonstrations = trajectory_list(demonstrations, "demonstrations")
        n = len(demonstrations)
        pairs = check_ranking(ranking, n, "ranking")
        beta = check_confidences(np.full(n, 0.5) if confidences is None else confidences, n,
                                 "confidences")  # fmt: skip
        if not beta.sum() > 0:
            raise ValueError("confidences: expected at least one positive confidence, got all 0")
        env = make_env(env)
        expert = transitions(demonstrations, env)
        index = demo_index(demonstrations)
        ranked = np.unique(pairs)
        rows = np.isin(index, ranked)
        position = np.searchsorted(ranked, index[rows])
        self._outer = {
            "settings": settings,
            "beta": torch.tensor(beta, requires_grad=True),
            "index": torch.as_tensor(index),
            "ranked": {k: torch.as_tensor(v[rows]) for k, v in expert.items()},
            "position": torch.as_tensor(position),
            "counts": torch.as_tensor(np.bincount(position, minlength=len(ranked))).double(),
            "pairs": torch.as_tensor(np.searchsorted(ranked, pairs)),
            "losses": [],
            "trace": [],
        }
        self._outer["optimiser"] = torch.optim.Adam([self._outer["beta"]], lr=settings[0])
        try:
            super().fit(env, demonstrations, expert_weights=beta[index] + 1e-8)
            self.history_["ranking_loss"] = np.array(self._outer["losses"])
            self.history_["confidences"] = np.array(self._outer["trace"]).reshape(-1, n)
            self.confidences_ = self._outer["beta"].detach().numpy().copy()
        finally:
            del self._outer
        return self

    def _after_round(self, expert, policy, rng) -> None:
        """The outer steps of eq. 6 on ``beta``, then the new expert weights of the loop."""
        torch = _modules()[0]
        from torch.func import functional_call

        o, net, size = self._outer, self._d, self.demo_batch_size
        _, eta, steps = o["settings"]
        softplus = torch.nn.functional.softplus
        params = dict(net.named_parameters())
        buffers = dict(net.named_buffers())
        net.eval()  # the input statistics stay as they are in the look-ahead
        try:
            for _ in range(steps):
                p = rng.integers(len(policy["obs"]), size=size)
                obs = torch.as_tensor(np.concatenate([expert["obs"], policy["obs"][p]]))
                acts = torch.as_tensor(np.concatenate([expert["acts"], policy["acts"][p]]))
                weights = o["beta"][o["index"]]
                w = weights / (weights.mean() + 1e-8)
                d = functional_call(net, (params, buffers), (obs, acts)).double()
                d_e, d_p = d[: len(w)], d[len(w) :]
                inner = 0.5 * ((w * softplus(-d_e)).mean() + softplus(d_p).mean())
                grads = torch.autograd.grad(inner, list(params.values()), create_graph=True)
                ahead = {k: v - eta * g for (k, v), g in zip(params.items(), grads, strict=True)}
                d = functional_call(
                    net, (ahead, buffers), (o["ranked"]["obs"], o["ranked"]["acts"])
                )
                totals = torch.zeros(len(o["counts"]), dtype=torch.float64)
                returns = totals.index_add(0, o["position"], d.double()) / o["counts"]
                better, worse = o["pairs"][:, 0], o["pairs"][:, 1]
                outer = softplus(-(returns[better] - returns[worse])).mean()
                o["optimiser"].zero_grad()
                outer.backward(inputs=[o["beta"]])
                o["optimiser"].step()
                with torch.no_grad():
                    o["beta"].clamp_(0.0, 1.0)
        finally:
            net.train()
        o["losses"].append(outer.item())
        o["trace"].append(o["beta"].detach().numpy().copy())
        beta = o["beta"].detach().numpy()
        if beta.sum() > 0:
            weights = beta[o["index"].numpy()] + 1e-8
            self._expert_weights = weights / weights.mean()

"""The numerical steps of SSRR: the noise-performance curve and the regression onto it.

Chen, Paleja & Gombolay (CoRL 2020), "Learning from suboptimal demonstration via
self-supervised reward regression", sec. 4.2: the returns of noise-injected rollouts under
an initial (AIRL) reward, against the noise epsilon, are fitted by a sigmoid (their eq. 4)

    R(eps) = c / (1 + exp(-k (eps - x0))) + y0,

and (sec. 4.3) a new reward network is regressed onto it: for a snippet of ``l`` steps of
a rollout of ``T`` steps at noise ``eps``, the network's summed reward over the snippet is
fitted by least squares to ``R(eps) * l / T`` (their eq. 5).
"""

from __future__ import annotations

import warnings

import numpy as np

from rewardlearn._validation import as_float_array, as_rng

__all__ = ["fit_noise_curve", "noise_curve", "regress_reward", "regression_snippets"]

_N_PARAMETERS = 4


def noise_curve(noise, c: float, k: float, x0: float, y0: float) -> np.ndarray:
    """The sigmoid ``c / (1 + exp(-k (eps - x0))) + y0`` of Chen et al. (2021), eq. 4.

    Args:
        noise: ``(n,)`` noise levels epsilon.
        c: The curve's scale (negative for a curve falling with noise).
        k: Its steepness.
        x0: Its midpoint.
        y0: Its offset.

    Returns:
        ``(n,)`` the predicted returns.
    """
    z = np.clip(-k * (np.asarray(noise, dtype=float) - x0), -500.0, 500.0)
    return c / (1.0 + np.exp(z)) + y0


def fit_noise_curve(noise, returns, *, maxfev: int = 20_000) -> np.ndarray:
    """Least-squares fit of :func:`noise_curve` to ``(noise, returns)`` (Chen et al. 2020, eq. 4).

    The curve is written with ``k >= 0`` (a decreasing curve has ``c < 0``), which makes its
    parameters identifiable: ``(c, k, x0, y0)`` and ``(-c, -k, x0, y0 + c)`` are the same
    curve. The bounds are ``k`` in ``[0, 100]``, ``x0`` in ``[-1, 2]`` and ``c``, ``y0``
    within ten times the spread of the returns; ``scipy.optimize.curve_fit`` starts from
    several midpoints and steepnesses and the fit with the least squared error is kept.

    Args:
        noise: ``(n,)`` noise levels in ``[0, 1]``, at least four distinct.
        returns: ``(n,)`` finite returns at those levels.
        maxfev: Function evaluations allowed per start.

    Returns:
        ``(4,)`` the parameters ``(c, k, x0, y0)``.

    Raises:
        ValueError: Naming ``noise`` (not 1-d, outside [0, 1], fewer than four distinct
            levels for four parameters), ``returns`` (another length, NaN or infinite,
            or no start converged).
    """
    from scipy.optimize import OptimizeWarning, curve_fit

    noise = as_float_array(noise, "noise", ndim=1)
    returns = as_float_array(returns, "returns", ndim=1)
    if len(returns) != len(noise):
        raise ValueError(
            f"returns: expected one return per noise level ({len(noise)}), got {len(returns)}"
        )
    if not np.all(np.isfinite(noise)) or noise.min() < 0 or noise.max() > 1:
        raise ValueError(f"noise: expected finite noise levels in [0, 1], got {noise.tolist()}")
    if not np.all(np.isfinite(returns)):
        raise ValueError("returns: expected finite returns, got NaN or infinite values")
    if len(np.unique(noise)) < _N_PARAMETERS:
        raise ValueError(
            f"noise: a sigmoid of {_N_PARAMETERS} parameters needs at least {_N_PARAMETERS} "
            f"distinct noise levels, got {len(np.unique(noise))}"
        )
    low, high = float(returns.min()), float(returns.max())
    spread = max(high - low, 1e-6 * max(1.0, abs(high)), 1e-12)
    lower = [-10 * spread, 0.0, -1.0, low - 10 * spread]
    upper = [10 * spread, 100.0, 2.0, high + 10 * spread]
    slope = np.polyfit(noise, returns, 1)[0] if np.ptp(noise) > 0 else 0.0
    c0 = -spread if slope < 0 else spread
    y0 = high if c0 < 0 else low
    best, best_error = None, np.inf
    for x0 in (0.25, 0.5, 0.75):
        for k in (3.0, 10.0):
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", OptimizeWarning)
                    params, _ = curve_fit(
                        noise_curve, noise, returns, p0=[c0, k, x0, y0],
                        bounds=(lower, upper), maxfev=maxfev,
                    )  # fmt: skip
            except (RuntimeError, ValueError):
                continue
            error = float(np.sum((noise_curve(noise, *params) - returns) ** 2))
            if np.all(np.isfinite(params)) and error < best_error:
                best, best_error = params, error
    if best is None:
        raise ValueError(
            "returns: the sigmoid of Chen et al. (2021), eq. 4, could not be fitted to these "
            "noise-return data (curve_fit converged from no start)"
        )
    return np.asarray(best, dtype=float)


def regression_snippets(rollouts, targets, n_snippets: int, length: int, rng):
    """Snippets of the rollouts with the regression target of each (Chen et al. 2020, eq. 5).

    A snippet of ``length`` steps starts uniformly in ``[0, T - length]`` of a rollout of
    ``T`` steps, or in ``[0, T - 1]`` when the rollout terminated: past a termination it is
    padded with absorbing steps that carry no reward (as T-REX's snippets,
    :func:`rewardlearn.rewards.trajectory_snippets`), so a short failed rollout is seen
    whole. Its target is ``targets[i] * l / T`` for its ``l`` real steps.

    Args:
        rollouts: ``n`` :class:`~rewardlearn.data.Trajectory` objects.
        targets: ``(n,)`` the fitted curve's return of each rollout's noise level.
        n_snippets: Snippets m to draw (rollouts drawn uniformly).
        length: Steps per snippet L.
        rng: Seed or generator.

    Returns:
        ``(segments, snippet_targets)``: :class:`~rewardlearn.rewards.Segments` of ``m``
        snippets and their ``(m,)`` targets.

    Raises:
        ValueError: Naming ``snippet_length`` when a snippet does not fit a rollout that
            did not terminate.
    """
    from rewardlearn.rewards import Segments, trajectory_snippets

    generator = as_rng(rng)
    lengths = np.array([len(t) for t in rollouts])
    last = np.array(
        [len(t) - 1 if t.terminated else len(t) - length for t in rollouts], dtype=np.int64
    )
    if last.min() < 0:
        short = int(np.argmin(last))
        raise ValueError(
            f"snippet_length: snippets of {length} steps do not fit rollout {short} of "
            f"{lengths[short]} steps, which did not terminate; use at most "
            f"{int(lengths[last < 0].min())} (or a longer rollout_horizon)"
        )
    which = generator.integers(len(rollouts), size=n_snippets)
    pieces, snippet_targets = [], np.empty(n_snippets)
    for index, i in enumerate(which):
        start = int(generator.integers(last[i] + 1))
        piece = trajectory_snippets(rollouts[i], [start], length)
        pieces.append(piece)
        snippet_targets[index] = targets[i] * piece["valid"].sum() / lengths[i]
    known = all(piece["true_rewards"] is not None for piece in pieces)

    def joined(name):
        return np.concatenate([piece[name] for piece in pieces])

    segments = Segments(
        joined("obs"), joined("acts"), joined("next_obs"), joined("dones"),
        true_rewards=joined("true_rewards") if known else None, valid=joined("valid"),
    )  # fmt: skip
    return segments, snippet_targets


def regress_reward(
    model, segments, targets, *, epochs: int, batch_size: int, lr: float,
    weight_decay: float, rng,
) -> np.ndarray:  # fmt: skip
    """Fit each member of ``model`` by least squares of snippet returns onto ``targets``.

    Each member of a :class:`~rewardlearn.rewards.RewardEnsemble` is fitted to its own
    bootstrap resample of the snippets; the loss is Chen et al. (2021), eq. 5,
    ``mean_i (sum_{t in snippet i} r(s_t) - target_i)^2``.

    Args:
        model: A reward model or ensemble (its members are fitted one by one).
        segments: ``m`` snippets (:class:`~rewardlearn.rewards.Segments`).
        targets: ``(m,)`` regression targets.
        epochs: Passes over the snippets.
        batch_size: Snippets per Adam step.
        lr: Adam learning rate.
        weight_decay: Adam's L2 penalty.
        rng: Seed or generator of the resampling and minibatch order.

    Returns:
        ``(K, epochs)`` the mean squared error of each member in each epoch. The model is
        left in eval mode.
    """
    import torch

    from rewardlearn.rewards import segment_returns

    generator = as_rng(rng)
    members = list(getattr(model, "members", [model]))
    target_tensor = torch.as_tensor(np.asarray(targets, dtype=np.float32))
    m, losses = len(segments), np.zeros((len(members), epochs))
    for member_index, member in enumerate(members):
        member.train()
        optimiser = torch.optim.Adam(member.parameters(), lr=lr, weight_decay=weight_decay)
        sample = generator.integers(m, size=m) if len(members) > 1 else np.arange(m)
        for epoch in range(epochs):
            order = sample[generator.permutation(m)]
            total = 0.0
            for begin in range(0, m, batch_size):
                batch = order[begin : begin + batch_size]
                predicted = segment_returns(member, segments.subset(batch)).float()
                loss = torch.mean((predicted - target_tensor[batch]) ** 2)
                optimiser.zero_grad()
                loss.backward()
                optimiser.step()
                total += loss.item() * len(batch)
            losses[member_index, epoch] = total / m
        member.eval()
    model.eval()
    return losses

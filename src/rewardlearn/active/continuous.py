"""Optimising the query itself: the two trajectories' controls, not a choice from a pool.

As in Sadigh et al. (RSS 2017) and Biyik & Sadigh (CoRL 2018), the controls of both
trajectories of a pairwise query are optimised together to maximise an acquisition
function, with L-BFGS-B inside the control bounds from several random starts. Gradients are
central differences, every perturbed control sequence simulated in one batch.
"""

from __future__ import annotations

import numpy as np
import scipy.optimize

from rewardlearn._validation import as_float_array, as_rng, check_positive_int
from rewardlearn.active.selection import acquisition_function, score
from rewardlearn.feedback.checks import check_rationality
from rewardlearn.feedback.choices import Comparison

__all__ = ["optimise_pair"]


def optimise_pair(
    task,
    belief,
    *,
    acquisition: str = "mutual_information",
    restarts: int = 5,
    step: float = 1e-4,
    rng=None,
) -> tuple[np.ndarray, Comparison]:
    """The pair of control sequences whose comparison scores highest.

    Args:
        task: A query domain with ``features(controls (n, c)) -> (n, d)`` and ``n_controls``
            (e.g. :class:`rewardlearn.envs.DriverTask`), controls in [-1, 1].
        belief: A belief (any :class:`~rewardlearn.inference.Belief`) or samples
            ``(n, d)``.
        acquisition: The score to maximise.
        restarts: Random starts of L-BFGS-B.
        step: Finite-difference step.
        rng: Seed or Generator for the starts.

    Returns:
        ``(2, c)`` controls of both trajectories, and the (unanswered) query.

    Raises:
        TypeError: If ``task`` has no callable ``features`` and ``n_controls``.
        ValueError: For a bad acquisition name, restart count, step or belief, or
            features of the wrong shape.
    """
    if not callable(getattr(task, "features", None)) or not hasattr(task, "n_controls"):
        raise TypeError(
            f"task: expected a query domain with features(controls) and n_controls, got "
            f"{type(task).__name__}"
        )
    c = check_positive_int(task.n_controls, "task.n_controls")
    acquisition_function(acquisition)
    restarts = check_positive_int(restarts, "restarts")
    step = check_rationality(step, "step", "finite-difference step")
    generator = as_rng(rng)
    offsets = step * np.concatenate([np.eye(2 * c), -np.eye(2 * c)])

    def simulate(controls: np.ndarray) -> np.ndarray:
        features = as_float_array(task.features(controls), "task.features", ndim=2)
        if len(features) != len(controls):
            raise ValueError(
                f"task.features: expected one row per control sequence ({len(controls)}), got "
                f"shape {features.shape}"
            )
        return features

    def scores(flat: np.ndarray) -> np.ndarray:
        """Scores of pairs ``(k, 2c)`` of control sequences, all simulated together."""
        controls = np.clip(flat, -1.0, 1.0).reshape(-1, c)
        features = simulate(controls).reshape(len(flat), 2, -1)
        return score(Comparison(features), belief, acquisition, rng=generator)

    def negative(x: np.ndarray):
        values = scores(np.vstack([x, x + offsets]))
        gradient = (values[1 : 2 * c + 1] - values[2 * c + 1 :]) / (2 * step)
        return -values[0], -gradient

    best_x, best_value = None, -np.inf
    for _ in range(restarts):
        start = generator.uniform(-1.0, 1.0, size=2 * c)
        result = scipy.optimize.minimize(
            negative, start, jac=True, method="L-BFGS-B", bounds=[(-1.0, 1.0)] * (2 * c),
            options={"maxiter": 100},
        )  # fmt: skip
        if -result.fun > best_value:
            best_x, best_value = result.x, -result.fun
    controls = best_x.reshape(2, c)
    return controls, Comparison(simulate(controls)[None])

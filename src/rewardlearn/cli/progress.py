"""Progress of the long computations of the commands, through the samplers' own hook.

:func:`rewardlearn.inference.posterior` and :meth:`rewardlearn.algorithms.BayesianIRL.fit`
call ``progress(done, total)`` after every step of their chains; :func:`advancing` turns a
progress bar's task into that callback.
"""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["advancing", "posterior_steps"]


def posterior_steps(n_samples: int, n_chains: int, burn_in: int, thin: int) -> int:
    """The steps :func:`rewardlearn.inference.posterior` runs for these settings."""
    return burn_in + -(-n_samples // n_chains) * thin


def advancing(progress, task) -> Callable[[int, int], None]:
    """A ``progress(done, total)`` callback that moves ``task`` of a rich progress bar."""

    def update(done: int, total: int) -> None:
        progress.update(task, completed=done, total=total)

    return update

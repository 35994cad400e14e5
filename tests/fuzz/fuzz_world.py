"""The small worlds every fuzz case draws its valid arguments from, built once per process."""

from __future__ import annotations

import functools
import tempfile
from functools import cached_property
from pathlib import Path

import numpy as np

import rewardlearn as rl


class World:
    """A 4-state, 2-action, 3-feature MDP and everything built on it.

    Every valid argument of a fuzz case comes from here; a case that perturbs an argument
    gets a fresh copy of nothing, so callables must not modify their arguments.
    """

    S, A, d = 4, 2, 3

    def __init__(self) -> None:
        self.rng = np.random.default_rng(0)
        self.tmp = Path(tempfile.mkdtemp(prefix="rewardlearn-fuzz-"))

    @cached_property
    def mdp(self):
        return rl.envs.random_mdp(self.S, self.A, self.d, branching=2, gamma=0.9, rng=0)

    @cached_property
    def other(self):
        """A smaller MDP: wrong wherever the shared one is expected."""
        return rl.envs.random_mdp(3, 1, 2, branching=2, gamma=0.9, rng=1)

    @cached_property
    def weights(self):
        return np.array([0.6, -0.8, 0.2])

    @cached_property
    def reward(self):
        return self.mdp.reward(self.weights)

    @cached_property
    def reward_sa(self):
        return np.random.default_rng(1).normal(size=(self.S, self.A))

    @cached_property
    def policy(self):
        return np.full((self.S, self.A), 1.0 / self.A)

    @cached_property
    def demos(self):
        return rl.data.rollouts(self.mdp, self.policy, 3, 4, rng=0)

    @cached_property
    def batch(self):
        """``(6, d)`` weight vectors."""
        return np.random.default_rng(2).normal(size=(6, self.d))

    @cached_property
    def options(self):
        """``(2, 2, d)``: two pairwise queries."""
        return np.random.default_rng(3).normal(size=(2, 2, self.d))

    @cached_property
    def options3(self):
        """``(2, 3, d)``: two queries among three."""
        return np.random.default_rng(4).normal(size=(2, 3, self.d))

    @cached_property
    def step_features(self):
        return np.random.default_rng(5).normal(size=(5, self.d))

    @cached_property
    def comparison(self):
        return rl.feedback.Comparison(self.options, [0, 1], beta=1.0)

    @cached_property
    def feedback(self):
        return [self.comparison]

    @cached_property
    def wrong_feedback(self):
        """Feedback over 4 features where 3 are expected."""
        return [rl.feedback.Comparison(np.ones((1, 2, 4)), [0])]

    @cached_property
    def pool(self):
        """Unanswered pairwise candidates."""
        return rl.feedback.Comparison(np.random.default_rng(6).normal(size=(6, 2, self.d)))

    @cached_property
    def belief(self):
        return rl.inference.posterior(
            self.feedback, rl.inference.unit_sphere(self.d), n_samples=20, n_chains=2,
            burn_in=10, rng=0,
        )  # fmt: skip

    @cached_property
    def particles(self):
        return rl.inference.particle_belief(self.d, n_particles=20, moves=2, rng=0)

    @cached_property
    def samples(self):
        """``(8, d)`` weight samples on the unit sphere."""
        W = np.random.default_rng(7).normal(size=(8, self.d))
        return W / np.linalg.norm(W, axis=1, keepdims=True)

    @property
    def paths(self) -> tuple[str, ...]:
        """The files fuzzed documents are written to (an error may name them)."""
        return (str(self.path("fuzzed-demos.json")), str(self.path("fuzzed-feedback.jsonl")))

    def path(self, name: str) -> Path:
        return self.tmp / name

    @cached_property
    def demo_document(self) -> str:
        path = self.path("valid-demos.json")
        rl.data.save_trajectories(path, self.demos)
        return path.read_text()

    @cached_property
    def feedback_document(self) -> str:
        return rl.feedback.feedback_to_text(self.feedback)

    @cached_property
    def store(self):
        return rl.humans.SessionStore(self.path("store.db"))

    @cached_property
    def manager(self):
        settings = {"env": "gridworld", "particles": 20, "scoring_samples": 10, "queries": 3}
        return rl.humans.SessionManager(self.store, settings)


@functools.cache
def world() -> World:
    """The world of this process."""
    return World()

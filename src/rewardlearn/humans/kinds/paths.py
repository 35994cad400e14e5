"""Queries about what the robot would do now: one path of one posterior sample."""

from __future__ import annotations

from rewardlearn.envs.shapes import unambiguous_batch
from rewardlearn.humans.kinds.base import QueryKind
from rewardlearn.humans.kinds.sketch import sketch_grid
from rewardlearn.planning.value_iteration import greedy_policy, value_iteration

__all__ = ["RobotPathKind"]


class RobotPathKind(QueryKind):
    """A path of the optimal policy of one posterior sample (Thompson sampling).

    Records hold the path (``states``, ``actions``) and its discounted features per step
    ``(T, d)``; the page plays it on the grid.
    """

    needs = ("mdp", "rollout", "step_features")

    def next_record(self, settings, belief, domain, rng, used: set) -> dict:
        """One posterior sample's greedy path from a random start."""
        mdp = domain.mdp
        weights = belief.samples[rng.integers(len(belief.samples))]
        Q = value_iteration(mdp, unambiguous_batch(mdp, mdp.reward(weights[None]))).Q[0]
        path = domain.rollout(greedy_policy(Q), int(rng.integers(mdp.n_states)), rng)
        return {
            "kind": self.name,
            "trajectory": {"states": path.states.tolist(), "actions": path.actions.tolist()},
            "step_features": domain.step_features(path).tolist(),
        }

    @staticmethod
    def steps(record: dict) -> int:
        """Steps of the record's path."""
        return len(record["trajectory"]["states"])

    def display(self, domain, record: dict) -> dict:
        """The path's cells and its number of steps."""
        states = record["trajectory"]["states"]
        return {"kind": self.name, "trajectory": {"cells": states}, "steps": self.steps(record)}

    def render(self, query: dict, domain) -> list[str]:
        """The question and the path on the grid."""
        return [self.question, *sketch_grid(domain, query["trajectory"]["cells"])]

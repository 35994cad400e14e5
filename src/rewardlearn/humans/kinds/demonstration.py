"""Demonstrations: the person walks the path they want from a given start cell."""

from __future__ import annotations

import itertools

import numpy as np

from rewardlearn.active.state_queries import active_var
from rewardlearn.data.trajectory import Trajectory
from rewardlearn.envs.shapes import unambiguous_batch
from rewardlearn.feedback.demonstrations import Demonstration
from rewardlearn.humans.kinds.base import (
    InvalidAnswerError,
    QueryKind,
    check_index,
    register,
)
from rewardlearn.humans.kinds.sketch import sketch_grid
from rewardlearn.planning.value_iteration import greedy_policy, value_iteration

__all__ = ["DemonstrationKind"]

_MOVES = {"u": "up", "d": "down", "l": "left", "r": "right", "x": "stay"}


class DemonstrationKind(QueryKind):
    """``{"path": [cells]}``: 2 to horizon + 1 neighbouring cells from the start.

    The start is where the belief's value-at-risk is highest (ActiveVaR, Brown et al.
    2018), or a random cell with ``acquisition="random"``.
    """

    name = "demonstration"
    needs = ("mdp", "neighbours", "horizon")
    field = "path"
    help = "your moves: u(p) d(own) l(eft) r(ight) x (stay), e.g. 'rrdd', or s"

    def next_record(self, settings, belief, domain, rng, used: set) -> dict:
        """A start cell and the most moves the person may make."""
        from rewardlearn.humans.pools import spread_subset

        mdp = domain.mdp
        if settings.acquisition == "random":
            start = int(rng.integers(mdp.n_states))
        else:
            samples = spread_subset(belief.samples, settings.scoring_samples)
            rewards = unambiguous_batch(mdp, mdp.reward(belief.mean()[None]))
            policy = greedy_policy(value_iteration(mdp, rewards).Q[0])
            start = active_var(mdp, samples, policy).state
        return {"kind": self.name, "start": start, "horizon": domain.horizon}

    def display(self, domain, record: dict) -> dict:
        """The start cell and the horizon."""
        return {"kind": self.name, "start": record["start"], "horizon": record["horizon"]}

    def normalise(self, domain, record: dict, answer) -> dict:
        """The cells, checked to be a connected path from the start."""
        path, horizon = self.answered(answer), record["horizon"]
        n_states = domain.mdp.n_states
        if not isinstance(path, list) or not 2 <= len(path) <= horizon + 1:
            raise InvalidAnswerError(
                f"answer.path: expected a list of 2 to {horizon + 1} cells, starting at the start"
            )
        cells = [check_index(cell, n_states, "answer.path") for cell in path]
        if cells[0] != record["start"]:
            raise InvalidAnswerError(f"answer.path: must start at cell {record['start']}")
        for step, (here, there) in enumerate(itertools.pairwise(cells)):
            if there not in domain.neighbours(here):
                raise InvalidAnswerError(
                    f"answer.path: step {step} jumps from cell {here} to {there}, which is "
                    "not a neighbour"
                )
        return {"path": cells}

    def feedback(self, settings, domain, record: dict, answer: dict):
        """One demonstrated trajectory, its actions read off the grid."""
        cells = answer["path"]
        actions = [domain.neighbours(a)[b] for a, b in itertools.pairwise(cells)]
        trajectory = Trajectory(np.array(cells[:-1]), np.array(actions))
        return Demonstration(domain.mdp, [trajectory], beta=settings.beta)

    def render(self, query: dict, domain) -> list[str]:
        """The question and the grid with the start."""
        return [
            f"Show the path you want from (S), at most {query['horizon']} moves.",
            *sketch_grid(domain, [], start=query["start"]),
        ]

    def parse(self, text: str, query: dict, domain) -> dict:
        """Moves as letters, turned into cells (off the grid sideways: cell -1)."""
        moves = text.replace(" ", "")
        if not moves or any(move not in _MOVES for move in moves):
            raise self.refuse()
        cols = domain.mdp.grid_shape[1]
        offsets = {"u": -cols, "d": cols, "l": -1, "r": 1, "x": 0}
        path = [query["start"]]
        for move in moves:
            here = path[-1]
            there = here + offsets[move]
            if move in "lr" and there // cols != here // cols:
                there = -1  # off the grid sideways; the session names the bad step
            path.append(there)
        return {"path": path}


register(DemonstrationKind())

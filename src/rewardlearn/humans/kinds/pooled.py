"""Queries among trajectories of the domain's pool, chosen by an acquisition function."""

from __future__ import annotations

import numpy as np

from rewardlearn.active.selection import score
from rewardlearn.humans.kinds.base import QueryKind
from rewardlearn.humans.kinds.sketch import LETTERS, sketch_driver, sketch_grid

__all__ = ["PoolKind"]


class PoolKind(QueryKind):
    """A query showing K trajectories of the pool; the answer picks or orders them.

    Records hold ``pool_index`` (never asked twice), the trajectories' indices and their
    features ``(K, d)``. Subclasses set :attr:`feedback_type` and the answer's checks.

    Attributes:
        feedback_type: The feedback class of the pool and of an answer.
    """

    needs = ("features", "display", "text")
    feedback_type = None

    def pool_members(self, n: int, pool_seed: int, options: int) -> np.ndarray:
        """``(m, K)`` trajectory indices of each query of a pool of ``n`` trajectories."""
        rng = np.random.default_rng([pool_seed, options])
        subsets = np.argsort(rng.random((600, n)), axis=1)[:, :options]
        return np.unique(np.sort(subsets, axis=1), axis=0)

    def batch(self, features: np.ndarray, chosen, beta: float, tie: float):
        """The feedback object of ``(m, K, d)`` options and their answers (None: unasked)."""
        return self.feedback_type(features, chosen, beta=beta)

    def capacity(self, settings) -> int:
        """The number of queries in the session's pool (each is asked at most once)."""
        from rewardlearn.humans.pools import members

        return len(members(settings.env, settings.pool_seed, self.name, settings.options))

    def check_settings(self, settings, domain) -> None:
        """Refuse a session asking more queries than the pool holds."""
        pool_size = self.capacity(settings)
        if settings.queries > pool_size:
            raise ValueError(
                f"queries: the pool of {self.name} queries holds {pool_size}, "
                f"fewer than the {settings.queries} asked for"
            )

    def next_record(self, settings, belief, domain, rng, used: set) -> dict:
        """The pool's query the acquisition function scores highest, of those not asked."""
        from rewardlearn.humans.pools import pool, pool_members, spread_subset

        candidates = pool(settings.env, settings.pool_seed, self.name, settings.options,
                          settings.beta, settings.tie)  # fmt: skip
        samples = spread_subset(belief.samples, settings.scoring_samples)
        scores = self.scores(candidates, samples, settings.acquisition, rng)
        scores[list(used)] = -np.inf
        best = int(np.argmax(scores))
        return {
            "kind": self.name, "pool_index": best,
            "trajectories": pool_members(settings)[best].tolist(),
            "features": candidates.options[best].tolist(),
        }  # fmt: skip

    def scores(self, candidates, samples: np.ndarray, acquisition: str, rng) -> np.ndarray:
        """``(m,)`` scores of the pool's queries by the session's acquisition function."""
        return score(candidates, samples, acquisition, rng=rng)

    def acquisition_refusal(self, domain, acquisition: str, options: int) -> str | None:
        """The acquisition's ValueError on two of this kind's queries, or None if it scores them."""
        features = np.asarray(domain.features)
        members = self.pool_members(len(features), 0, options)[:2]
        probe = self.batch(features[members], None, 1.0, 0.5)
        try:
            self.scores(probe, np.zeros((2, features.shape[-1])), acquisition,
                        np.random.default_rng(0))  # fmt: skip
        except ValueError as error:
            return str(error)
        return None

    def display(self, domain, record: dict) -> dict:
        """The options as the domain shows them, and a line of text for each."""
        members = record["trajectories"]
        return {
            "kind": self.name, "options": [domain.display(i) for i in members],
            "texts": [domain.text(i) for i in members],
        }  # fmt: skip

    def feedback(self, settings, domain, record: dict, answer: dict):
        """One answered query of the feedback type."""
        features = np.asarray(record["features"])[None]
        return self.batch(features, [answer[self.field]], settings.beta, settings.tie)

    def render(self, query: dict, domain) -> list[str]:
        """The question, each option's line of text, then a sketch of them (Driver, grid)."""
        lines = [self.question]
        lines += [f"  {LETTERS[i]} ({i + 1}): {text}" for i, text in enumerate(query["texts"])]
        if domain.describe()["kind"] == "driver":
            lines.extend(sketch_driver(domain, query["options"]))
        elif domain.describe()["kind"] == "grid":
            for i, option in enumerate(query["options"]):
                lines.append(f"{LETTERS[i]}:")
                lines.extend(sketch_grid(domain, option["cells"]))
        return lines

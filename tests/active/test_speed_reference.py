"""Seeded outputs of the acquisition, the particle belief and sessions, against saved values.

The reference values in ``tests/data/speed_reference.npz`` were computed by the code before
its inner loops were made faster; the faster code must give the same results. Mutual
information is compared to 1e-12 relative (summation order may change the last bits); the
particles, the session's next queries and the shown paths are compared exactly.

Regenerate (only when a change of results is intended):
``REWARDLEARN_WRITE_REFERENCE=1 python -m pytest tests/active/test_speed_reference.py``
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from rewardlearn.active import mutual_information
from rewardlearn.feedback import Choice, Comparison
from rewardlearn.humans import SessionManager
from rewardlearn.inference.particles import particle_belief

REFERENCE = Path(__file__).parent.parent / "data" / "speed_reference.npz"
WRITE = os.environ.get("REWARDLEARN_WRITE_REFERENCE") == "1"


def _walk(domain, start: int, steps: int) -> list[int]:
    path = [start]
    for _ in range(steps):
        path.append(max(domain.neighbours(path[-1])))
    return path


ANSWERS = {
    "comparison": lambda k, query, domain: {"choice": (0, 1, "equal")[k % 3]},
    "critique": lambda k, query, domain: {"bad": [k % query["steps"]]},
    "demonstration": lambda k, query, domain: {"path": _walk(domain, query["start"], 5)},
}


def _scores() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(7)
    pairs = Comparison(rng.normal(size=(3000, 2, 6)))
    samples = rng.normal(size=(300, 6))
    triples = Choice(rng.normal(size=(500, 3, 6)))
    return {
        "mi_pairs": mutual_information(pairs, samples),
        "mi_pairs_bits": mutual_information(pairs, samples[:50], bits=True),
        "mi_choice": mutual_information(triples, samples),
    }


def _belief() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(11)
    belief = particle_belief(4, n_particles=200, moves=6, rng=3)
    truth = np.array([0.5, -0.3, 0.8, 0.1])
    for k in range(6):
        options = rng.normal(size=(1, 2, 4))
        chosen = [int(options[0, 1] @ truth > options[0, 0] @ truth)]
        belief = belief.update(Comparison(options, chosen), rng=np.random.default_rng([k, 5]))
    return {
        "belief_samples": belief.samples,
        "belief_mean": belief.mean(),
        "belief_step": np.array([belief.step_size, belief.acceptance_rate]),
    }


def _session(folder: Path, env: str, kind: str, answers: int) -> dict[str, np.ndarray]:
    manager = SessionManager(folder / f"{env}-{kind}.db", {"env": env, "queries": answers + 1})
    token = manager.create(query=kind, seed=0)
    state = manager.state(token)
    domain = manager.domain(token)
    records = []
    for k in range(answers):
        records.append(manager.store.query(token, state["query"]["id"]))
        answer = ANSWERS[kind](k, state["query"], domain)
        state = manager.answer(token, state["query"]["id"], answer)
    records.append(manager.store.query(token, state["query"]["id"]))
    for record in records:
        record.pop("asked_at", None)
    belief = manager.belief(token)
    return {
        f"{env}_{kind}_records": np.array(json.dumps(records, sort_keys=True)),
        f"{env}_{kind}_mean": belief.mean(),
    }


def _sessions(folder: Path) -> dict[str, np.ndarray]:
    values = {}
    values.update(_session(folder, "driver", "comparison", 6))
    values.update(_session(folder, "gridworld", "critique", 3))
    values.update(_session(folder, "gridworld", "demonstration", 3))
    return values


def _check(values: dict[str, np.ndarray], exact: bool) -> None:
    if WRITE:
        saved = dict(np.load(REFERENCE)) if REFERENCE.exists() else {}
        saved.update(values)
        np.savez_compressed(REFERENCE, **saved)
        return
    reference = np.load(REFERENCE)
    for name, value in values.items():
        expected = reference[name]
        if value.dtype.kind == "U":
            records, saved = json.loads(str(value)), json.loads(str(expected))
            assert len(records) == len(saved), name
            for got, want in zip(records, saved, strict=True):
                gains = got.get("selection", {}).pop("candidate_gains", None)
                gains_saved = want.get("selection", {}).pop("candidate_gains", None)
                if gains is not None:
                    np.testing.assert_allclose(gains, gains_saved, rtol=1e-9, atol=1e-12)
                    got["selection"].pop("gain"), want["selection"].pop("gain")
                assert got == want, name
        elif exact:
            np.testing.assert_array_equal(value, expected, err_msg=name)
        else:
            np.testing.assert_allclose(value, expected, rtol=1e-12, atol=1e-15, err_msg=name)


def test_mutual_information_matches_the_reference():
    _check(_scores(), exact=False)


def test_particle_belief_matches_the_reference():
    _check(_belief(), exact=True)


def test_sessions_ask_the_reference_queries(tmp_path):
    _check(_sessions(tmp_path), exact=False)

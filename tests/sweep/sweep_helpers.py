"""What the sweep tests share: a small sweep and a way to compare results."""

import math

METHODS = ["lp", "mmp", "apprenticeship"]
WORLDS = ["FeatureGrid-5x5-v0", "LavaWorld-v0"]
METRICS = ("nevd", "evd", "policy_loss", "alignment")


def small_sweep(out, experiment="irl", methods=METHODS, seeds=3) -> dict:
    """3 IRL methods x 2 small worlds x 3 seeds, one demonstration: each cell well under 1 s."""
    return {
        "sweep": {"experiment": experiment, "seeds": seeds, "out": str(out)},
        "parameters": {"demos": 1, "horizon": 10},
        "grid": {"method": list(methods), "env": WORLDS},
    }


def by_cell(table) -> dict:
    """``(setting, seed, step) -> metrics`` of a results table, NaN as None for comparisons."""
    rows = {}
    for row in table.to_pylist():
        key = (row["setting"], row["seed"], row["step"])
        assert key not in rows, f"{key} stored twice"
        rows[key] = tuple(None if math.isnan(row[m]) else row[m] for m in METRICS)
    return rows

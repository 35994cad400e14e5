import json

import numpy as np
import pytest
from sweep_helpers import by_cell, small_sweep

import rewardlearn as rl
from rewardlearn.sweep import parallel
from rewardlearn.sweep.config import parse_config
from rewardlearn.sweep.experiments import (
    Parameter,
    check_parameters,
    get_experiment,
    register_experiment,
)
from rewardlearn.sweep.runner import run_sweep
from rewardlearn.sweep.store import cell_path, finished_cells, load_results, read_cell
from rewardlearn.sweep.summary import metric_columns, plot_metric, summarise, write_summary_csv


def test_every_cell_is_stored_once_with_its_versions(serial_results):
    config, table = serial_results
    assert len(finished_cells(config.out)) == 18 == len(config.cells())
    assert table.num_rows == 18  # one demonstration: one step per cell
    assert len(by_cell(table)) == 18
    assert set(table.column_names) >= {
        "cell_id",
        "experiment",
        "setting",
        "seed",
        "step",
        "method",
        "env",
        "nevd",
        "alignment",
        "versions",
    }
    versions = json.loads(table["versions"][0].as_py())
    assert set(versions) >= {"rewardlearn", "numpy", "scipy", "python", "ray"}
    _, about = read_cell(cell_path(config.out, config.cells()[0]))
    assert about["cell"]["seed"] == 0 and about["settings"]["sweep"]["sweep"]["seeds"] == 3


def test_a_sweep_stopped_after_k_cells_resumes(serial_results, tmp_path):
    config = parse_config(small_sweep(tmp_path))
    first = run_sweep(config, limit=5)
    assert (first.ran, first.left, first.complete) == (5, 13, False)
    (tmp_path / "cells" / ".abc.tmp").write_bytes(b"half a file")  # a crash while writing

    def interrupt(done, total):
        if done == 4:
            raise KeyboardInterrupt  # Ctrl-C in the driver, after the fourth cell

    with pytest.raises(KeyboardInterrupt):
        run_sweep(config, progress=interrupt)
    assert len(finished_cells(tmp_path)) == 9
    last = run_sweep(config)
    assert (last.skipped, last.ran, last.complete) == (9, 9, True)
    assert by_cell(load_results(tmp_path)) == by_cell(serial_results[1])
    assert run_sweep(config).ran == 0


def test_a_failing_cell_is_reported_and_left_for_a_rerun(tmp_path):
    def flaky(seed, *, k):
        if seed == 1:
            raise RuntimeError("broken cell")
        return [{"step": 0, "value": float(k)}]

    register_experiment("flaky", flaky, {"k": Parameter(1)})
    config = parse_config({"sweep": {"experiment": "flaky", "seeds": 2, "out": str(tmp_path)}})
    report = run_sweep(config)
    assert report.ran == 1 and list(report.failed.values()) == ["RuntimeError: broken cell"]
    assert len(finished_cells(tmp_path)) == 1


def test_summary_mean_interval_and_iqm(serial_results, tmp_path):
    from scipy import stats

    _, table = serial_results
    assert metric_columns(table) == ["nevd", "evd", "policy_loss", "alignment"]
    rows = summarise(table, ["evd"])
    assert len(rows) == 6 and {r["n"] for r in rows} == {3}
    row = next(r for r in rows if r["method"] == "mmp" and r["env"] == "FeatureGrid-5x5-v0")
    values = [
        r["evd"]
        for r in table.to_pylist()
        if r["method"] == "mmp" and r["env"] == "FeatureGrid-5x5-v0"
    ]
    assert row["mean"] == pytest.approx(np.mean(values))
    low, high = stats.t.interval(0.95, 2, loc=np.mean(values), scale=stats.sem(values))
    assert (row["ci_low"], row["ci_high"]) == pytest.approx((low, high))
    assert row["iqm"] == pytest.approx(stats.trim_mean(values, 0.25))
    assert write_summary_csv(rows, tmp_path / "s.csv").read_text().startswith("beta,demos,env")
    assert plot_metric(rows, "evd", tmp_path / "evd.png").stat().st_size > 1000
    with pytest.raises(ValueError, match="metrics"):
        summarise(table, ["nope"])


def test_cli_serial_writes_summary_and_plots(tmp_path, capsys):
    from rewardlearn.cli import main

    path = tmp_path / "sweep.toml"
    path.write_text(
        '[sweep]\nexperiment = "teaching"\nseeds = 2\n[grid]\nlearner = ["mmp", "lp"]\n',
        encoding="utf-8",
    )
    assert main(["sweep", str(path), "--serial", "--out", str(tmp_path / "out")]) == 0
    written = {p.name for p in (tmp_path / "out").iterdir()}
    assert {"summary.csv", "wrong_actions.png", "alignment.png", "cells"} <= written
    assert "learner=lp" in capsys.readouterr().out
    assert main(["sweep", str(path), "--serial", "--num-cpus", "2"]) == 2


def test_active_cells_are_the_experiments_rows_for_their_seed():
    from rewardlearn.active.experiment import alignment_curves

    active = get_experiment("active")
    rows = active.run(0, **check_parameters("active", {"queries": 3}))
    assert [r["step"] for r in rows] == [1, 2, 3]
    assert set(rows[0]) == {"step", "alignment", "policy_loss"}
    small = {"queries": 3, "n_trajectories": 20, "n_pairs": 100, "n_samples": 100}
    driver = active.run(1, **check_parameters("active", {"env": "driver", **small}))
    curves = alignment_curves(["mutual_information"], env="driver", seeds=2, **small)
    assert [r["alignment"] for r in driver] == [r["alignment"] for r in curves if r["seed"] == 1]


def test_serial_posteriors_and_rollouts_equal_the_direct_calls(grid):
    options = np.random.default_rng(0).normal(size=(6, 2, 3))
    answers = rl.feedback.Comparison(options, chosen=np.zeros(6, dtype=int))
    settings = {"n_samples": 60, "n_chains": 2, "burn_in": 20, "thin": 1}
    beliefs = parallel.posteriors(answers, [3, 5], **settings)
    direct = [rl.inference.posterior(answers, rng=seed, **settings) for seed in (3, 5)]
    for belief, expected in zip(beliefs, direct, strict=True):
        np.testing.assert_array_equal(belief.samples, expected.samples)
    pooled = parallel.pooled_samples(beliefs)
    np.testing.assert_array_equal(pooled, np.concatenate([d.samples for d in direct]))
    policy = np.full((grid.n_states, grid.n_actions), 1 / grid.n_actions)
    episodes = parallel.rollouts(grid, policy, [1, 2], episodes=2, horizon=5)
    expected = rl.data.rollouts(grid, policy, 2, 5, rng=2)
    np.testing.assert_array_equal(episodes[3].states, expected[1].states)
    with pytest.raises(ValueError, match="rng"):
        parallel.posteriors(answers, [1], rng=3)
    with pytest.raises(ValueError, match="seeds"):
        parallel.rollouts(grid, policy, [])
    with pytest.raises(ValueError, match="engine"):
        parallel.rollouts(grid, policy, [1], engine="spark")

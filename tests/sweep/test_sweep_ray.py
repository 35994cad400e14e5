"""The Ray runner on a local two-worker instance: workers killed mid-sweep, resumed runs."""

import numpy as np
import pytest
from sweep_helpers import by_cell, small_sweep

import rewardlearn as rl
from rewardlearn.sweep import parallel
from rewardlearn.sweep.config import parse_config
from rewardlearn.sweep.experiments import get_experiment, register_experiment
from rewardlearn.sweep.runner import run_sweep
from rewardlearn.sweep.store import finished_cells, load_results

ray = pytest.importorskip("ray")


@pytest.fixture(scope="module", autouse=True)
def local_ray():
    # a local instance of this process only (Ray gives its node the machine's address,
    # never 127.0.0.1, even when asked: services.resolve_ip_for_localhost)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    yield
    ray.shutdown()


def crashing_irl(marker_folder):
    """The irl experiment, but the worker running cell (mmp, 5x5, seed 1) dies the first time."""
    irl = get_experiment("irl").run

    def run(seed, **parameters):
        import os

        if seed == 1 and parameters["method"] == "mmp" and "5x5" in parameters["env"]:
            try:  # the first attempt only: the marker exists afterwards
                os.close(os.open(os.path.join(marker_folder, "died"), os.O_CREAT | os.O_EXCL))
            except FileExistsError:
                pass
            else:
                os._exit(1)  # the worker process dies without a word, as a crash would
        return irl(seed, **parameters)

    return run


def test_a_killed_worker_is_retried_and_the_rows_equal_the_serial_run(serial_results, tmp_path):
    register_experiment("irl-crash", crashing_irl(str(tmp_path)),
                        get_experiment("irl").parameters)  # fmt: skip
    config = parse_config(small_sweep(tmp_path / "out", "irl-crash"))
    report = run_sweep(config, engine="ray", max_retries=2, store_on="workers")
    assert (tmp_path / "died").exists()  # a worker was killed mid-sweep
    assert report.complete and not report.failed
    assert len(finished_cells(config.out)) == 18
    assert by_cell(load_results(config.out)) == by_cell(serial_results[1])


def test_without_retries_a_rerun_finishes_what_a_dead_worker_left(serial_results, tmp_path):
    register_experiment("irl-crash", crashing_irl(str(tmp_path)),
                        get_experiment("irl").parameters)  # fmt: skip
    config = parse_config(small_sweep(tmp_path / "out", "irl-crash"))
    first = run_sweep(config, engine="ray", max_retries=0, limit=12)
    assert first.ran == 11 and len(first.failed) == 1  # the dead worker's cell
    assert "WorkerCrashedError" in next(iter(first.failed.values()))
    second = run_sweep(config, engine="ray")  # the command run again
    assert (second.skipped, second.ran, second.complete) == (11, 7, True)
    assert by_cell(load_results(config.out)) == by_cell(serial_results[1])


def test_parallel_posteriors_and_rollouts_equal_the_serial_path(grid):
    options = np.random.default_rng(0).normal(size=(6, 2, 3))
    answers = rl.feedback.Comparison(options, chosen=np.zeros(6, dtype=int))
    settings = {"n_samples": 80, "n_chains": 2, "burn_in": 20, "thin": 2}
    seeds = [0, 1, 2, 3]
    serial = parallel.posteriors(answers, seeds, **settings)
    remote = parallel.posteriors(answers, seeds, engine="ray", **settings)
    for a, b in zip(serial, remote, strict=True):
        np.testing.assert_array_equal(a.chains, b.chains)
        np.testing.assert_array_equal(a.log_density, b.log_density)
        assert a.acceptance_rate == b.acceptance_rate
    np.testing.assert_array_equal(parallel.pooled_samples(serial),
                                  parallel.pooled_samples(remote))  # fmt: skip
    policy = np.full((grid.n_states, grid.n_actions), 1 / grid.n_actions)
    here = parallel.rollouts(grid, policy, seeds, horizon=6)
    there = parallel.rollouts(grid, policy, seeds, horizon=6, engine="ray")
    for a, b in zip(here, there, strict=True):
        np.testing.assert_array_equal(a.states, b.states)
        np.testing.assert_array_equal(a.actions, b.actions)


def test_the_command_runs_on_the_ray_instance_and_resumes(tmp_path, capsys):
    from rewardlearn.cli import main

    path = tmp_path / "sweep.toml"
    path.write_text('[sweep]\nexperiment = "teaching"\nseeds = 2\n[grid]\n'
                    'learner = ["mmp", "lp"]\n', encoding="utf-8")  # fmt: skip
    out = str(tmp_path / "out")
    assert main(["sweep", str(path), "--out", out, "--limit", "1"]) == 0
    assert "1 cells run, 0 already done" in capsys.readouterr().out
    assert main(["sweep", str(path), "--out", out]) == 0
    assert "3 cells run, 1 already done" in capsys.readouterr().out
    assert (tmp_path / "out" / "summary.csv").exists()

import sys

import pytest
from sweep_helpers import small_sweep

from rewardlearn.sweep.config import Cell, cell_id, load_config, parse_config
from rewardlearn.sweep.experiments import Parameter, check_parameters, register_experiment
from rewardlearn.sweep.runner import run_sweep
from rewardlearn.sweep.store import write_cell


def test_grid_runs_and_seeds_make_cells(tmp_path):
    document = small_sweep(tmp_path)
    document["runs"] = [{"method": "maxent", "env": "FeatureGrid-8x8-v0"}]
    config = parse_config(document)
    cells = config.cells()
    assert len(cells) == (3 * 2 + 1) * 3
    assert len({cell.id for cell in cells}) == len(cells)
    assert cells[0].parameters == {
        "env": "FeatureGrid-5x5-v0",
        "method": "lp",
        "demos": 1,
        "horizon": 10,
        "beta": 10.0,
    }
    assert config.seeds == (0, 1, 2) and config.out == tmp_path


def test_cell_ids_are_stable_hashes():
    assert cell_id("irl", {"b": 1, "a": "x"}, 3) == cell_id("irl", {"a": "x", "b": 1}, 3)
    assert cell_id("irl", {"a": "x"}, 3) == "5673bc25eed75a10"  # the same on every machine
    assert Cell("irl", {"a": 1}, 0).id != Cell("irl", {"a": 1}, 1).id
    with pytest.raises(TypeError, match="seed"):
        cell_id("irl", {}, 1.0)


@pytest.mark.parametrize(
    ("change", "key"),
    [
        (lambda d: d.update(grd={}), "grd"),
        (lambda d: d["sweep"].update(bogus=1), "sweep.bogus"),
        (lambda d: d["sweep"].pop("experiment"), "sweep.experiment"),
        (lambda d: d["sweep"].update(experiment="nope"), "sweep.experiment"),
        (lambda d: d["sweep"].update(seeds=0), "sweep.seeds"),
        (lambda d: d["sweep"].update(seeds=[1, 1]), "sweep.seeds"),
        (lambda d: d["sweep"].update(seeds=[-1]), "sweep.seeds"),
        (lambda d: d["sweep"].update(out=3), "sweep.out"),
        (lambda d: d["grid"].update(method="lp"), "grid.method"),
        (lambda d: d["grid"].update(method=["lp", "magic"]), "grid.method"),
        (lambda d: d["grid"].update(colour=["red"]), "grid.colour"),
        (lambda d: d["parameters"].update(demos="4"), "parameters.demos"),
        (lambda d: d["parameters"].update(demos=0), "parameters.demos"),
        (lambda d: d["parameters"].update(beta=True), "parameters.beta"),
        (lambda d: d.update(runs=[{"method": "maxent"}, {"env": "Nowhere-v0"}]), "runs[1].env"),
        (lambda d: d.update(runs={"method": "lp"}), "runs"),
        (lambda d: d.update(runs=[{"method": "lp", "env": "LavaWorld-v0"}]), "runs[0]"),
        (lambda d: d.update(parameters=[1]), "parameters"),
    ],
)
def test_faults_name_the_toml_key(tmp_path, change, key):
    document = small_sweep(tmp_path)
    change(document)
    with pytest.raises(ValueError) as error:
        parse_config(document)
    assert str(error.value).startswith(f"{key}:") or str(error.value).startswith(f"{key}."), str(
        error.value
    )


def test_an_experiments_own_check_names_the_key(tmp_path):
    document = {"sweep": {"experiment": "active"}, "grid": {"acquisition": ["bogus"]}}
    with pytest.raises(ValueError, match=r"^grid\.acquisition: unknown 'bogus'"):
        parse_config(document)
    document = {
        "sweep": {"experiment": "active"},
        "parameters": {"query": "state"},
        "grid": {"acquisition": ["mutual_information"]},
    }
    with pytest.raises(ValueError, match=r"^grid\.acquisition: .*cannot choose state"):
        parse_config(document)


def test_load_config_reads_toml(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(
        '[sweep]\nexperiment = "teaching"\nseeds = [4, 9]\n[grid]\nlearner = ["mmp", "lp"]\n',
        encoding="utf-8",
    )
    config = load_config(path, out=tmp_path / "elsewhere")
    assert [c.seed for c in config.cells()] == [4, 9, 4, 9]
    assert config.out == tmp_path / "elsewhere" and config.source["sweep"]["seeds"] == [4, 9]
    path.write_text("[sweep\n", encoding="utf-8")
    with pytest.raises(ValueError, match="not valid TOML"):
        load_config(path)
    with pytest.raises(TypeError, match="path"):
        load_config(3)


def test_public_functions_check_their_arguments(tmp_path):
    config = parse_config(small_sweep(tmp_path))
    with pytest.raises(ValueError, match="engine"):
        run_sweep(config, engine="spark")
    with pytest.raises(ValueError, match="limit"):
        run_sweep(config, limit=-1)
    with pytest.raises(TypeError, match="progress"):
        run_sweep(config, progress=3)
    with pytest.raises(ValueError, match="num_cpus"):
        run_sweep(config, engine="ray", address="auto", num_cpus=2)
    with pytest.raises(TypeError, match="config"):
        run_sweep({"sweep": {}})
    with pytest.raises(TypeError, match="parameters"):
        register_experiment("x", print, {"a": 1})
    with pytest.raises(ValueError, match="name"):
        register_experiment("", print, {})
    with pytest.raises(ValueError, match="parameters: \\['seed'\\]"):
        register_experiment("x", print, {"seed": Parameter(0)})
    with pytest.raises(ValueError, match="demos: expected int"):
        check_parameters("irl", {"demos": 1.5})
    cell = config.cells()[0]
    with pytest.raises(ValueError, match="step"):
        write_cell(tmp_path, cell, [{"step": 1.0}])
    with pytest.raises(ValueError, match="clash"):
        write_cell(tmp_path, cell, [{"step": 1, "seed": 2}])
    with pytest.raises(TypeError, match="rows"):
        write_cell(tmp_path, cell, [])


def test_without_ray_the_ray_runner_says_how_to_install_it(tmp_path, monkeypatch):
    from rewardlearn.cli import main

    monkeypatch.setitem(sys.modules, "ray", None)
    config = parse_config(small_sweep(tmp_path))
    with pytest.raises(ImportError, match=r"pip install 'rewardlearn\[ray\]'"):
        run_sweep(config, engine="ray")
    path = tmp_path / "sweep.toml"
    path.write_text('[sweep]\nexperiment = "irl"\n', encoding="utf-8")
    assert main(["sweep", str(path)]) == 2


def test_a_registered_experiment_is_checked(tmp_path):
    register_experiment(
        "twice",
        lambda seed, *, k: [{"step": 0, "value": 2.0 * k + seed}],
        {"k": Parameter(1, minimum=0)},
    )
    config = parse_config(
        {"sweep": {"experiment": "twice", "seeds": 2, "out": str(tmp_path)}, "grid": {"k": [0, 3]}}
    )
    assert [c.parameters for c in config.cells()] == [{"k": 0}, {"k": 0}, {"k": 3}, {"k": 3}]
    with pytest.raises(ValueError, match=r"grid\.k: expected at least 0"):
        parse_config({"sweep": {"experiment": "twice"}, "grid": {"k": [-1]}})


def test_the_readme_example_is_a_valid_sweep(tmp_path):
    import re
    from pathlib import Path

    readme = Path(__file__).resolve().parents[2] / "README.md"
    section = readme.read_text(encoding="utf-8").split("### Sweeps on a Ray cluster")[1]
    example = re.search(r"```toml\n(.*?)```", section, re.S).group(1)
    path = tmp_path / "irl.toml"
    path.write_text(example, encoding="utf-8")
    config = load_config(path)
    assert len(config.cells()) == 3 * 2 * 3 and config.experiment == "irl"

"""``irl --demos FILE`` learns from a person's demonstrations; rewards saved and judged again."""

import json

import numpy as np
import pytest

from rewardlearn.cli import main


@pytest.fixture(scope="module")
def demos_file(tmp_path_factory):
    """The demos.json `rewardlearn demo` writes, in gridworld with seed 2."""
    folder = tmp_path_factory.mktemp("demo")
    argv = ["demo", "--env", "gridworld", "--seed", "2", "--demos", "6", "--horizon", "8",
            "--out", str(folder)]  # fmt: skip
    assert main(argv) == 0
    return folder / "demos.json"


def _value(out: str, quantity: str) -> str:
    return next(line for line in out.splitlines() if quantity in line).split("│")[-2].strip()


def test_irl_learns_from_a_demos_file_saves_and_evaluates_the_reward(demos_file, tmp_path,
                                                                     capsys):  # fmt: skip
    saved = tmp_path / "rewards" / "maxent.npz"
    argv = ["irl", "--demos", str(demos_file), "--save-reward", str(saved),
            "--out", str(tmp_path / "irl")]  # fmt: skip
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "FeatureGrid-5x5-v0" in out and "(seed 2)" in out  # the file's world
    assert _value(out, "demonstrations from") == "6"
    with np.load(saved, allow_pickle=False) as archive:
        assert str(archive["env"]) == "FeatureGrid-5x5-v0" and int(archive["seed"]) == 2
        assert archive["weights"].shape == (4,) and archive["reward"].shape == (25,)
    assert main(["evaluate", "--reward", str(saved), "--out", str(tmp_path / "evaluate")]) == 0
    again = capsys.readouterr().out
    assert _value(again, "nEVD") == _value(out, "nEVD")
    assert _value(again, "alignment") == _value(out, "alignment")
    assert (tmp_path / "evaluate" / "evaluate.png").exists()


def test_demos_file_faults_are_one_line_errors_naming_the_flag(demos_file, tmp_path, capsys,
                                                               single_line):  # fmt: skip
    missing = tmp_path / "none.json"
    assert main(["irl", "--demos", str(missing)]) == 2
    assert (
        single_line(capsys.readouterr().err) == f"rewardlearn irl: --demos: no such file: {missing}"
    )
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"format": "something else"}))
    assert main(["irl", "--demos", str(other)]) == 2
    assert "--demos:" in single_line(capsys.readouterr().err)
    assert main(["irl", "--demos", str(demos_file), "--env", "FeatureGrid-8x8-v0"]) == 2
    line = single_line(capsys.readouterr().err)
    assert "--env:" in line and "FeatureGrid-5x5-v0" in line
    assert main(["irl", "--demos", str(demos_file), "--save-reward", str(tmp_path / "r.txt")]) == 2
    assert "--save-reward:" in single_line(capsys.readouterr().err)


def test_evaluate_refuses_files_that_are_not_rewards(demos_file, tmp_path, capsys, single_line):
    assert main(["evaluate", "--reward", str(demos_file)]) == 2
    assert "--reward:" in single_line(capsys.readouterr().err)
    assert main(["evaluate", "--reward", str(tmp_path / "none.npz")]) == 2
    assert "--reward: no such file" in single_line(capsys.readouterr().err)
    np.savez(tmp_path / "plain.npz", reward=np.zeros(3))
    assert main(["evaluate", "--reward", str(tmp_path / "plain.npz")]) == 2
    assert "not a reward file" in single_line(capsys.readouterr().err)

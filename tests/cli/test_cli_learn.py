"""``rewardlearn learn``: a warning with the flags to change when the chains have not mixed."""

import numpy as np
import pytest

from rewardlearn.cli import main
from rewardlearn.cli.common import flag_message
from rewardlearn.cli.learning import mixing_warning
from rewardlearn.cli.progress import posterior_steps


def test_unmixed_chains_warn_in_one_line_naming_the_flags(demonstration_answers, tmp_path,
                                                          capsys, single_line):  # fmt: skip
    argv = ["learn", "--feedback", str(demonstration_answers), "--samples", "40",
            "--burn-in", "5", "--chains", "2", "--out", str(tmp_path)]  # fmt: skip
    assert main(argv) == 0  # the file names gridworld: no --env needed
    captured = capsys.readouterr()
    line = single_line(captured.err)  # no progress bar either: stderr is not a terminal
    assert line.startswith("warning: the chains have not mixed")
    for flag in ("--samples (now 40)", "--burn-in (now 5)", "--chains (now 2)", "--thin"):
        assert flag in line
    assert "R-hat" in captured.out and (tmp_path / "marginals.png").exists()


def test_no_warning_for_mixed_chains():
    arguments = type("Options", (), {"samples": 4000, "burn_in": 500, "chains": 4, "thin": 4})
    assert mixing_warning([1.0, 1.005], [900.0, 1200.0], arguments) is None
    assert "R-hat up to 1.43" in mixing_warning([1.43, 1.0], [900.0, 900.0], arguments)
    assert "as low as 7 < 100" in mixing_warning([1.0, 1.0], [7.0, 900.0], arguments)


def test_progress_counts_every_sampler_step():
    from rewardlearn import inference
    from rewardlearn.feedback import Comparison
    from rewardlearn.humans import BoltzmannTeacher

    rng = np.random.default_rng(0)
    answers = BoltzmannTeacher(np.array([0.6, 0.8]), rng=0).answer(
        Comparison(rng.normal(size=(20, 2, 2)))
    )
    steps = []
    settings = {"n_samples": 30, "n_chains": 2, "burn_in": 7, "thin": 2}
    counted = inference.posterior(answers, rng=0, progress=lambda *s: steps.append(s), **settings)
    total = posterior_steps(**settings)
    assert total == 7 + 15 * 2 and steps == [(i + 1, total) for i in range(total)]
    # reporting progress changes no draw
    plain = inference.posterior(answers, rng=0, **settings)
    np.testing.assert_array_equal(counted.samples, plain.samples)
    with pytest.raises(TypeError, match="progress"):
        inference.posterior(answers, rng=0, progress="bar", **settings)


def test_bad_counts_and_missing_files_are_one_line_errors(tmp_path, capsys, single_line):
    missing = tmp_path / "missing.jsonl"
    assert main(["learn", "--feedback", str(missing)]) == 2
    assert single_line(capsys.readouterr().err) == (
        f"rewardlearn learn: --feedback: no such file: {missing}"
    )
    existing = tmp_path / "answers.jsonl"
    existing.write_text("")
    for flag, value in (("--samples", "0"), ("--chains", "0"), ("--burn-in", "-1")):
        assert main(["learn", "--feedback", str(existing), flag, value]) == 2
        assert single_line(capsys.readouterr().err).startswith(f"rewardlearn learn: {flag}:")


@pytest.mark.parametrize(
    "message, expected",
    [
        ("n_samples: expected a positive integer", "--samples: expected a positive integer"),
        ("defaults: query: the driver domain offers", "--query: the driver domain offers"),
        ("id: unknown environment 'X'", "--env: unknown environment 'X'"),
        ("burn_in: expected 0 or more\nsteps", "--burn-in: expected 0 or more steps"),
        ("study: a.toml: missing title", "--study: a.toml: missing title"),
        ("a.toml: not a flag", "a.toml: not a flag"),
    ],
)
def test_internal_argument_names_become_flags(message, expected):
    assert flag_message(ValueError(message)) == expected


def test_a_missing_file_names_the_flag_that_gave_it(tmp_path):
    import argparse

    arguments = argparse.Namespace(demos=tmp_path / "d.json", out=tmp_path)
    error = FileNotFoundError(2, "No such file or directory", str(tmp_path / "d.json"))
    assert flag_message(error, arguments) == f"--demos: no such file: {tmp_path / 'd.json'}"

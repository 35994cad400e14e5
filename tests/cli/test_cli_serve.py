"""``serve`` and ``ask``: busy ports, ``--port 0``, ``--study``, and no stray session stores."""

import re
import socket
import subprocess
import sys
import time
import urllib.request

import pytest

import rewardlearn.web
from rewardlearn.cli import main


@pytest.fixture
def busy_port():
    """A loopback port another socket listens on."""
    with socket.socket() as holder:
        holder.bind(("127.0.0.1", 0))
        holder.listen()
        yield holder.getsockname()[1]


def test_a_busy_port_is_one_line_exit_2_and_no_store(busy_port, tmp_path, capsys, single_line):
    db = tmp_path / "sessions.db"
    assert main(["serve", "--port", str(busy_port), "--db", str(db)]) == 2
    captured = capsys.readouterr()
    line = single_line(captured.err)
    assert f"--port: 127.0.0.1:{busy_port} is already in use" in line and "--port 0" in line
    assert "http://" not in captured.out and not db.exists()


@pytest.mark.parametrize(
    "argv, flag",
    [
        (["serve", "--env", "driver", "--query", "critique"], "--query"),
        (["serve", "--env", "RandomMDP-1000x10-v0"], "--env"),
        (["serve", "--queries", "0"], "--queries"),
        (["serve", "--port", "70000"], "--port"),
        (["ask", "--env", "driver", "--query", "demonstration"], "--query"),
        (["ask", "--session", "no-such-token"], "--db"),
    ],
)
def test_bad_settings_name_the_flag_and_leave_no_store(argv, flag, tmp_path, capsys,
                                                       single_line):  # fmt: skip
    db = tmp_path / "sessions.db"
    assert main([*argv, "--db", str(db)]) == 2
    assert single_line(capsys.readouterr().err).startswith(f"rewardlearn {argv[0]}: {flag}:")
    assert not db.exists()


def test_a_failed_start_removes_the_store_it_made(monkeypatch, tmp_path, capsys, single_line):
    def refuse(*_, **__):
        raise OSError("cannot start")

    monkeypatch.setattr(rewardlearn.web, "serve", refuse)
    db = tmp_path / "sessions.db"
    assert main(["serve", "--port", "0", "--db", str(db)]) == 2
    assert "cannot start" in single_line(capsys.readouterr().err)
    assert not db.exists()


def test_port_0_prints_the_port_it_listens_on(tmp_path):
    process = subprocess.Popen(
        [sys.executable, "-m", "rewardlearn", "serve", "--port", "0", "--db",
         str(tmp_path / "sessions.db")],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    try:
        first = process.stdout.readline()
        port = int(re.search(r"http://127\.0\.0\.1:(\d+)/", first).group(1))
        assert port != 0
        deadline = time.monotonic() + 60
        while True:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/config", timeout=1):
                    break
            except OSError:
                assert process.poll() is None and time.monotonic() < deadline, first
                time.sleep(0.1)
    finally:
        process.kill()
        process.wait(timeout=10)
        process.stdout.close()


STUDY = """
title = "Teach a car to drive"
instructions = "Pick the drive you prefer."
experimenter_key = "a-long-secret-of-at-least-16-characters"
[settings]
env = "driver"
query = "comparison"
queries = 3
"""


def test_study_is_served_with_the_experimenter_page(monkeypatch, tmp_path, capsys):
    pytest.importorskip("rewardlearn.humans.study")
    served = {}

    def record(store, settings, *, host, port, study=None):
        served.update(store=store, port=port, study=study)

    monkeypatch.setattr(rewardlearn.web, "serve", record)
    study = tmp_path / "study.toml"
    study.write_text(STUDY)
    assert main(["serve", "--study", str(study), "--port", "0",
                 "--db", str(tmp_path / "s.db")]) == 0  # fmt: skip
    out = capsys.readouterr().out
    assert served["study"].experimenter_key == "a-long-secret-of-at-least-16-characters"
    port = served["port"]
    assert port != 0 and f"http://127.0.0.1:{port}/ " in out
    assert (f"http://127.0.0.1:{port}/experimenter?key=a-long-secret-of-at-least-16-characters"
            in out)  # fmt: skip


def test_a_bad_study_file_is_one_line_naming_study(tmp_path, capsys, single_line):
    pytest.importorskip("rewardlearn.humans.study")
    db = tmp_path / "s.db"
    study = tmp_path / "study.toml"
    study.write_text('title = "no instructions"\n')
    assert main(["serve", "--study", str(study), "--db", str(db)]) == 2
    assert single_line(capsys.readouterr().err).startswith("rewardlearn serve: --study:")
    assert main(["serve", "--study", str(tmp_path / "none.toml"), "--db", str(db)]) == 2
    assert "--study: no such file" in single_line(capsys.readouterr().err)
    assert not db.exists()

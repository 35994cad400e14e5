"""``rewardlearn serve --workers 2``: two server processes on one store (SQLite or PostgreSQL)."""

import os
import signal
import subprocess
import sys
import time
import urllib.request
from concurrent.futures import ThreadPoolExecutor

import pytest

from rewardlearn.cli import main
from rewardlearn.humans import open_store


def _free_port() -> int:
    import socket

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _children(pid: int) -> list[int]:
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as file:
                    fields = file.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.append(int(entry))
    return found


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_two_server_processes_share_the_port_and_the_store(store_location):
    httpx = pytest.importorskip("httpx")
    port = _free_port()
    server = subprocess.Popen(
        [sys.executable, "-m", "rewardlearn", "serve", "--db", store_location, "--port",
         str(port), "--workers", "2", "--env", "gridworld", "--queries", "3"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 90
        while True:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/config", timeout=1):
                    break
            except OSError:
                assert server.poll() is None and time.monotonic() < deadline
                time.sleep(0.2)
        assert len(_children(server.pid)) >= 2  # uvicorn's supervisor and its two workers
        base = f"http://127.0.0.1:{port}"

        def person(_):
            with httpx.Client(base_url=base, timeout=60) as client:  # a connection each
                token = client.post("/api/sessions", json={}).json()["token"]
                state = client.get(f"/api/sessions/{token}").json()
                while state["query"] is not None:
                    body = {"query_id": state["query"]["id"], "answer": {"choice": 0}}
                    response = client.post(f"/api/sessions/{token}/answers", json=body)
                    assert response.status_code == 200, response.text
                    state = response.json()
                return token

        with ThreadPoolExecutor(6) as pool:
            tokens = list(pool.map(person, range(6)))
    finally:
        server.send_signal(signal.SIGINT)  # the supervisor stops its workers
        try:
            output = server.communicate(timeout=30)[0]
        except subprocess.TimeoutExpired:
            for child in _children(server.pid):
                os.kill(child, signal.SIGKILL)
            server.kill()
            output = server.communicate()[0]
    assert "2 processes" in output, output
    store = open_store(store_location, read_only=True)
    assert sorted(store.sessions()) == sorted(tokens)
    for token in tokens:
        assert [i for i, _, _ in store.answers(token)] == [0, 1, 2]
        assert [i for i, _ in store.queries(token)] == [0, 1, 2]


def test_no_workers_is_a_usage_error(tmp_path, capsys):
    assert main(["serve", "--workers", "0", "--db", str(tmp_path / "s.db")]) == 2
    assert "--workers: expected 1 or more" in capsys.readouterr().err
    assert not (tmp_path / "s.db").exists()


def test_export_and_serve_take_a_postgresql_url(postgres_url, tmp_path, capsys):
    from rewardlearn.humans import SessionManager

    manager = SessionManager(postgres_url, {"env": "gridworld", "queries": 2})
    token = manager.create()
    manager.answer(token, manager.state(token)["query"]["id"], {"choice": 0})
    out = tmp_path / "answers.jsonl"
    assert main(["export", "--db", postgres_url, "--session", token, "--out", str(out)]) == 0
    assert "1 feedback items" in capsys.readouterr().out and out.exists()
    assert main(["export", "--db", postgres_url, "--session", "nope", "--out", str(out)]) == 2
    assert "has no session with this token" in capsys.readouterr().err

"""A study file: its checks, the fixed query kind, participant ids and the experimenter's API."""

import json
import re

import pytest
from fastapi.testclient import TestClient

from rewardlearn.humans.study import Study, load_study
from rewardlearn.web.app import create_app

KEY = "0123456789abcdef-experimenter"
STUDY = f'''
title = "Teach a car to drive"
description = "A robot car is learning how you like it to drive."
instructions = "You will see two drives at a time. Pick the one you prefer."
consent = "I agree to take part."
completion_code = "C0DE42"
redirect_url = "https://example.org/done?code=C0DE42"
experimenter_key = "{KEY}"

[settings]
env = "driver"
query = "comparison"
queries = 3
particles = 50
moves = 2
'''


@pytest.fixture
def study_file(tmp_path):
    path = tmp_path / "study.toml"
    path.write_text(STUDY)
    return path


def test_a_study_file_is_read_and_checked_by_key(tmp_path, study_file):
    study = load_study(study_file)
    assert study.title == "Teach a car to drive" and study.settings["queries"] == 3
    assert study.settings["query"] == "comparison" and study.participant_parameter == "PROLIFIC_PID"
    assert KEY not in json.dumps(study.public()) and KEY not in repr(study)
    bad = tmp_path / "bad.toml"
    head = 'title = "x"\ninstructions = "y"\n'
    cases = {
        'title = "x"\n': "missing instructions, settings",
        head + "settings = 3\n": "settings: expected a",
        head + 'colour = "red"\n[settings]\n': r"unknown key\(s\) \['colour'\]",
        'title = 3\ninstructions = "y"\n[settings]\n': "title: expected non-empty text",
        head + "[settings]\nqueries = 0\n": "settings.queries",
        head + "[settings]\nseed = 1\n": "settings.seed: set per",
        head + 'experimenter_key = "short"\n[settings]\n': "experimenter_key: .*16 characters",
        head + 'redirect_url = "javascript:alert(1)"\n[settings]\n': "redirect_url: .*http",
        'title = "x\n': "not valid TOML",
    }
    for text, message in cases.items():
        bad.write_text(text)
        with pytest.raises(ValueError, match=rf"study: {bad}: {message}|study: {bad} is not valid"):
            load_study(bad)
    with pytest.raises(ValueError, match="study: no such file"):
        load_study(tmp_path / "missing.toml")
    with pytest.raises(TypeError, match="study"):
        load_study(3)
    bad.write_text('title = "x"\ninstructions = "y"\n[settings]\n')
    first, second = load_study(bad), load_study(bad)
    assert len(first.experimenter_key) >= 16 and first.experimenter_key != second.experimenter_key


def _client(tmp_path, study_file) -> TestClient:
    return TestClient(create_app(tmp_path / "sessions.db", study=load_study(study_file)))


def test_the_study_fixes_the_kind_keeps_participant_ids_and_shows_its_texts(tmp_path, study_file):
    client = _client(tmp_path, study_file)
    config = client.get("/api/config").json()
    assert (
        config["query_kinds"] == ["comparison"] and config["study"]["completion_code"] == "C0DE42"
    )
    refused = client.post("/api/sessions", json={"query": "ranking"})
    assert (
        refused.status_code == 422 and "this study asks only comparison" in refused.json()["error"]
    )
    bad_id = client.post("/api/sessions", json={"participant": "x" * 500})
    assert bad_id.status_code == 422 and "participant" in bad_id.json()["error"]
    token = client.post("/api/sessions", json={"participant": "P-1"}).json()["token"]
    other = client.post("/api/sessions", json={}).json()["token"]
    names = {client.get(f"/api/sessions/{t}/feedback.jsonl").headers["content-disposition"]
             for t in (token, other)}  # fmt: skip
    assert len(names) == 2 and all(f"feedback-{t[:8]}.jsonl" in str(names) for t in (token, other))
    with pytest.raises(TypeError, match="study"):
        create_app(tmp_path / "t.db", study={"title": "x"})


def test_undo_over_http_and_the_experimenter_sees_every_answer(tmp_path, study_file):
    client = _client(tmp_path, study_file)
    token = client.post("/api/sessions", json={"participant": "P-1"}).json()["token"]
    state = client.get(f"/api/sessions/{token}").json()
    assert client.post(f"/api/sessions/{token}/undo", json={"query_id": 0}).status_code == 409
    state = client.post(f"/api/sessions/{token}/answers",
                        json={"query_id": 0, "answer": {"choice": 0}}).json()  # fmt: skip
    assert state["can_undo"]
    assert client.post(f"/api/sessions/{token}/undo", json={"query_id": "1"}).status_code == 422
    assert client.post(f"/api/sessions/{token}/undo", json={"id": 1}).status_code == 422
    state = client.post(f"/api/sessions/{token}/undo", json={"query_id": 1}).json()
    assert state["undone"] == 1 and state["answered"] == 0 and state["query"]["id"] == 2
    client.post(f"/api/sessions/{token}/answers", json={"query_id": 2, "answer": {"skip": True}})

    assert client.get("/experimenter").status_code == 200
    for headers in ({}, {"X-Experimenter-Key": "wrong"}):
        for path in ("/api/experimenter/sessions", f"/api/experimenter/sessions/{token}",
                     "/api/experimenter/answers.jsonl"):  # fmt: skip
            reply = client.get(path, headers=headers)
            assert reply.status_code == 403 and token not in reply.text
    key = {"X-Experimenter-Key": KEY}
    sessions = client.get("/api/experimenter/sessions", headers=key).json()["sessions"]
    assert [(s["participant"], s["answered"], s["skipped"], s["undone"]) for s in sessions] == [
        ("P-1", 0, 1, 1)
    ]
    export = client.get("/api/experimenter/answers.jsonl", headers=key).text
    rows = [json.loads(line) for line in export.splitlines()]
    assert [(r["query_id"], r["undone"], r["undo"], r["skip"]) for r in rows] == [
        (0, True, False, False),
        (1, False, True, False),
        (2, False, False, True),
    ]
    assert all(r["participant"] == "P-1" and r["response_seconds"] >= 0 for r in rows)
    detail = client.get(f"/api/experimenter/sessions/{token}", headers=key).json()
    assert detail["answers"] == [{k: v for k, v in r.items() if k not in ("token", "participant")}
                                 for r in rows]  # fmt: skip


def test_a_session_link_that_does_not_exist_gets_a_page_with_a_way_back(tmp_path, study_file):
    reply = _client(tmp_path, study_file).get("/s/not-a-session")
    assert reply.status_code == 404 and reply.headers["content-type"].startswith("text/html")
    assert "not valid" in reply.text and 'href="/"' in reply.text


def test_a_study_without_a_consent_or_code_is_fine(tmp_path):
    path = tmp_path / "plain.toml"
    path.write_text('title = "Plain"\ninstructions = "Answer."\n[settings]\nenv = "gridworld"\n')
    study = load_study(path)
    assert (
        isinstance(study, Study) and study.consent is None and study.settings["env"] == "gridworld"
    )
    config = TestClient(create_app(tmp_path / "s.db", study=study)).get("/api/config").json()
    assert config["study"]["consent"] is None and len(config["query_kinds"]) == 1


def test_the_readme_study_file_loads(tmp_path):
    from pathlib import Path

    readme = (Path(__file__).parents[2] / "README.md").read_text()
    blocks = re.findall(r"```toml\n(.*?)```", readme, flags=re.S)
    (block,) = [text for text in blocks if "[settings]" in text]  # the study, not a sweep
    path = tmp_path / "study.toml"
    path.write_text(block)
    study = load_study(path)
    assert study.settings["skips_count"] is False and study.settings["queries"] == 15

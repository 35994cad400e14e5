import subprocess
import sys

import pytest

from rewardlearn.feedback import load_feedback
from rewardlearn.humans import SessionManager, SessionStore
from rewardlearn.humans.domains import make_domain
from rewardlearn.humans.terminal import parse, render


def rewardlearn(*arguments, stdin=""):
    return subprocess.run(
        [sys.executable, "-m", "rewardlearn", *arguments],
        input=stdin, capture_output=True, text=True, timeout=300,
    )  # fmt: skip


def test_typed_answers_become_the_answers_the_page_sends(tmp_path):
    manager = SessionManager(tmp_path / "s.db", {"env": "gridworld"})
    domain = make_domain("gridworld")
    comparison = manager.state(manager.create())["query"]
    assert parse("a", comparison) == {"choice": 0}
    assert parse(" E ", comparison) == {"choice": "equal"}
    assert parse("s", comparison) == {"skip": True}
    with pytest.raises(ValueError, match="a = A is better"):
        parse("maybe", comparison)
    demo = manager.state(manager.create(query="demonstration"))["query"]
    start, cols = demo["start"], 5
    assert parse("x", demo, domain) == {"path": [start, start]}
    assert parse("d", demo, domain)["path"][1] == start + cols
    with pytest.raises(ValueError, match="u\\(p\\)"):
        parse("q", demo, domain)
    critique = manager.state(manager.create(query="critique"))["query"]
    assert parse("2 3", critique) == {"bad": [1, 2]}
    assert parse("", critique) == {"bad": []}
    estop = manager.state(manager.create(query="estop"))["query"]
    assert parse("", estop) == {"stop": None}
    assert parse("4", estop) == {"stop": 3}
    ranking = SessionManager(tmp_path / "r.db", {"query": "ranking"})
    query = ranking.state(ranking.create())["query"]
    assert parse("3 1 2", query) == {"order": [2, 0, 1]}
    text = render(ranking.state(ranking.create()), make_domain("driver"))
    assert "Rank them" in text and "A (1)" in text and "|" in text  # a sketch of the road


def test_ask_answers_in_the_terminal_and_learn_reads_the_export(tmp_path):
    db, out = tmp_path / "s.db", tmp_path / "answers.jsonl"
    done = rewardlearn(
        "ask", "--db", str(db), "--env", "gridworld", "--query", "demonstration",
        "--queries", "3", "--export", str(out), stdin="zz\nx\nxx\ns\nx\n",
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "not an answer" in done.stdout  # "zz" was refused and asked again
    assert "All questions are answered" in done.stdout
    store = SessionStore(db)
    (token,) = store.sessions()
    answers = [a for _, _, a in store.answers(token)]
    assert answers[2] == {"skip": True} and len(answers[1]["path"]) == 3
    items = load_feedback(out, mdp=make_domain("gridworld").mdp)
    assert len(items) == 3  # the skip is not feedback, and does not use up a question
    learned = rewardlearn("learn", "--feedback", str(out), "--samples", "200",
                          "--out", str(tmp_path / "learn"))  # fmt: skip
    assert learned.returncode == 0, learned.stderr
    assert "colour 0" in learned.stdout  # the environment and names came from the export


def test_ask_resumes_a_session_and_stops_cleanly(tmp_path):
    db = tmp_path / "s.db"
    first = rewardlearn("ask", "--db", str(db), "--queries", "3", stdin="a\n")
    assert first.returncode == 0 and "Resume with" in first.stdout
    (token,) = SessionStore(db).sessions()
    again = rewardlearn("ask", "--db", str(db), "--session", token, stdin="b\ne\n")
    assert again.returncode == 0 and "All questions are answered" in again.stdout
    answers = [a for _, _, a in SessionStore(db).answers(token)]
    assert answers == [{"choice": 0}, {"choice": 1}, {"choice": 2}]
    exported = rewardlearn("export", "--db", str(db), "--session", token,
                           "--out", str(tmp_path / "e.jsonl"))  # fmt: skip
    assert exported.returncode == 0 and "3 feedback items" in exported.stdout
    missing = rewardlearn("export", "--db", str(db), "--session", "nope", "--out", "x.jsonl")
    assert missing.returncode == 2 and "no session" in missing.stderr
    unknown = rewardlearn("ask", "--db", str(db), "--session", "nope")
    assert unknown.returncode == 2 and "no session" in unknown.stderr and not unknown.stdout
    bad = rewardlearn("serve", "--db", str(db), "--env", "driver", "--query", "estop")
    assert bad.returncode == 2 and "offers comparison, choice, ranking" in bad.stderr


def test_ask_takes_u_to_undo_the_last_answer(tmp_path):
    db = tmp_path / "s.db"
    done = rewardlearn(
        "ask", "--db", str(db), "--env", "driver", "--query", "comparison", "--queries", "2",
        stdin="u\na\nu\nb\na\n",
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "nothing to undo" in done.stdout and "undone: here is that question again" in done.stdout
    assert "u undoes your last answer" in done.stdout
    (token,) = SessionStore(db).sessions()
    answers = [a for _, _, a in SessionStore(db).answers(token)]
    assert answers == [{"choice": 0}, {"undo": True}, {"choice": 1}, {"choice": 0}]

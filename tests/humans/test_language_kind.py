"""Language queries: a pair of Driver trajectories, and a typed sentence saying how B should differ.

The tests that encode sentences need the ``language`` extra (sentence-transformers and the
packaged all-MiniLM-L6-v2). They are skipped where it is missing, unless
REWARDLEARN_LANGUAGE_TESTS=required (as in CI), where its absence fails them.
"""

import os
import subprocess
import sys
import time

import numpy as np
import pytest

from rewardlearn.feedback import LanguageComparison
from rewardlearn.humans import InvalidAnswerError, SessionManager
from rewardlearn.humans.domains import make_domain
from rewardlearn.humans.kinds import get_kind
from rewardlearn.humans.kinds.language import language_extra_missing
from rewardlearn.humans.terminal import parse, render

REQUIRED = os.environ.get("REWARDLEARN_LANGUAGE_TESTS") == "required"
SPEED = 1  # the Driver feature (v - 1)^2: a faster car has less of it
HIEROGLYPHS = "𓀀𓀁𓀂"  # every word piece [UNK] to the encoder's tokenizer


@pytest.fixture(scope="module")
def grounding():
    """The Driver domain's grounding with its encoder loaded (once for the module)."""
    missing = language_extra_missing()
    if missing:
        if REQUIRED:
            pytest.fail(f"the language extra is required but {missing} is not installed")
        pytest.skip(f"the language extra is not installed ({', '.join(missing)} missing)")
    import torch

    torch.set_num_threads(1)
    loaded = make_domain("driver").language_grounding
    loaded.vocabulary_directions()
    return loaded


def new_session(path, queries: int = 5, seed: int = 1):
    manager = SessionManager(path, {"queries": queries})
    token = manager.create(query="language", seed=seed)
    return manager, token


def test_offering_the_kind_loads_no_sentence_encoder():
    # asking which kinds each domain offers (and which an acquisition can score) reads
    # whether the domain has a grounding, never the grounding itself
    script = (
        "import sys\n"
        "from rewardlearn.humans.domains import make_domain\n"
        "from rewardlearn.humans.settings import query_kinds\n"
        "kinds = make_domain('driver').query_kinds, query_kinds('driver', 'mutual_information')\n"
        "grid = make_domain('gridworld').query_kinds\n"
        "print(kinds, 'language' in grid, 'torch' in sys.modules,\n"
        "      'sentence_transformers' in sys.modules)\n"
    )
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=120, check=True)  # fmt: skip
    offered = "language" in run.stdout.split(")")[0]
    assert offered == (not language_extra_missing()), run.stdout
    assert run.stdout.strip().endswith("False False False"), run.stdout
    refusal = get_kind("language").acquisition_refusal(
        make_domain("driver"), "volume_removal_rss17", 3
    )
    assert "pairwise" in refusal  # eight alternative sentences, not two options


def test_unusable_sentences_are_refused_before_anything_is_stored(grounding, tmp_path):
    manager, token = new_session(tmp_path / "s.db")
    query = manager.state(token)["query"]
    assert query["kind"] == "language" and len(query["options"]) == 2
    assert query["examples"] and set(query["examples"]) <= set(grounding.vocabulary)
    for bad, reason in [
        ("", "empty"),
        ("   \n\t", "empty"),
        ("x" * 10_000, "at most 1000 characters"),
        (HIEROGLYPHS, "tokenizer knows none"),
        ("\ud800 drive", "valid Unicode"),
        (3, "got int"),
        (None, "got NoneType"),
    ]:
        expected = rf"^answer\.sentence: expected a sentence .*{reason}"
        with pytest.raises(InvalidAnswerError, match=expected):
            manager.answer(token, query["id"], {"sentence": bad})
    with pytest.raises(InvalidAnswerError, match="unexpected field"):
        manager.answer(token, query["id"], {"sentence": "Drive faster.", "choice": 0})
    assert manager.store.answers(token) == []
    assert manager.state(token)["query"]["id"] == query["id"]


def test_a_sentence_is_stored_as_typed_and_reloaded_with_the_same_belief(grounding, tmp_path):
    manager, token = new_session(tmp_path / "s.db")
    query = manager.state(token)["query"]
    state = manager.answer(token, query["id"], {"sentence": "  Drive FASTER, please. \n"})
    state = manager.answer(token, state["query"]["id"], {"skip": True})
    state = manager.answer(
        token, state["query"]["id"], {"sentence": "Keep away from the other car"}
    )
    stored = [answer for _, _, answer in manager.store.answers(token)]
    assert stored == [{"sentence": "Drive FASTER, please."}, {"skip": True},
                      {"sentence": "Keep away from the other car"}]  # fmt: skip
    restarted = SessionManager(tmp_path / "s.db")  # a new process on the same store
    assert [a for _, _, a in restarted.store.answers(token)] == stored
    assert restarted.state(token)["query"]["id"] == state["query"]["id"]
    np.testing.assert_allclose(restarted.belief(token).mean(), manager.belief(token).mean())
    items = restarted.feedback(token)
    assert [type(item) for item in items] == [LanguageComparison, LanguageComparison]
    assert [item.sentences for item in items] == [("Drive FASTER, please.",),
                                                  ("Keep away from the other car",)]  # fmt: skip
    assert all(item.n_choices == len(grounding.vocabulary) for item in items)
    assert '"query": "language"' in restarted.export(token)


def test_drive_faster_moves_the_speed_weight_negative(grounding, tmp_path):
    manager, token = new_session(tmp_path / "s.db", seed=3)
    before = manager.belief(token).mean()[SPEED]
    state = manager.state(token)
    for _ in range(2):
        state = manager.answer(token, state["query"]["id"], {"sentence": "Drive faster."})
    mean = np.asarray(state["estimate"]["mean"])
    assert mean[SPEED] < min(0.0, before - 0.2), (before, mean)
    assert abs(mean[SPEED]) == np.abs(mean).max()  # speed is what the sentences were about


def test_the_terminal_keeps_the_sentence_as_typed(grounding, tmp_path):
    manager, token = new_session(tmp_path / "s.db")
    state = manager.state(token)
    domain = manager.domain(token)
    query = state["query"]
    text = render(state, domain)
    assert "How should B differ from A? Type a sentence." in text and "e.g." in text
    assert parse("  Keep Away from the other car  ", query, domain) == {
        "sentence": "Keep Away from the other car"
    }
    assert parse("S", query, domain) == {"skip": True}
    with pytest.raises(ValueError, match="a sentence saying how B should differ"):
        parse("   ", query, domain)
    state = manager.answer(token, query["id"], parse("Go quicker", query, domain))
    assert manager.store.answers(token)[0][2] == {"sentence": "Go quicker"}


def test_an_answer_is_processed_quickly(grounding, tmp_path):
    # the budget (p95 under 0.1 s) is checked by benchmarks/language_answers.py; here only
    # that nothing is grossly slow on a busy machine
    sentences = ["Drive faster.", "go a bit quicker", "Keep away from the other car.",
                 "stay in your lane", "point straight up the road", "slow down"]  # fmt: skip
    manager, token = new_session(tmp_path / "s.db", queries=30, seed=5)
    state = manager.state(token)
    took = []
    for i in range(30):
        start = time.perf_counter()
        state = manager.answer(token, state["query"]["id"], {"sentence": sentences[i % 6]})
        took.append(time.perf_counter() - start)
    p50, p95 = np.percentile(took, [50, 95])
    print(f"language answer (check, store, update, next query): p50 {p50 * 1e3:.0f} ms, "
          f"p95 {p95 * 1e3:.0f} ms over {len(took)}")  # fmt: skip
    assert state["done"] and p95 < 1.0

"""A person's segment comparisons for PreferenceRL: the HTTP API, durability and arguments.

No browser: the page's API of :class:`rewardlearn.web.PersonTeacher` is driven with httpx
against the teacher's running server, and :class:`rewardlearn.humans.SegmentTeacher` (the
same teacher without a page) through its methods
(tests/web/test_person_teacher_browser.py clicks the page itself).
"""

import json
import re
import sqlite3
import subprocess
import sys
import textwrap
import threading
import time
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

httpx = pytest.importorskip("httpx")
pytest.importorskip("fastapi")
pytest.importorskip("PIL")

from rewardlearn.feedback import Comparison, WeakComparison  # noqa: E402
from rewardlearn.humans import SegmentTeacher, TeacherClosedError  # noqa: E402
from rewardlearn.humans.segment_frames import frame_steps  # noqa: E402
from rewardlearn.rewards import Segments  # noqa: E402
from rewardlearn.web import PersonTeacher  # noqa: E402

STATIC = Path(str(resources.files("rewardlearn.web") / "static"))
PAIRS = np.array([[0, 1], [2, 3], [1, 2]])


def segments(n: int = 4, T: int = 6, *, ended: dict | None = None, frames: bool = True):
    """n segments of T steps whose frames are flat colours (step t of segment i: i*40+t)."""
    valid = np.ones((n, T), bool)
    for i, steps in (ended or {}).items():
        valid[i, steps:] = False
    images = np.zeros((n, T, 8, 12, 3), np.uint8)
    images += (np.arange(n)[:, None] * 40 + np.arange(T)[None, :]).astype(np.uint8)[
        ..., None, None, None
    ]
    obs = np.zeros((n, T, 4))
    return Segments(obs, np.zeros((n, T), int), obs, ~valid, np.ones((n, T)), valid,
                    images if frames else None)  # fmt: skip


def stored(path) -> list:
    """Every stored answer of the file, read by a connection of its own."""
    with sqlite3.connect(path) as db:
        rows = db.execute("SELECT query_id, chosen FROM answers ORDER BY received").fetchall()
    return [(query_id, json.loads(chosen)) for query_id, chosen in rows]


class Asking:
    """``compare_segments`` in a thread, as PreferenceRL's fit calls it."""

    def __init__(self, teacher, batch, pairs, key):
        self.result, self.error = None, None
        self.thread = threading.Thread(target=self._run, args=(teacher, batch, pairs, key))
        self.thread.start()
        deadline = time.monotonic() + 10
        while teacher.state()["waiting"] and self.thread.is_alive():
            assert time.monotonic() < deadline, "the batch was not posed"
            time.sleep(0.01)

    def _run(self, teacher, batch, pairs, key):
        try:
            self.result = teacher.compare_segments(batch, pairs, key=key)
        except BaseException as error:  # handed to the test
            self.error = error

    def join(self):
        self.thread.join(timeout=10)
        assert not self.thread.is_alive()
        return self.result


def post(teacher, key, query_id, answer, **kwargs):
    body = {"key": key, "query_id": query_id, "answer": answer}
    return httpx.post(f"{teacher.url}api/segments/answers", json=body, timeout=10, **kwargs)


def test_each_answer_is_committed_before_the_reply_and_a_reopened_teacher_returns_them(tmp_path):
    path = tmp_path / "rlhf.db"
    batch = segments()
    with PersonTeacher(path, port=0) as teacher:
        asking = Asking(teacher, batch, PAIRS, "round-0000")
        page = httpx.get(f"{teacher.url}api/segments").json()
        assert (page["key"], page["answered"], page["total"], page["query"]["id"]) == (
            "round-0000", 0, 3, 0
        )  # fmt: skip
        assert page["query"]["kind"] == "segment_comparison"
        for query_id, choice in enumerate([1, 0]):
            reply = post(teacher, "round-0000", query_id, {"choice": choice})
            assert reply.status_code == 200, reply.text
            assert reply.json()["answered"] == query_id + 1
            assert stored(path)[-1] == (query_id, {"choice": choice})  # on disk at the reply
    asking.join()  # closed with one pair unanswered
    assert isinstance(asking.error, TeacherClosedError) and "2 of 3" in str(asking.error)
    with PersonTeacher(path, port=0) as teacher:  # the run resumes: only the rest is asked
        asking = Asking(teacher, batch, PAIRS, "round-0000")
        page = teacher.state()
        assert (page["answered"], page["query"]["id"]) == (2, 2)
        assert post(teacher, "round-0000", 2, {"choice": 1}).status_code == 200
        answered = asking.join()
    assert isinstance(answered, Comparison) and answered.chosen.tolist() == [1, 0, 1]
    assert answered.options.shape == (3, 2, 1)
    with SegmentTeacher(path) as teacher:  # asked again: nothing to ask
        again = teacher.compare_segments(batch, PAIRS, key="round-0000")
        assert again.chosen.tolist() == [1, 0, 1] and teacher.state()["waiting"]
    assert [query_id for query_id, _ in stored(path)] == [0, 1, 2]


def test_answers_survive_the_process_being_killed(tmp_path):
    path, ready = tmp_path / "rlhf.db", tmp_path / "url.txt"
    script = textwrap.dedent(f"""
        import numpy as np
        from rewardlearn.web import PersonTeacher
        from rewardlearn.rewards import Segments
        frames = np.zeros((4, 3, 4, 4, 3), np.uint8)
        obs = np.zeros((4, 3, 1))
        batch = Segments(obs, obs, obs, np.zeros((4, 3), bool), frames=frames)
        teacher = PersonTeacher({str(path)!r}, port=0)
        open({str(ready)!r} + ".part", "w").write(teacher.url)
        __import__("os").replace({str(ready)!r} + ".part", {str(ready)!r})
        teacher.compare_segments(batch, np.array([[0, 1], [2, 3]]), key="round-0001")
    """)
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 30
        while not ready.exists():
            assert child.poll() is None and time.monotonic() < deadline, "no server"
            time.sleep(0.05)
        url = ready.read_text()
        while httpx.get(f"{url}api/segments", timeout=5).json()["waiting"]:
            time.sleep(0.02)
        body = {"key": "round-0001", "query_id": 0, "answer": {"choice": 1}}
        assert httpx.post(f"{url}api/segments/answers", json=body).status_code == 200
    finally:
        child.kill()  # no clean shutdown: the answer must already be on disk
        child.wait(timeout=10)
    with SegmentTeacher(path) as teacher:
        frames = np.zeros((4, 3, 4, 4, 3), np.uint8)
        obs = np.zeros((4, 3, 1))
        batch = Segments(obs, obs, obs, np.zeros((4, 3), bool), frames=frames)
        asking = Asking(teacher, batch, np.array([[0, 1], [2, 3]]), "round-0001")
        assert teacher.state()["query"]["id"] == 1  # the killed process's answer is kept
        teacher.answer("round-0001", 1, {"choice": 0})
        assert asking.join().chosen.tolist() == [1, 0]


def test_bad_answers_are_refused_with_a_4xx_that_names_the_fault(tmp_path):
    path = tmp_path / "rlhf.db"
    with PersonTeacher(path, port=0) as teacher:
        asking = Asking(teacher, segments(), PAIRS, "round-0002")
        refusals = [
            (post(teacher, "round-0002", 7, {"choice": 0}), 404, "query_id: batch 'round-0002' "
             "has no pair 7"),
            (post(teacher, "round-0002", -1, {"choice": 0}), 404, "no pair -1"),
            (post(teacher, "round-9999", 0, {"choice": 0}), 404, "key: no batch 'round-9999'"),
            (post(teacher, "round-0002", 0, {"choice": 2}), 422, "answer.choice: expected 0 "
             "(left) or 1 (right), got 2"),
            (post(teacher, "round-0002", 0, {"choice": "equal"}), 422, '"equal" is not offered'),
            (post(teacher, "round-0002", 0, {"choice": True}), 422, "answer.choice"),
            (post(teacher, "round-0002", 0, {"pick": 0}), 422, "answer: unexpected field"),
            (post(teacher, "round-0002", 0, [0]), 422, "answer: expected a JSON object"),
            (post(teacher, "round-0002", "0", {"choice": 0}), 422, "query_id: expected an integer"),
            (post(teacher, "round-0002", 1, {"choice": 0}), 409, "cannot be answered before "
             "query 0"),
            (httpx.post(f"{teacher.url}api/segments/answers", content=b"{}",
                        headers={"Content-Type": "text/plain"}), 415, "Content-Type"),
            (httpx.post(f"{teacher.url}api/segments/answers", content=b"{",
                        headers={"Content-Type": "application/json"}), 400, "not JSON"),
            (httpx.post(f"{teacher.url}api/segments/answers", json={"key": "round-0002"}), 422,
             "expected exactly the fields"),
        ]  # fmt: skip
        for reply, status, message in refusals:
            assert reply.status_code == status, (message, reply.text)
            assert message in reply.json()["error"], (message, reply.text)
        assert stored(path) == []  # nothing refused was stored
        assert post(teacher, "round-0002", 0, {"choice": 0}).status_code == 200
        replayed = post(teacher, "round-0002", 0, {"choice": 1})
        assert replayed.status_code == 409 and "answered already" in replayed.json()["error"]
        assert stored(path) == [(0, {"choice": 0})]  # the replay changed nothing
        for query_id in (1, 2):
            teacher.answer("round-0002", query_id, {"choice": 1})
        asking.join()
        late = post(teacher, "round-0002", 2, {"choice": 0})
        assert late.status_code == 409 and "not being asked now" in late.json()["error"]


def test_ties_are_offered_only_when_asked_for_and_come_back_as_weak_comparisons(tmp_path):
    with SegmentTeacher(tmp_path / "ties.db", ties=True, tie=0.5) as teacher:
        asking = Asking(teacher, segments(), PAIRS[:2], "round-0000")
        assert teacher.state()["query"]["ties"] is True
        teacher.answer("round-0000", 0, {"choice": "equal"})
        teacher.answer("round-0000", 1, {"choice": 0})
        answered = asking.join()
    assert isinstance(answered, WeakComparison)
    assert answered.chosen.tolist() == [2, 0] and answered.tie == 0.5
    with SegmentTeacher(tmp_path / "ties.db") as teacher:  # a tie stored is kept
        again = teacher.compare_segments(segments(), PAIRS[:2], key="round-0000")
        assert isinstance(again, WeakComparison) and again.chosen.tolist() == [2, 0]


def test_the_page_gets_the_valid_steps_and_the_held_frame_subsampled_to_max_frames(tmp_path):
    assert frame_steps(np.ones(6, bool), 50).tolist() == list(range(6))
    assert frame_steps(np.array([1, 1, 1, 0, 0, 0], bool), 50).tolist() == [0, 1, 2, 3]
    assert frame_steps(np.ones(100, bool), 5).tolist() == [0, 25, 50, 74, 99]
    batch = segments(ended={1: 2})
    with PersonTeacher(tmp_path / "frames.db", port=0, max_frames=4) as teacher:
        asking = Asking(teacher, batch, PAIRS[:1], "round-0000")
        query = httpx.get(f"{teacher.url}api/segments").json()["query"]
        left, right = query["options"]
        assert (len(left["frames"]), left["steps"], left["ended"]) == (4, 6, False)
        assert (len(right["frames"]), right["steps"], right["ended"]) == (3, 2, True)
        assert all(re.match(r"^data:image/png;base64,", url) for url in left["frames"])
        assert query["texts"] == ["left: 6 steps", "right: 2 steps, then the episode ended"]
        sizes = len(json.dumps(query))
        assert sizes < 20_000, sizes
        page = httpx.get(teacher.url)
        assert page.status_code == 200 and "segments.js" in page.text
        script = httpx.get(f"{teacher.url}static/kinds/segment_comparison.js")
        assert script.headers["content-type"].startswith("text/javascript")
        teacher.answer("round-0000", 0, {"choice": 0})
        asking.join()
        waiting = httpx.get(f"{teacher.url}api/segments").json()
        assert waiting["waiting"] is True and waiting["query"] is None


def test_compare_segments_checks_its_arguments_by_name(tmp_path):
    with SegmentTeacher(tmp_path / "args.db") as teacher:
        batch = segments()
        for pairs, error, message in [
            (np.array([0, 1]), ValueError, r"pairs: expected an integer array of shape \(m, 2\)"),
            (np.zeros((0, 2), int), ValueError, "pairs: expected .* m >= 1"),
            (np.array([[0, 1, 2]]), ValueError, "pairs: expected"),
            (np.array([[0, 4]]), ValueError, r"pairs: expected indices of the 4 segments in \[0"),
            (np.array([[-1, 0]]), ValueError, "pairs: expected indices"),
            (np.array([[2, 2]]), ValueError, "pairs: row 0 compares segment 2 with itself"),
            (np.array([[0.0, 1.0]]), TypeError, "pairs: expected integer indices"),
        ]:
            with pytest.raises(error, match=message):
                teacher.compare_segments(batch, pairs, key="k")
        with pytest.raises(ValueError, match=r"segments: .*no frames.*render=True"):
            teacher.compare_segments(segments(frames=False), PAIRS, key="k")
        with pytest.raises(TypeError, match=r"segments: expected rewardlearn\.rewards\.Segments"):
            teacher.compare_segments(np.zeros((4, 6)), PAIRS, key="k")
        for key in ("", 3, None):
            with pytest.raises(ValueError, match="key: expected a non-empty batch name"):
                teacher.compare_segments(batch, PAIRS, key=key)
        assert SegmentTeacher.renders is PersonTeacher.renders is True
        assert teacher.state()["waiting"] and not hasattr(teacher, "url")
        with pytest.raises(TeacherClosedError):
            teacher.close()
            teacher.compare_segments(batch, PAIRS, key="k")


def test_a_batch_resumed_with_other_pairs_is_refused(tmp_path):
    path = tmp_path / "other.db"
    with SegmentTeacher(path) as teacher:
        asking = Asking(teacher, segments(), PAIRS, "round-0000")
        teacher.answer("round-0000", 0, {"choice": 1})
    asking.join()
    message = r"pairs: the store .* holds other pairs for batch"
    with SegmentTeacher(path) as teacher, pytest.raises(ValueError, match=message):
        teacher.compare_segments(segments(), PAIRS[::-1], key="round-0000")


def test_settings_are_checked_and_a_busy_port_is_refused_by_name(tmp_path):
    for settings, error, message in [
        ({"ties": 1}, TypeError, "ties: expected True or False"),
        ({"port": 70_000}, ValueError, r"port: expected an integer in \[0, 65535\]"),
        ({"max_frames": 1}, ValueError, "max_frames: expected an integer >= 2"),
        ({"fps": 0}, ValueError, "fps: expected a number > 0"),
        ({"tie": -1.0}, ValueError, "tie: expected a number > 0"),
        ({"host": ""}, ValueError, "host: expected an address"),
    ]:
        with pytest.raises(error, match=message):
            PersonTeacher(tmp_path / "s.db", **settings)
    with pytest.raises(TypeError, match="store: expected a path"):
        PersonTeacher(3)
    with pytest.raises(TypeError, match="store: expected a path"):
        SegmentTeacher(3)
    with pytest.raises(TypeError, match="host"):  # serving is the web layer's
        SegmentTeacher(tmp_path / "s.db", host="127.0.0.1")
    with PersonTeacher(tmp_path / "a.db", port=0) as first:
        port = int(first.url.rsplit(":", 1)[1].strip("/"))
        with pytest.raises(ValueError, match=f"port: {port} is in use"):
            PersonTeacher(tmp_path / "b.db", port=port)
    assert first.url.startswith("http://127.0.0.1:")


def test_the_humans_layer_serves_nothing_and_loads_no_web_module():
    script = textwrap.dedent("""
        import sys
        import rewardlearn.humans
        assert not {"rewardlearn.web", "fastapi", "uvicorn"} & set(sys.modules), "humans"
        from rewardlearn.web import PersonTeacher
        assert issubclass(PersonTeacher, rewardlearn.humans.SegmentTeacher)
        assert not {"fastapi", "uvicorn"} & set(sys.modules), "web"
    """)
    subprocess.run([sys.executable, "-c", script], check=True, timeout=60)


def test_the_page_module_follows_the_query_kinds_contract():
    source = (STATIC / "kinds" / "segment_comparison.js").read_text()
    for export in ("export const prompt", "export const hint", "export function render("):
        assert export in source, export
    assert re.search(r'from "\.\./draw\.js"', source)
    page = (STATIC / "segments.js").read_text()
    assert "import(`./kinds/${name}.js`)" in page  # loaded by the kind's name


@pytest.fixture
def one_torch_thread():
    """Tiny networks on a shared machine: one thread each is many times faster."""
    torch = pytest.importorskip("torch")
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def test_preference_rl_interrupted_mid_batch_resumes_asking_the_person_only_the_rest(
    tmp_path, one_torch_thread
):
    pytest.importorskip("pygame")  # CartPole's frames
    from rewardlearn.algorithms import PreferenceRL

    settings = {
        "n_labels": 6, "n_rounds": 2, "label_schedule": "constant", "total_timesteps": 512,
        "segment_length": 10, "ensemble_size": 2, "n_envs": 2, "reward_steps": 3,
        "learner_kwargs": {"n_steps": 64, "batch_size": 64, "n_epochs": 1}, "random_state": 0,
        "checkpoint_dir": tmp_path / "checkpoint",
    }  # fmt: skip
    path, given, outcome = tmp_path / "rlhf.db", [], {}

    def fit(teacher):
        try:
            outcome["fitted"] = PreferenceRL(**settings).fit("CartPole-v1", teacher=teacher)
        except BaseException as error:  # handed to the test
            outcome["error"] = error

    def answer_pending(teacher, stop_after=None):
        """Answer on the page's API, alternating left and right, until fit ends."""
        deadline = time.monotonic() + 60
        while running.is_alive() and time.monotonic() < deadline:
            state = httpx.get(f"{teacher.url}api/segments", timeout=10).json()
            if state["query"] is None:
                time.sleep(0.02)
                continue
            if stop_after is not None and len(given) == stop_after:
                return state
            choice = len(given) % 2
            assert post(teacher, state["key"], state["query"]["id"], {"choice": choice}).is_success
            given.append((state["key"], state["query"]["id"], choice))
        return None

    with PersonTeacher(path, port=0) as teacher:
        running = threading.Thread(target=fit, args=(teacher,))
        running.start()
        pending = answer_pending(teacher, stop_after=2)  # then the process "dies"
    running.join(timeout=60)
    assert isinstance(outcome.pop("error"), TeacherClosedError)
    assert (pending["key"], pending["answered"], pending["total"]) == ("round-0000", 2, 3)
    with PersonTeacher(path, port=0) as teacher:  # started again on the same files
        running = threading.Thread(target=fit, args=(teacher,))
        running.start()
        first, deadline = teacher.state(), time.monotonic() + 60
        while first["query"] is None and running.is_alive() and time.monotonic() < deadline:
            time.sleep(0.02)
            first = httpx.get(f"{teacher.url}api/segments", timeout=10).json()
        assert (first["key"], first["query"]["id"]) == ("round-0000", 2)  # not asked again
        answer_pending(teacher)
    running.join(timeout=60)
    assert "error" not in outcome, outcome.get("error")
    keys = [(key, query_id) for key, query_id, _ in given]
    assert keys == [("round-0000", i) for i in range(3)] + [("round-0001", i) for i in range(3)]
    chosen = [choice for *_, choice in given]
    assert outcome["fitted"].labels_.feedback.chosen.tolist() == chosen
    assert [answer["choice"] for _, answer in stored(path)] == chosen

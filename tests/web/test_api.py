import numpy as np
import pytest

pytest.importorskip("fastapi")
pytest.importorskip("httpx")
from fastapi.testclient import TestClient

from rewardlearn.feedback import (
    Choice,
    Critique,
    Demonstration,
    EStop,
    Ranking,
    Rating,
    WeakComparison,
    load_feedback,
)
from rewardlearn.humans import BoltzmannTeacher, SessionStore
from rewardlearn.humans.domains import make_domain
from rewardlearn.humans.kinds.language import language_extra_missing
from rewardlearn.web import MAX_BODY_BYTES, create_app


def client_for(path, **settings):
    return TestClient(create_app(path, {"queries": 6, **settings}))


def start(client, query=None):
    response = client.post("/api/sessions", json={} if query is None else {"query": query})
    assert response.status_code == 201, response.text
    token = response.json()["token"]
    return token, client.get(f"/api/sessions/{token}").json()


def a_path(domain, start, steps=3):
    path = [start]
    for _ in range(steps):
        path.append(max(domain.neighbours(path[-1])))  # some neighbour, staying allowed
    return path


def test_pages_and_static_files_are_served(tmp_path):
    client = client_for(tmp_path / "s.db")
    page = client.get("/")
    assert page.status_code == 200 and "rewardlearn" in page.text
    assert "nosniff" in page.headers["x-content-type-options"]
    token, _ = start(client)
    assert client.get(f"/s/{token}").status_code == 200
    assert client.get("/static/session.js").status_code == 200
    for script in ("session.js", "draw.js", "kinds/comparison.js", "kinds/demonstration.js"):
        served = client.get(f"/static/{script}")  # ES modules run only when served as JS
        assert served.status_code == 200, script
        assert served.headers["content-type"].startswith("text/javascript"), script
    language = [] if language_extra_missing() else ["language"]  # needs the language extra
    assert client.get("/api/config").json()["query_kinds"] == [
        "comparison", "choice", "ranking", "rating", *language
    ]  # fmt: skip
    assert client.get(f"/api/sessions/{token}").headers["cache-control"] == "no-store"


@pytest.mark.parametrize(
    ("env", "kind", "answers", "feedback_type"),
    [
        ("driver", "comparison", [{"choice": 0}, {"choice": 1}, {"choice": "equal"}],
         WeakComparison),
        ("driver", "choice", [{"choice": 2}, {"choice": 0}], Choice),
        ("driver", "ranking", [{"order": [2, 0, 1]}, {"order": [1]}], Ranking),
        ("driver", "rating", [{"rating": 1}, {"rating": 5}, {"rating": 3}], Rating),
        ("gridworld", "comparison", [{"choice": 1}], WeakComparison),
        ("gridworld", "critique", [{"bad": [0, 2]}, {"bad": []}], Critique),
        ("gridworld", "estop", [{"stop": 3}, {"stop": None}], EStop),
        ("gridworld", "demonstration", ["path", "path"], Demonstration),
    ],
)  # fmt: skip
def test_every_query_kind_is_answered_stored_and_exported(
    tmp_path, env, kind, answers, feedback_type
):
    client = client_for(tmp_path / "s.db", env=env)
    token, state = start(client, kind)
    assert state["query"]["kind"] == kind and state["answered"] == 0
    domain = make_domain(env)
    for number, answer in enumerate(answers, start=1):
        if answer == "path":
            answer = {"path": a_path(domain, state["query"]["start"])}
        response = client.post(
            f"/api/sessions/{token}/answers",
            json={"query_id": state["query"]["id"], "answer": answer},
        )
        assert response.status_code == 200, response.text
        state = response.json()
        assert state["answered"] == number
        assert state["query"]["id"] == number
    skipped = client.post(
        f"/api/sessions/{token}/answers",
        json={"query_id": state["query"]["id"], "answer": {"skip": True}},
    ).json()
    assert skipped["skipped"] == 1 and skipped["answered"] == len(answers)
    export = client.get(f"/api/sessions/{token}/feedback.jsonl")
    assert export.status_code == 200
    assert "attachment" in export.headers["content-disposition"]
    saved = tmp_path / "feedback.jsonl"
    saved.write_text(export.text)
    items = load_feedback(saved, mdp=getattr(domain, "mdp", None))
    assert len(items) == len(answers)  # skips are not feedback
    assert all(type(item) is feedback_type for item in items)
    mean = np.asarray(skipped["estimate"]["mean"])
    assert mean.shape == (len(domain.feature_names),) and np.isfinite(mean).all()
    low, high = np.asarray(skipped["estimate"]["low"]), np.asarray(skipped["estimate"]["high"])
    assert np.all(low <= mean + 1e-12) and np.all(mean <= high + 1e-12)


def test_bad_requests_get_a_4xx_with_a_message_and_change_nothing(tmp_path):
    client = client_for(tmp_path / "s.db")
    token, state = start(client)
    query_id = state["query"]["id"]
    url = f"/api/sessions/{token}/answers"

    def refused(status, message, **request):
        response = client.post(url, **request)
        assert response.status_code == status, response.text
        assert message in response.json()["error"]

    refused(400, "not JSON", content=b"{not json", headers={"content-type": "application/json"})
    refused(400, "expected a JSON object", json=[1, 2])
    refused(400, "empty body", content=b"", headers={"content-type": "application/json"})
    refused(415, "Content-Type: application/json", content=b'{"query_id": 0}')
    refused(400, "not JSON", content=b"[" * 30_000, headers={"content-type": "application/json"})
    refused(400, "not JSON", content=b'{"query_id": ' + b"9" * 5000 + b"}",
            headers={"content-type": "application/json"})  # fmt: skip
    refused(404, "no query", json={"query_id": 2**63, "answer": {"choice": 0}})
    refused(404, "no query", json={"query_id": -(2**70), "answer": {"choice": 0}})

    def chunks():
        for _ in range(100):
            yield b" " * 1000

    refused(413, "larger than", content=chunks(), headers={"content-type": "application/json"})
    refused(422, "missing ['answer']", json={"query_id": query_id})
    refused(422, "unexpected ['extra']", json={"query_id": query_id, "answer": {}, "extra": 1})
    refused(422, "query_id: expected an integer", json={"query_id": "0", "answer": {"choice": 0}})
    refused(404, "no query 99", json={"query_id": 99, "answer": {"choice": 0}})
    refused(422, "answer.choice", json={"query_id": query_id, "answer": {"choice": 5}})
    refused(422, "answer.choice", json={"query_id": query_id, "answer": {"choice": True}})
    refused(422, "unexpected field(s) ['order']",
            json={"query_id": query_id, "answer": {"order": [0, 1]}})  # fmt: skip
    refused(422, "expected a JSON object", json={"query_id": query_id, "answer": 0})
    refused(422, "answer.skip", json={"query_id": query_id, "answer": {"skip": False}})
    refused(413, "larger than", content=b" " * (MAX_BODY_BYTES + 1))
    assert client.get(f"/api/sessions/{token}").json() == state  # nothing changed
    ok = client.post(url, json={"query_id": query_id, "answer": {"choice": 1}})
    assert ok.status_code == 200
    refused(409, "already answered", json={"query_id": query_id, "answer": {"choice": 0}})
    store = SessionStore(tmp_path / "s.db")
    assert [a for _, _, a in store.answers(token)] == [{"choice": 1}]  # the replay changed nothing
    assert "error" in client.get("/no/such/page").json()
    assert client.put(f"/api/sessions/{token}").status_code == 405
    for path in ("/api/sessions/nope", "/api/sessions/nope/domain",
                 "/api/sessions/nope/feedback.jsonl"):  # fmt: skip
        response = client.get(path)
        assert response.status_code == 404 and "no session" in response.json()["error"]
    assert (
        client.post("/api/sessions/nope/answers", json={"query_id": 0, "answer": {}}).status_code
        == 404
    )
    refused_session = client.post("/api/sessions", json={"query": "demonstration"})
    assert refused_session.status_code == 422  # the Driver task has no demonstrations
    assert client.post("/api/sessions", json={"env": "x"}).status_code == 422


def test_requests_cannot_reach_files_outside_the_store(tmp_path):
    client = client_for(tmp_path / "s.db")
    for path in ("/static/../../../../etc/passwd", "/static/%2e%2e/%2e%2e/etc/passwd",
                 "/static/..%2f..%2fapp.py", "/static//etc/passwd"):  # fmt: skip
        response = client.get(path)
        assert response.status_code == 404, path
        assert "root:" not in response.text


def test_demonstrations_must_be_connected_paths_from_the_start(tmp_path):
    client = client_for(tmp_path / "s.db", env="gridworld", query="demonstration")
    token, state = start(client)
    query = state["query"]
    domain = make_domain("gridworld")
    far = next(c for c in range(domain.mdp.n_states)
               if c not in domain.neighbours(query["start"]))  # fmt: skip
    url = f"/api/sessions/{token}/answers"
    for path, message in (
        ([query["start"], far], "not a neighbour"),
        ([far, query["start"]], f"must start at cell {query['start']}"),
        ([query["start"]], "2 to"),
        ([query["start"], 10_000], "answer.path"),
        (a_path(domain, query["start"], query["horizon"] + 1), "2 to"),
    ):
        response = client.post(url, json={"query_id": query["id"], "answer": {"path": path}})
        assert response.status_code == 422 and message in response.json()["error"]
    assert client.get(f"/api/sessions/{token}").json()["answered"] == 0


def test_a_restarted_server_resumes_with_the_same_query_and_belief(tmp_path):
    path = tmp_path / "s.db"
    client = client_for(path)
    token, state = start(client)
    for choice in (0, 1, "equal"):
        state = client.post(
            f"/api/sessions/{token}/answers",
            json={"query_id": state["query"]["id"], "answer": {"choice": choice}},
        ).json()
    restarted = client_for(path)  # a new app and store over the same file
    resumed = restarted.get(f"/api/sessions/{token}").json()
    assert resumed == state  # same pending query, same estimate to the last digit
    before = client.app.state.manager.belief(token).samples
    after = restarted.app.state.manager.belief(token).samples
    np.testing.assert_array_equal(before, after)


def test_a_simulated_person_teaches_the_planted_weights_through_the_api(tmp_path):
    rng = np.random.default_rng(4)
    truth = rng.normal(size=4)
    truth /= np.linalg.norm(truth)
    teacher = BoltzmannTeacher(truth, beta=4.0, rng=5)  # a fairly consistent person
    client = client_for(tmp_path / "s.db", queries=25, beta=4.0)
    token, state = start(client)
    while state["query"] is not None:
        stored = client.app.state.manager.store.query(token, state["query"]["id"])
        features = np.asarray(stored["features"])  # what the person was shown
        answer = int(teacher.answer(WeakComparison(features[None], tie=0.5)).chosen[0])
        choice = "equal" if answer == 2 else answer
        state = client.post(
            f"/api/sessions/{token}/answers",
            json={"query_id": state["query"]["id"], "answer": {"choice": choice}},
        ).json()
    assert state["done"] and state["answered"] == 25
    samples = client.app.state.manager.belief(token).samples
    alignment = float(np.mean(samples @ truth / np.linalg.norm(samples, axis=1)))
    assert alignment > 0.9, alignment  # 0.97 on average over seeds; random queries: 0.82


def test_gymnasium_tasks_are_shown_as_rendered_frames(tmp_path):
    pytest.importorskip("pygame")
    import base64
    import io

    from PIL import Image

    client = client_for(tmp_path / "s.db", env="mountain_car")
    token, state = start(client)
    frames = state["query"]["options"][0]["frames"]
    assert len(frames) > 5 and all(f.startswith("data:image/png;base64,") for f in frames)
    image = np.asarray(Image.open(io.BytesIO(base64.b64decode(frames[0].split(",", 1)[1]))))
    assert image.ndim == 3 and len(np.unique(image.reshape(-1, image.shape[-1]), axis=0)) > 2
    assert client.get(f"/api/sessions/{token}/domain").json()["kind"] == "frames"


def test_only_the_query_kinds_an_acquisition_can_score_are_offered(tmp_path):
    client = client_for(tmp_path / "s.db", acquisition="volume_removal_rss17")
    # ratings have one option each, which the pairwise formula cannot compare
    assert client.get("/api/config").json()["query_kinds"] == ["comparison"]
    refused = client.post("/api/sessions", json={"query": "ranking"})
    assert refused.status_code == 422 and "expected one of comparison" in refused.json()["error"]
    with pytest.raises(ValueError, match="pairwise"):
        create_app(tmp_path / "t.db", {"acquisition": "volume_removal_rss17", "query": "choice"})


def test_a_loopback_server_refuses_other_host_names(tmp_path):
    app = create_app(tmp_path / "s.db", allowed_hosts=["127.0.0.1", "localhost"])
    client = TestClient(app, base_url="http://127.0.0.1:8000")
    assert client.get("/api/config").status_code == 200
    rebound = client.get("/api/config", headers={"host": "attacker.example:8000"})
    assert rebound.status_code == 400

"""A person's session in a real browser (Debian's chromium, driven by Playwright).

Skipped where chromium or Playwright is missing, unless REWARDLEARN_BROWSER_TESTS=required
(as in CI), where their absence fails the test.
"""

import io
import os
import re
import shutil

import numpy as np
import pytest
from servers import free_port, start_server, stop_server

from rewardlearn.humans import SessionStore

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
REQUIRED = os.environ.get("REWARDLEARN_BROWSER_TESTS") == "required"


def _browser_or_skip():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        if REQUIRED:
            raise
        pytest.skip("playwright is not installed")
    if not os.path.exists(CHROMIUM):
        if REQUIRED:
            pytest.fail(f"chromium is required but missing at {CHROMIUM}")
        pytest.skip("chromium is not installed (apt-get install chromium)")
    return sync_playwright


@pytest.fixture
def browser():
    sync_playwright = _browser_or_skip()
    with sync_playwright() as playwright:
        launched = playwright.chromium.launch(
            executable_path=CHROMIUM,
            args=["--no-sandbox", "--disable-gpu", "--disable-background-networking"],
        )
        yield launched
        launched.close()


def wait_for_answers(page, n: int) -> None:
    from playwright.sync_api import expect

    expect(page.locator("#progress")).to_have_text(re.compile(f"^{n} answered"), timeout=20_000)


def query_id(page) -> int:
    return int(page.get_attribute("#query", "data-query-id"))


def not_blank(png: bytes) -> tuple[int, float]:
    from PIL import Image

    pixels = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).reshape(-1, 3)
    return len(np.unique(pixels, axis=0)), float(pixels.std())


def test_a_whole_session_survives_a_server_crash(browser, tmp_path):
    db, port = tmp_path / "sessions.db", free_port()
    settings = ("--env", "driver", "--query", "comparison", "--queries", "8")
    server = start_server(db, port, *settings)
    try:
        page = browser.new_page(viewport={"width": 1200, "height": 800})
        errors = []
        page.on("pageerror", lambda error: errors.append(str(error)))
        page.goto(f"http://127.0.0.1:{port}/")
        page.click("#start")
        page.wait_for_selector("[data-answer='0']")
        token = page.url.rsplit("/", 1)[1]
        page.wait_for_timeout(500)  # let the animations draw
        shot = page.screenshot()
        colours, spread = not_blank(shot)
        assert colours > 50 and spread > 20, (colours, spread)
        canvas = page.locator("canvas.driver").first.screenshot()
        assert not_blank(canvas)[0] > 5  # the road, the lanes and the cars are drawn

        page.click("[data-answer='0']")  # A, by mouse
        wait_for_answers(page, 1)
        page.keyboard.press("ArrowRight")  # highlight B ...
        page.keyboard.press(" ")  # ... and give it
        wait_for_answers(page, 2)
        page.click("[data-answer='equal']")
        wait_for_answers(page, 3)
        pending = query_id(page)

        stop_server(server)  # killed mid-session, with a query on screen
        page.keyboard.press("ArrowDown")  # "about equal", typed while the server is down
        from playwright.sync_api import expect

        expect(page.locator("#status")).to_contain_text("kept", timeout=10_000)
        server = start_server(db, port, *settings)  # the page's retry now gets through
        wait_for_answers(page, 4)
        assert query_id(page) == pending + 1
        page.keyboard.press("ArrowLeft")
        page.keyboard.press("ArrowLeft")
        page.keyboard.press("Enter")  # A, by keyboard
        wait_for_answers(page, 5)
        resumed_at = query_id(page)

        page.reload()  # a fresh page resumes where the session is
        wait_for_answers(page, 5)
        assert query_id(page) == resumed_at
        assert errors == []
    finally:
        stop_server(server)
    store = SessionStore(db)
    assert [a for _, _, a in store.answers(token)] == [
        {"choice": 0}, {"choice": 1}, {"choice": 2}, {"choice": 2}, {"choice": 0}
    ]  # every answer, once, in order  # fmt: skip
    assert store.next_query(token) == resumed_at


def test_grid_queries_are_answered_by_clicks_and_keys(browser, tmp_path):
    db, port = tmp_path / "sessions.db", free_port()
    server = start_server(db, port, "--env", "gridworld", "--queries", "4")
    try:
        page = browser.new_page(viewport={"width": 1200, "height": 800})
        page.goto(f"http://127.0.0.1:{port}/")
        page.select_option("#query-kind", "demonstration")
        page.click("#start")
        page.wait_for_selector("svg.grid")
        token = page.url.rsplit("/", 1)[1]
        store = SessionStore(db)
        start = store.query(token, 0)["start"]
        cols = 5
        target = start + 1 if start % cols < cols - 1 else start - 1
        page.click(f"svg.grid rect[data-cell='{target}']")  # a click extends the path
        page.keyboard.press(" ")  # stay put for a step
        page.keyboard.press("Enter")
        wait_for_answers(page, 1)
        assert store.answers(token)[0][2] == {"path": [start, target, target]}
        shot = page.screenshot()
        assert not_blank(shot)[0] > 50
    finally:
        stop_server(server)


def test_rankings_critiques_and_e_stops_by_keyboard(browser, tmp_path):
    db, port = tmp_path / "sessions.db", free_port()
    server = start_server(db, port, "--env", "gridworld", "--queries", "3")
    store = SessionStore(db)
    try:
        page = browser.new_page(viewport={"width": 1200, "height": 900})
        expected = {}
        for kind, keys, answer in (
            ("ranking", ["3", "1", "Enter"], {"order": [2, 0, 1]}),  # the last place is implied
            ("critique", ["ArrowRight", " ", "ArrowRight", "ArrowRight", " ", "Enter"],
             {"bad": [1, 3]}),
            ("estop", [" "], None),  # stopped wherever the playback was
        ):  # fmt: skip
            page.goto(f"http://127.0.0.1:{port}/")
            page.select_option("#query-kind", kind)
            page.click("#start")
            page.wait_for_selector("#controls button")
            token = page.url.rsplit("/", 1)[1]
            if kind == "estop":
                page.wait_for_timeout(1200)  # let the robot take a couple of steps
            for key in keys:
                page.keyboard.press(key)
            wait_for_answers(page, 1)
            expected[token] = answer
    finally:
        stop_server(server)
    for token, answer in expected.items():
        (stored,) = [a for _, _, a in store.answers(token)]
        if answer is None:
            assert stored["stop"] is not None and stored["stop"] >= 1
        else:
            assert stored == answer


def test_a_held_key_answers_once_and_a_reload_keeps_an_unsent_answer(browser, tmp_path):
    db, port = tmp_path / "sessions.db", free_port()
    settings = ("--env", "driver", "--queries", "6")
    server = start_server(db, port, *settings)
    try:
        page = browser.new_page()
        page.goto(f"http://127.0.0.1:{port}/")
        page.click("#start")
        page.wait_for_selector("[data-answer='0']")
        token = page.url.rsplit("/", 1)[1]
        page.keyboard.down("ArrowDown")  # "about equal" ...
        wait_for_answers(page, 1)
        for _ in range(3):
            page.keyboard.down("ArrowDown")  # ... held: the browser repeats the key
        page.keyboard.up("ArrowDown")
        page.wait_for_timeout(1500)
        wait_for_answers(page, 1)

        stop_server(server)
        page.click("[data-answer='1']")  # answered while the server is down ...
        from playwright.sync_api import expect

        expect(page.locator("#status")).to_contain_text("kept", timeout=10_000)
        address = page.url
        page.goto("about:blank")  # ... and the page left before it got through
        server = start_server(db, port, *settings)
        page.goto(address)  # back later: the page sends what it kept
        wait_for_answers(page, 2)
    finally:
        stop_server(server)
    assert [a for _, _, a in SessionStore(db).answers(token)] == [{"choice": 2}, {"choice": 1}]


def test_an_answer_the_store_could_not_take_is_kept_and_sent_again(browser, tmp_path):
    db, port = tmp_path / "sessions.db", free_port()
    server = start_server(db, port, "--env", "driver", "--queries", "4")
    refused = []

    def busy_once(route):  # the server's reply to a full disk or a held lock
        if refused:
            route.continue_()
            return
        refused.append(route.request.post_data)
        body = '{"error": "the answer could not be saved yet; it will be sent again"}'
        route.fulfill(status=503, headers={"Retry-After": "2"}, content_type="application/json",
                      body=body)  # fmt: skip

    try:
        page = browser.new_page()
        page.route("**/api/sessions/*/answers", busy_once)
        page.goto(f"http://127.0.0.1:{port}/")
        page.click("#start")
        page.wait_for_selector("[data-answer='1']")
        token = page.url.rsplit("/", 1)[1]
        page.click("[data-answer='1']")
        from playwright.sync_api import expect

        expect(page.locator("#status")).to_contain_text("kept", timeout=10_000)
        wait_for_answers(page, 1)
    finally:
        stop_server(server)
    assert len(refused) == 1
    assert [a for _, _, a in SessionStore(db).answers(token)] == [{"choice": 1}]


def test_a_rating_is_given_by_a_number_key_and_stored(browser, tmp_path):
    db, port = tmp_path / "sessions.db", free_port()
    server = start_server(db, port, "--env", "driver", "--query", "rating", "--queries", "3")
    try:
        page = browser.new_page(viewport={"width": 1200, "height": 800})
        errors = []
        page.on("pageerror", lambda error: errors.append(str(error)))
        page.goto(f"http://127.0.0.1:{port}/")
        page.click("#start")
        page.wait_for_selector("[data-answer='5']")
        token = page.url.rsplit("/", 1)[1]
        assert page.locator("[data-answer]").count() == 6  # five scores and a skip
        page.keyboard.press("4")
        wait_for_answers(page, 1)
        page.click("[data-answer='1']")
        wait_for_answers(page, 2)
        assert errors == []
    finally:
        stop_server(server)
    answers = [a for _, _, a in SessionStore(db).answers(token)]
    assert answers == [{"rating": 4}, {"rating": 1}]

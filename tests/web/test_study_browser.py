"""A study run in the browser: instructions and consent, a fixed kind, undo, the end, the
experimenter's page. Chromium headless, driven by Playwright (see test_browser.py)."""

import json
import re
from pathlib import Path

import pytest
from servers import free_port, start_server, stop_server
from test_browser import browser, wait_for_answers  # noqa: F401 - the fixture
from test_study import KEY, STUDY

from rewardlearn.humans import SessionStore


@pytest.fixture
def study_server(tmp_path):
    path = tmp_path / "study.toml"
    path.write_text(STUDY)
    db, port = tmp_path / "sessions.db", free_port()
    server = start_server(db, port, "--study", str(path))
    yield f"http://127.0.0.1:{port}", db, server
    stop_server(server)


def test_a_participant_runs_a_study_with_an_undo_and_the_experimenter_sees_it(
    browser,  # noqa: F811 - the fixture
    study_server,
):
    from playwright.sync_api import expect

    url, db, _ = study_server
    page = browser.new_page(viewport={"width": 1280, "height": 800})
    errors = []
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.goto(f"{url}/?PROLIFIC_PID=participant-7")
    expect(page.locator("#heading")).to_have_text("Teach a car to drive")
    expect(page.locator("#instructions")).to_contain_text("Pick the one you prefer")
    assert not page.locator("#query-kind").is_visible()  # the study fixes the kind
    expect(page.locator("#start")).to_be_disabled()  # until the consent is given
    page.check("#agree")
    page.click("#start")
    page.wait_for_selector("[data-answer='0']")
    token = page.url.rsplit("/", 1)[1]
    assert SessionStore(db).settings(token)["participant"] == "participant-7"
    assert page.locator("#undo").count() == 0  # nothing to undo yet
    first = page.locator("#stage").inner_text()
    page.click("[data-answer='0']")
    wait_for_answers(page, 1)
    page.click("#undo")
    wait_for_answers(page, 0)
    expect(page.locator("#status")).to_contain_text("undone")
    assert page.locator("#stage").inner_text() == first  # the same question again
    for answer in ("1", "0", "1"):
        page.click(f"[data-answer='{answer}']")
    expect(page.locator("#prompt")).to_have_text("Thank you, that is everything.")
    expect(page.locator("#completion-code")).to_have_text("C0DE42")
    assert errors == []

    experimenter = browser.new_page(viewport={"width": 1280, "height": 800})
    experimenter.goto(f"{url}/experimenter?key={KEY}")
    expect(experimenter.locator("#summary")).to_have_text("1 session, 1 finished.")
    assert "key=" not in experimenter.url  # taken out of the address bar
    row = experimenter.locator("#sessions tbody tr").first
    expect(row).to_contain_text("participant-7")
    expect(row).to_contain_text("3 of 3")
    row.locator("button").click()
    expect(experimenter.locator("#answers tbody tr")).to_have_count(5)
    expect(experimenter.locator("#answers tbody")).to_contain_text("undone")
    with experimenter.expect_download() as download:
        experimenter.click("#export")
    text = Path(download.value.path()).read_text()
    lines = [json.loads(line) for line in text.splitlines()]
    assert [line["undone"] for line in lines] == [True, False, False, False, False]
    assert [line["undo"] for line in lines] == [False, True, False, False, False]

    wrong = browser.new_page()
    wrong.goto(f"{url}/experimenter?key=wrong")
    expect(wrong.locator("#error")).to_contain_text("missing or wrong")
    missing = browser.new_page()
    missing.goto(f"{url}/s/not-a-session")
    expect(missing.locator("h2")).to_have_text(re.compile("not valid"))
    missing.click("text=Go to the start page")
    expect(missing.locator("#heading")).to_have_text("Teach a car to drive")


@pytest.mark.parametrize("viewport", [(1280, 800), (390, 844)], ids=["desktop", "phone"])
def test_study_pages_have_no_serious_accessibility_violations(
    browser,  # noqa: F811 - the fixture
    study_server,
    viewport,
):
    from playwright.sync_api import expect
    from test_accessibility import serious_violations

    url, _, _ = study_server
    width, height = viewport
    page = browser.new_page(viewport={"width": width, "height": height})
    page.goto(f"{url}/?PROLIFIC_PID=p")
    expect(page.locator("#instructions")).to_be_visible()
    found = {"start": serious_violations(page)}
    page.check("#agree")
    page.click("#start")
    page.wait_for_selector("[data-answer='0']")
    page.click("[data-answer='0']")
    page.wait_for_selector("#undo")
    found["session with undo"] = serious_violations(page)
    page.goto(f"{url}/experimenter?key={KEY}")
    page.locator("#sessions tbody button").first.click()
    expect(page.locator("#detail")).to_be_visible()
    found["experimenter"] = serious_violations(page)
    assert page.evaluate("document.documentElement.scrollWidth <= window.innerWidth")
    page.goto(f"{url}/s/not-a-session")
    found["missing"] = serious_violations(page)
    assert found == {name: [] for name in found}

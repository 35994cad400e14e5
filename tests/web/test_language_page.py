"""A language session in a real browser: both drives play, the person types a sentence.

Skipped where chromium or Playwright is missing (unless REWARDLEARN_BROWSER_TESTS=required),
or where the ``language`` extra is (unless REWARDLEARN_LANGUAGE_TESTS=required).
"""

import importlib.util
import os

import pytest
import test_browser
from servers import free_port, start_server, stop_server
from test_accessibility import serious_violations
from test_browser import wait_for_answers

from rewardlearn.humans import SessionStore
from rewardlearn.humans.kinds.language import language_extra_missing

browser = test_browser.browser  # the chromium fixture of the browser tests
HIEROGLYPHS = "𓀀𓀁𓀂"  # a script the sentence encoder's tokenizer cannot represent


@pytest.fixture
def language_server(tmp_path):
    missing = language_extra_missing()
    if missing:
        if os.environ.get("REWARDLEARN_LANGUAGE_TESTS") == "required":
            pytest.fail(f"the language extra is required but {missing} is not installed")
        pytest.skip(f"the language extra is not installed ({', '.join(missing)} missing)")
    db, port = tmp_path / "sessions.db", free_port()
    server = start_server(db, port, "--env", "driver", "--query", "language", "--queries", "3")
    try:
        yield db, port
    finally:
        stop_server(server)


def test_a_sentence_is_typed_sent_and_a_refused_one_stays_in_the_box(browser, language_server):
    from playwright.sync_api import expect

    db, port = language_server
    page = browser.new_page(viewport={"width": 1200, "height": 900})
    errors = []
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.goto(f"http://127.0.0.1:{port}/")
    page.click("#start")
    box = page.locator("input[name='sentence']")
    box.wait_for(timeout=60_000)  # the first session loads the sentence encoder
    token = page.url.rsplit("/", 1)[1]
    assert page.locator("canvas.driver").count() == 2  # A and B, as a comparison shows them
    assert page.get_attribute("input[name='sentence']", "placeholder").startswith("e.g. ")
    expect(box).to_be_focused()
    if importlib.util.find_spec("axe_playwright_python") is not None:
        assert serious_violations(page) == []  # the box has its label, the page its landmarks

    page.keyboard.type("Drive faster, stay right.")  # r and s are no shortcuts while typing
    assert box.input_value() == "Drive faster, stay right."
    page.keyboard.press("Enter")
    wait_for_answers(page, 1)
    expect(box).to_have_value("")  # the next pair, with an empty box

    box.fill("   ")
    page.keyboard.press("Enter")  # nothing to send: the page says so and sends nothing
    expect(page.locator("#status")).to_contain_text("Type a sentence first")

    box.fill(HIEROGLYPHS)
    page.click("[data-answer='send']")
    expect(page.locator("#error")).to_contain_text("answer.sentence", timeout=20_000)
    expect(page.locator("#error")).to_be_visible()
    expect(box).to_have_value(HIEROGLYPHS)  # nothing typed is lost
    expect(page.locator("#progress")).to_have_text("1 answered of 3")

    box.fill("Keep away from the other car")
    box.press("Enter")
    wait_for_answers(page, 2)
    expect(page.locator("#error")).to_be_hidden()
    page.locator("input[name='sentence']").blur()
    page.keyboard.press("s")  # outside the box, s skips
    expect(page.locator("#progress")).to_contain_text("1 skipped", timeout=20_000)
    assert errors == []

    store = SessionStore(db, read_only=True)
    assert [answer for _, _, answer in store.answers(token)] == [
        {"sentence": "Drive faster, stay right."},
        {"sentence": "Keep away from the other car"},
        {"skip": True},
    ]

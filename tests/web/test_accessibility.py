"""The pages pass axe-core's checks: no violation of impact "serious" or "critical".

The start page, the first query of a session of each domain and the end page, at a desktop
and a phone viewport. ``serious_violations(page)`` checks any other page the same way.
Skipped where chromium, Playwright or axe-core is missing, unless
REWARDLEARN_BROWSER_TESTS=required.
"""

import pytest
from test_browser import REQUIRED
from test_page_layout import (
    ENVS,
    VIEWPORTS,
    api,
    chromium,  # noqa: F401 (a fixture)
    close,
    new_session,
    open_session,
    start_servers,
    stop_server,
)

SERIOUS = ("serious", "critical")


def serious_violations(page) -> list[str]:
    """axe-core's violations of impact serious or critical on the page as it is now.

    Args:
        page: A Playwright page, loaded and drawn.

    Returns:
        One line per violation: its rule, impact, summary and up to three elements at fault.
    """
    try:
        from axe_playwright_python.sync_playwright import Axe
    except ImportError:
        if REQUIRED:
            raise
        pytest.skip("axe_playwright_python is not installed")
    violations = Axe().run(page).response["violations"]
    return [
        f"{v['id']} ({v['impact']}): {v['help']} at "
        + ", ".join(str(node["target"]) for node in v["nodes"][:3])
        for v in violations
        if v["impact"] in SERIOUS
    ]


@pytest.fixture(scope="module")
def ports(chromium, tmp_path_factory):  # noqa: F811 (chromium: the imported fixture)
    """``{env: port}`` of one server per domain (two queries a session)."""
    started = start_servers(tmp_path_factory, ENVS, "--queries", "2")
    try:
        yield {env: port for env, (_, port) in started.items()}
    finally:
        for server, _ in started.values():
            stop_server(server)


def _answer_everything(port: int, token: str) -> None:
    state = api(port, f"/api/sessions/{token}")
    while state["query"] is not None:
        answer = {"choice": 0}  # A is better
        state = api(port, f"/api/sessions/{token}/answers",
                    {"query_id": state["query"]["id"], "answer": answer})  # fmt: skip


@pytest.mark.parametrize("name", VIEWPORTS)
def test_start_session_and_end_pages_have_no_serious_violations(chromium, ports, name):  # noqa: F811
    viewport = VIEWPORTS[name]
    found = {}
    start = chromium.new_page(viewport=viewport)
    start.goto(f"http://127.0.0.1:{ports['driver']}/")
    start.wait_for_load_state("networkidle")
    found["start page"] = serious_violations(start)
    start.close()
    for env, port in ports.items():
        page = open_session(chromium, port, new_session(port, "comparison"), viewport)
        page.wait_for_timeout(300)  # the first frames drawn
        found[f"{env}: first query"] = serious_violations(page)
        close(page)
    port = ports["gridworld"]
    token = new_session(port, "comparison")
    _answer_everything(port, token)
    end = chromium.new_page(viewport=viewport)
    end.goto(f"http://127.0.0.1:{port}/s/{token}")
    end.wait_for_selector("text=Thank you, that is everything.")
    found["end page"] = serious_violations(end)
    end.close()
    assert {where: lines for where, lines in found.items() if lines} == {}

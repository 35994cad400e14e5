"""50 people answering 20 queries each at once: nothing lost, nothing answered twice.

Timing is measured by benchmarks/web_load.py; this test asserts only what must hold.
"""

import asyncio

import numpy as np
import pytest
from servers import free_port, start_server, stop_server

from rewardlearn.humans import SessionStore

httpx = pytest.importorskip("httpx")

CLIENTS, ANSWERS = 50, 20


async def post_as_the_page_does(client, url, body):
    """POST, resending after a dropped connection (the page keeps the answer and retries)."""
    for _ in range(5):
        try:
            return await client.post(url, json=body)
        except httpx.TransportError:
            await asyncio.sleep(0.2)
    return await client.post(url, json=body)


async def person(client, rng, acknowledged):
    token = (await client.post("/api/sessions", json={})).json()["token"]
    state = (await client.get(f"/api/sessions/{token}")).json()
    given = []
    for _ in range(ANSWERS):
        choice = int(rng.integers(3))
        answer = {"choice": "equal" if choice == 2 else choice}
        body = {"query_id": state["query"]["id"], "answer": answer}
        response = await post_as_the_page_does(client, f"/api/sessions/{token}/answers", body)
        given.append({"choice": choice})
        if response.status_code == 409:  # stored before a lost reply, as the page handles it
            state = (await client.get(f"/api/sessions/{token}")).json()
        else:
            assert response.status_code == 200, response.text
            state = response.json()
        replay = await client.post(f"/api/sessions/{token}/answers", json=body)
        assert replay.status_code == 409  # the same answer again is refused
    assert state["done"] and state["answered"] == ANSWERS
    acknowledged[token] = given


async def crowd(port, acknowledged):
    limits = httpx.Limits(max_connections=CLIENTS)
    async with httpx.AsyncClient(
        base_url=f"http://127.0.0.1:{port}", limits=limits, timeout=300
    ) as client:
        await asyncio.gather(
            *[person(client, np.random.default_rng(i), acknowledged) for i in range(CLIENTS)]
        )


def test_concurrent_people_lose_and_duplicate_nothing(tmp_path):
    db, port = tmp_path / "sessions.db", free_port()
    # random queries: what is checked is the store under concurrent answers, not the choice
    # of query, and mutual information's scoring would take most of the server's time
    server = start_server(db, port, "--queries", str(ANSWERS), "--acquisition", "random")
    acknowledged = {}
    try:
        asyncio.run(crowd(port, acknowledged))
    finally:
        stop_server(server)
    assert len(acknowledged) == CLIENTS
    store = SessionStore(db)
    assert sorted(store.sessions()) == sorted(acknowledged)
    for token, given in acknowledged.items():
        assert [answer for _, _, answer in store.answers(token)] == given
        assert store.next_query(token) is None

"""The experimenter's page of a study: every session, its answers, and one export of all.

Served only with a study (:mod:`rewardlearn.humans.study`), behind its ``experimenter_key``,
sent as the ``X-Experimenter-Key`` header (the page reads it from its own address,
``/experimenter?key=...``, and never puts it in a link):

- ``GET /experimenter``: the page.
- ``GET /api/experimenter/sessions``: each session's participant, progress, skips, undos and
  times.
- ``GET /api/experimenter/sessions/{token}``: one session's answers, each with its response
  time (from the query being asked to the answer being stored), whether it was a skip, an
  undo, or undone later.
- ``GET /api/experimenter/answers.jsonl``: every answer of every session, one JSON object
  per line (the fields above plus the token and participant), for analysis.

A missing or wrong key is a 403 that reveals nothing else.
"""

import json
import secrets

from rewardlearn.humans.progress import UNDO

__all__ = ["add_experimenter_routes", "answer_rows"]


def answer_rows(manager, token: str) -> list[dict]:
    """One row per stored answer of the session, in order, with its timing and status.

    Each row: ``query_id``, ``kind``, ``answer``, ``answered_at`` (seconds since the epoch),
    ``response_seconds`` (None for a query without its asking time), ``skip``, ``undo`` (the
    row is an undo) and ``undone`` (a later undo took this answer back).
    """
    rows = []
    for query_id, record, answer, answered_at in manager.store.answers(token, times=True):
        asked_at = record.get("asked_at")
        is_undo = answer == UNDO
        if is_undo:
            previous = next((row for row in reversed(rows) if not row["undo"]), None)
            if previous is not None:
                previous["undone"] = True
        seconds = None
        if isinstance(asked_at, (int, float)) and not isinstance(asked_at, bool):
            seconds = round(max(answered_at - asked_at, 0.0), 3)
        rows.append({
            "query_id": query_id, "kind": record.get("kind"), "answer": answer,
            "answered_at": answered_at, "response_seconds": seconds,
            "skip": answer == {"skip": True}, "undo": is_undo, "undone": False,
        })  # fmt: skip
    return rows


def _summary(manager, token: str) -> dict:
    settings = manager.store.settings(token)
    state = manager.state(token)
    rows = answer_rows(manager, token)
    times = [row["response_seconds"] for row in rows
             if row["response_seconds"] is not None and not row["undo"]]  # fmt: skip
    return {
        "token": token, "participant": settings.get("participant"),
        "answered": state["answered"], "skipped": state["skipped"], "undone": state["undone"],
        "total": state["total"], "done": state["done"],
        "last_answer_at": rows[-1]["answered_at"] if rows else None,
        "median_response_seconds": sorted(times)[len(times) // 2] if times else None,
    }  # fmt: skip


def add_experimenter_routes(app, manager, study, static) -> None:
    """Add the experimenter's page and API to ``app`` (a FastAPI app serving ``study``)."""
    from fastapi import Request
    from fastapi.responses import FileResponse, JSONResponse, PlainTextResponse

    key = study.experimenter_key.encode()

    def refused(request: Request) -> JSONResponse | None:
        given = request.headers.get("x-experimenter-key", "").encode()
        if secrets.compare_digest(given, key):
            return None
        return JSONResponse(
            {"error": "key: the experimenter's key is missing or wrong"}, status_code=403
        )

    @app.get("/experimenter", include_in_schema=False)
    def experimenter_page():
        return FileResponse(static / "experimenter.html", media_type="text/html")

    @app.get("/api/experimenter/sessions")
    def sessions(request: Request):
        failure = refused(request)
        if failure is not None:
            return failure
        tokens = manager.store.sessions()
        return {"title": study.title, "sessions": [_summary(manager, t) for t in tokens]}

    @app.get("/api/experimenter/sessions/{token}")
    def session(token: str, request: Request):
        failure = refused(request)
        if failure is not None:
            return failure
        return {**_summary(manager, token), "answers": answer_rows(manager, token)}

    @app.get("/api/experimenter/answers.jsonl")
    def export(request: Request):
        failure = refused(request)
        if failure is not None:
            return failure
        lines = []
        for token in manager.store.sessions():
            participant = manager.store.settings(token).get("participant")
            for row in answer_rows(manager, token):
                lines.append(json.dumps({"token": token, "participant": participant, **row}))
        return PlainTextResponse(
            "".join(line + "\n" for line in lines), media_type="application/x-ndjson",
            headers={"Content-Disposition": 'attachment; filename="study-answers.jsonl"'},
        )  # fmt: skip

"""The web page where a person answers queries: a FastAPI app over a session store.

Routes (every API answer is JSON; errors are ``{"error": message}`` with a 4xx status):

- ``GET /``: start page; ``POST /api/sessions`` (a JSON body, ``{}``, ``{"query": kind}``,
  with ``"participant": id`` too if known) starts a session and returns its token and page
  address ``/s/{token}``. A study (:mod:`rewardlearn.humans.study`) fixes the kind.
- ``GET /s/{token}``: the session's page (a page saying the link is not valid, with a way
  back, for an unknown token).
- ``GET /api/sessions/{token}``: progress, the estimate and the pending query.
- ``POST /api/sessions/{token}/answers`` with ``{"query_id": id, "answer": {...}}``: stores
  the answer (committed before the reply), learns from it and returns the new state.
- ``POST /api/sessions/{token}/undo`` with ``{"query_id": id}`` (the pending query): undoes
  the answer before it (stored as such) and returns the new state.
- ``GET /api/sessions/{token}/domain``: what the page needs to draw the trajectories.
- ``GET /api/sessions/{token}/feedback.jsonl``: the session as a feedback dataset.
- ``GET /static/...``: the page's ES modules: ``session.js`` (sending, retries, the
  estimate), ``draw.js`` (what the kinds share) and ``kinds/{kind}.js``, one per query kind
  (:mod:`rewardlearn.humans.kinds`), imported by the kind's name.
- With a study: ``GET /experimenter`` and ``/api/experimenter/...``, behind the study's
  key (:mod:`rewardlearn.web.experimenter`).

Request bodies must be JSON (``Content-Type: application/json``, at most 64 KB). Nothing
outside the package's static folder and the session store is read or written.
"""

import json
import logging
import mimetypes
import os
import time
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

from rewardlearn.humans.interactive import InvalidAnswerError, SessionManager, query_kinds
from rewardlearn.humans.progress import NothingToUndoError
from rewardlearn.humans.store import (
    AlreadyAnsweredError,
    OutOfOrderAnswerError,
    SessionStore,
    StoreError,
    UnknownQueryError,
    UnknownSessionError,
)
from rewardlearn.humans.store_postgres import open_store

if TYPE_CHECKING:
    import fastapi

__all__ = ["MAX_BODY_BYTES", "create_app", "serve"]

MAX_BODY_BYTES = 65_536
"""Largest request body accepted (an answer is a few hundred bytes)."""

_SECURITY_HEADERS = {
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",  # the token is in the address: never send it on
    "X-Frame-Options": "DENY",
    "Content-Security-Policy": (
        "default-src 'self'; img-src 'self' data:; style-src 'self'; script-src 'self'"
    ),
}


def _import_fastapi():
    try:
        import fastapi
        import fastapi.responses
        import fastapi.staticfiles
    except ImportError as error:
        raise ImportError(
            f"the web page needs the 'web' extra: pip install 'rewardlearn[web]' ({error})"
        ) from None
    return fastapi


# the page's scripts are ES modules, which browsers run only when served as JavaScript; some
# systems' MIME tables say otherwise for .js
mimetypes.add_type("text/javascript", ".js")


def _static() -> Path:
    return Path(str(resources.files("rewardlearn.web") / "static"))


def add_answer_error_handlers(app, error, store_name: str) -> None:
    """Reply to the store's refusals of an answer: 409, 422, and 503 (retry) or 500.

    Args:
        app: The FastAPI app.
        error: ``(status, message) -> response``.
        store_name: How the server's log names the store (``"session store"``).
    """

    @app.exception_handler(AlreadyAnsweredError)
    def replayed(request, exception):
        return error(409, str(exception))

    @app.exception_handler(OutOfOrderAnswerError)
    def out_of_order(request, exception):
        return error(409, str(exception))

    @app.exception_handler(InvalidAnswerError)
    def invalid(request, exception):
        return error(422, str(exception))

    @app.exception_handler(StoreError)
    def store_fault(request, exception):
        # the file's path and the repair are for whoever runs the server, not the participant
        logging.getLogger("rewardlearn.web").error("%s: %s", store_name, exception)
        if exception.retry:
            response = error(503, "the answer could not be saved yet; it will be sent again")
            response.headers["Retry-After"] = "2"
            return response
        return error(500, f"the {store_name} cannot be used; the server's log says why")


def create_app(
    store: "SessionStore | str | os.PathLike",
    settings: "dict | None" = None,
    *,
    allowed_hosts: "list[str] | None" = None,
    study=None,
) -> "fastapi.FastAPI":
    """The FastAPI application.

    Args:
        store: A :class:`SessionStore`, the path of its SQLite file or a ``postgresql://`` URL.
        settings: Defaults of new sessions (``env``, ``query``, ``acquisition``, ``queries``,
            ...; see :data:`rewardlearn.humans.DEFAULT_SETTINGS`).
        allowed_hosts: Host names requests may address (others get a 400); None accepts
            any. :func:`serve` on loopback allows only loopback names.
        study: A :class:`rewardlearn.humans.study.Study`: its settings replace ``settings``,
            its query kind is the only one offered, and the experimenter's page is served.
    """
    fastapi = _import_fastapi()
    from fastapi import Request
    from fastapi.responses import FileResponse, JSONResponse, PlainTextResponse
    from fastapi.staticfiles import StaticFiles
    from starlette.exceptions import HTTPException as StarletteHTTPException

    from rewardlearn.humans.study import Study

    if study is not None and not isinstance(study, Study):
        raise TypeError(f"study: expected a Study (load_study(path)), got {type(study).__name__}")
    if not isinstance(store, SessionStore):
        store = open_store(store)
    manager = SessionManager(store, settings if study is None else study.settings)
    defaults = manager.defaults
    kinds = query_kinds(
        defaults["env"], defaults["acquisition"], defaults["pool_seed"], defaults["options"]
    )
    if study is not None:
        kinds = (defaults["query"],)
    app = fastapi.FastAPI(title="rewardlearn", docs_url=None, redoc_url=None, openapi_url=None)
    app.state.manager = manager
    static = _static()

    def error(status: int, message: str) -> JSONResponse:
        return JSONResponse({"error": message}, status_code=status)

    @app.exception_handler(StarletteHTTPException)
    def http_error(request, exception):  # unknown routes, methods, static files
        return error(exception.status_code, str(exception.detail))

    @app.exception_handler(UnknownSessionError)
    def unknown_session(request, exception):
        return error(404, "token: no session has this token")

    @app.exception_handler(UnknownQueryError)
    def unknown_query(request, exception):
        return error(404, f"query_id: this session has no query {exception.args[0]!r}")

    @app.exception_handler(NothingToUndoError)
    def nothing_to_undo(request, exception):
        return error(409, str(exception))

    add_answer_error_handlers(app, error, "session store")

    async def json_body(request, *, required: bool):
        # a JSON content type: a cross-site form cannot send one without the page's consent
        content_type = request.headers.get("content-type", "").split(";")[0].strip().lower()
        if content_type != "application/json":
            return None, error(415, "body: expected Content-Type: application/json")
        chunks, size = [], 0
        async for chunk in request.stream():  # counted as it arrives, chunked bodies too
            size += len(chunk)
            if size > MAX_BODY_BYTES:
                return None, error(413, f"body: larger than {MAX_BODY_BYTES} bytes")
            chunks.append(chunk)
        raw = b"".join(chunks)
        if not raw.strip():
            if required:
                return None, error(400, "body: expected a JSON object, got an empty body")
            return {}, None
        try:
            body = json.loads(raw)
        except (UnicodeDecodeError, ValueError, RecursionError) as failure:
            # JSONDecodeError is a ValueError; so are integers too long to read
            reason = "nested too deeply" if isinstance(failure, RecursionError) else failure
            return None, error(400, f"body: not JSON ({reason})")
        if not isinstance(body, dict):
            return None, error(400, f"body: expected a JSON object, got {type(body).__name__}")
        return body, None

    @app.get("/", include_in_schema=False)
    def start_page():
        return FileResponse(static / "start.html", media_type="text/html")

    @app.get("/api/config")
    def config():
        defaults = manager.defaults
        return {"env": defaults["env"], "query": defaults["query"], "query_kinds": list(kinds),
                "acquisition": defaults["acquisition"], "queries": defaults["queries"],
                "study": None if study is None else study.public()}  # fmt: skip

    @app.post("/api/sessions", status_code=201)
    async def create_session(request: Request):
        body, failure = await json_body(request, required=False)
        if failure is not None:
            return failure
        unknown = sorted(set(body) - {"query", "participant"})
        if unknown:
            return error(
                422, f"body: unexpected field(s) {unknown}; a session takes 'query' and "
                "'participant'",
            )  # fmt: skip
        query = body.get("query", manager.defaults["query"])
        if not isinstance(query, str) or query not in kinds:
            what = "this study asks only" if study is not None else "expected one of"
            return error(422, f"query: {what} {', '.join(kinds)}, got {query!r}")
        participant = body.get("participant")
        try:
            token = await _in_thread(manager.create, query=query, participant=participant)
        except StoreError:
            raise  # the store's fault, not the request's: answered by its handler
        except (ValueError, TypeError) as failure:
            return error(422, str(failure))
        return JSONResponse({"token": token, "url": f"/s/{token}"}, status_code=201)

    @app.get("/s/{token}", include_in_schema=False)
    def session_page(token: str):
        try:
            store.settings(token)
        except UnknownSessionError:  # a page that says so, with a way back, not raw JSON
            return FileResponse(static / "missing.html", status_code=404, media_type="text/html")
        return FileResponse(static / "session.html", media_type="text/html")

    @app.get("/api/sessions/{token}")
    def state(token: str):
        return manager.state(token)

    @app.get("/api/sessions/{token}/domain")
    def domain(token: str):
        return manager.domain(token).describe()

    @app.post("/api/sessions/{token}/answers")
    async def answer(token: str, request: Request):
        body, failure = await json_body(request, required=True)
        if failure is not None:
            return failure
        unknown = sorted(set(body) - {"query_id", "answer"})
        missing = sorted({"query_id", "answer"} - set(body))
        if unknown or missing:
            return error(
                422, "body: expected exactly the fields 'query_id' and 'answer'"
                f"{f'; unexpected {unknown}' if unknown else ''}"
                f"{f'; missing {missing}' if missing else ''}",
            )  # fmt: skip
        query_id = body["query_id"]
        if isinstance(query_id, bool) or not isinstance(query_id, int):
            return error(422, f"query_id: expected an integer, got {query_id!r}")
        if not 0 <= query_id < 2**62:
            return error(404, f"query_id: this session has no query {query_id}")
        return await _in_thread(manager.answer, token, query_id, body["answer"])

    @app.post("/api/sessions/{token}/undo")
    async def undo(token: str, request: Request):
        body, failure = await json_body(request, required=True)
        if failure is not None:
            return failure
        if set(body) != {"query_id"}:
            return error(422, "body: expected exactly the field 'query_id' (the pending query)")
        query_id = body["query_id"]
        if isinstance(query_id, bool) or not isinstance(query_id, int):
            return error(422, f"query_id: expected an integer, got {query_id!r}")
        if not 0 <= query_id < 2**62:
            return error(404, f"query_id: this session has no query {query_id}")
        return await _in_thread(manager.undo, token, query_id)

    @app.get("/api/sessions/{token}/feedback.jsonl")
    def export(token: str):
        text = manager.export(token)
        return PlainTextResponse(
            text, media_type="application/x-ndjson",
            headers={"Content-Disposition": f'attachment; filename="{download_name(token)}"'},
        )  # fmt: skip

    if study is not None:
        from rewardlearn.web.experimenter import add_experimenter_routes

        add_experimenter_routes(app, manager, study, static)
    app.mount("/static", StaticFiles(directory=static), name="static")
    app.add_middleware(_Headers)
    if allowed_hosts is not None:
        from starlette.middleware.trustedhost import TrustedHostMiddleware

        app.add_middleware(TrustedHostMiddleware, allowed_hosts=allowed_hosts)
    return app


class _Headers:
    """Headers on every reply, as pure ASGI middleware (no per-request task or stream).

    Security headers everywhere, ``no-store`` on the API, the time spent in the app as
    ``Server-Timing``, and a 413 for a declared body that is too large.
    """

    def __init__(self, app) -> None:
        self.app = app

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        started = time.perf_counter()
        headers = dict(scope["headers"])
        declared = headers.get(b"content-length", b"0")
        if not declared.isdigit() or int(declared) > MAX_BODY_BYTES:
            from starlette.responses import JSONResponse

            reply = JSONResponse({"error": f"body: larger than {MAX_BODY_BYTES} bytes"}, 413)
            await reply(scope, receive, self._decorated(send, scope, started))
            return
        await self.app(scope, receive, self._decorated(send, scope, started))

    @staticmethod
    def _decorated(send, scope, started: float):
        api = scope["path"].startswith("/api/")

        async def send_with_headers(message) -> None:
            if message["type"] == "http.response.start":
                extra = [(k.lower().encode(), v.encode()) for k, v in _SECURITY_HEADERS.items()]
                if api:
                    extra.append((b"cache-control", b"no-store"))
                elapsed = (time.perf_counter() - started) * 1e3
                extra.append((b"server-timing", f"app;dur={elapsed:.2f}".encode()))
                message = {**message, "headers": [*message.get("headers", []), *extra]}
            await send(message)

        return send_with_headers


def download_name(token: str) -> str:
    """The file name of a session's export: ``feedback-`` and the token's first 8 characters."""
    return f"feedback-{token[:8]}.jsonl"


async def _in_thread(function, *args, **kwargs):
    """Run blocking work (SQLite commits, belief updates) off the event loop."""
    from starlette.concurrency import run_in_threadpool

    return await run_in_threadpool(function, *args, **kwargs)


def serve(
    store: "str | os.PathLike",
    settings: "dict | None" = None,
    *,
    host: str = "127.0.0.1",
    port: int = 8000,
    log_level: str = "warning",
    study=None,
) -> None:
    """Run the app under uvicorn until interrupted (listens on loopback by default).

    ``study`` is passed to :func:`create_app`.
    """
    app = create_app(store, settings, allowed_hosts=_allowed_hosts(host), study=study)
    try:
        import uvicorn
    except ImportError as error:
        raise ImportError(
            f"serving needs the 'web' extra: pip install 'rewardlearn[web]' ({error})"
        ) from None
    # a generous keep-alive: under load the loop may be busy when an idle connection times out
    uvicorn.run(app, host=host, port=port, log_level=log_level, timeout_keep_alive=60)


def _allowed_hosts(host: str) -> list[str] | None:
    """Host names a loopback server answers to: refusing others defeats DNS rebinding."""
    if host in ("127.0.0.1", "localhost", "::1"):
        return ["127.0.0.1", "localhost", "[::1]", "::1"]
    return None

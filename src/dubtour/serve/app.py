"""The planner page's web application: its static files and a JSON API over the library.

Routes (every POST takes a JSON object of at most :data:`MAX_BODY` bytes; every error is a
JSON object ``{"error": message, "field": key or null, "reason": message without the key}``
with the library's own message, status 400, 413 for a body too large, 415 for one that is not
JSON):

- ``GET /``: the page; ``GET /static/...``: its modules and style sheet.
- ``GET /api/info``: version, words and families, export formats, limits, and the mission
  given on the command line (in the page's form, see :mod:`.mission_doc`) or null.
- ``POST /api/tour``: one single-target tour (``start``, ``goal``, ``target``, ``radius``,
  ``approach``, ``depart``, ``words``; headings in radians), with its legs drawn as points,
  its breakpoints, L(alpha) at ``samples`` headings and, given ``alpha``, the tour flown at
  that heading instead of the optimum.
- ``POST /api/mission``: a mission (``mission``: the tables of a mission file, ``name``),
  solved, with every leg and a per-piece table of lengths and times (``draft``: true for a
  quicker solve while a handle is dragged).
- ``POST /api/mission/import``: ``{"name", "text"}``, the text of a mission file (as the
  browser read it from the file the user chose) read by the mission-file reader; returns the
  mission in the page's form.
- ``POST /api/mission/export``: ``{"name", "mission", "format", "spacing"}``; the mission as a
  download in ``format`` (toml, plan, wpl, kml, geojson, csv), made in memory by the writers
  of ``dubtour plan``.

The application reads no file but its own static files (the command line reads the mission
it is given, before it starts) and writes none.

>>> from starlette.testclient import TestClient
>>> client = TestClient(create_app())
>>> r = client.post("/api/tour", json={"start": [0, 0, 1.5708], "goal": [0, -1, -1.5708],
...                                    "target": [0.5, -0.5], "radius": 1, "approach": 1,
...                                    "depart": -0.5, "words": "ccc"})
>>> round(r.json()["length"], 4)
12.4636
>>> client.post("/api/tour", json={"start": [0, 0, 0], "goal": [1, 0, 0], "target": [1, 1],
...                                "radius": -1}).json()["field"]
'radius'
"""

from __future__ import annotations

import json
import math
import re
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any
from urllib.parse import quote

import numpy as np
from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.requests import Request
from starlette.responses import FileResponse, Response
from starlette.responses import JSONResponse as _StarletteJSON
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles
from starlette.types import ASGIApp, Receive, Scope, Send

from .. import __version__
from ..errors import DubtourError, InvalidParameterError
from ..mission_file import MissionSpec
from ..tour import solve_tour
from ..validate import as_count, as_heading
from ..words import FAMILIES, WORDS
from .mission_doc import page_doc, to_toml  # noqa: F401 - to_toml: for the API's users
from .missions import (
    EXPORTS,
    MAX_PAGE_SAMPLES,
    MAX_TARGETS,
    MAX_VEHICLES,
    mission_export,
    mission_import,
    mission_result,
)
from .wire import finite as _finite
from .wire import known as _known
from .wire import leg_geometry

STATIC = Path(__file__).parent / "static"

MAX_BODY = 2**20
"""Largest request body accepted, bytes (1 MiB: a mission of some 5,000 targets)."""
CURVE_SAMPLES = 720
MAX_CURVE_SAMPLES = 4096

_TOUR_KEYS = ("start", "goal", "target", "radius", "approach", "depart", "words", "alpha",
              "samples")
class JSONResponse(_StarletteJSON):
    """Strict JSON: a NaN or an infinity in an answer is a bug, not a number to send."""

    def render(self, content: Any) -> bytes:
        return json.dumps(content, allow_nan=False, separators=(",", ":")).encode("utf-8")


class ApiError(Exception):
    """A request the API refuses: HTTP status, message, and the field at fault."""

    def __init__(self, status: int, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.status = status
        self.field = field


def _error_body(message: str, field: str | None) -> dict:
    reason = message[len(field) + 2:] if field and message.startswith(field + ": ") else message
    return {"error": message, "field": field, "reason": reason}


def _refuse_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON number")


async def read_json(request: Request) -> dict:
    """The request's JSON object, refused past :data:`MAX_BODY` bytes (read no further).

    >>> from starlette.testclient import TestClient
    >>> r = TestClient(create_app()).post("/api/tour", content=b"[1, 2]",
    ...                                   headers={"Content-Type": "application/json"})
    >>> r.status_code, r.json()["error"]
    (400, 'body: expected a JSON object, got list')"""
    ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if ctype != "application/json":
        raise ApiError(415, f"body: send a JSON object with Content-Type: application/json, "
                            f"got {ctype or 'no Content-Type'!r}", "body")
    too_large = f"body: larger than {MAX_BODY:,} bytes ({MAX_BODY // 2**20} MiB), the most " \
                f"the page's server accepts"
    declared = request.headers.get("content-length")
    if declared is not None:
        if not declared.isdigit():
            raise ApiError(400, f"Content-Length: not a number: {declared!r}", "body")
        if int(declared) > MAX_BODY:
            raise ApiError(413, too_large, "body")
    chunks, size = [], 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > MAX_BODY:
            raise ApiError(413, too_large, "body")
        chunks.append(chunk)
    try:
        doc = json.loads(b"".join(chunks), parse_constant=_refuse_constant)
    except ValueError as exc:
        raise ApiError(400, f"body: not JSON: {exc}", "body") from None
    if not isinstance(doc, dict):
        raise ApiError(400, f"body: expected a JSON object, got {type(doc).__name__}", "body")
    return doc


def _plain(value: Any, key: str) -> Any:
    """Refuse JSON values the library would read as numbers though they are not: true,
    false and null (anywhere in ``value``), and objects."""
    if value is None or isinstance(value, bool | dict):
        shown = json.dumps(value) if not isinstance(value, dict) else "an object"
        raise InvalidParameterError(f"{key}: expected a number, got {shown}", field=key)
    if isinstance(value, list):
        for i, item in enumerate(value):
            _plain(item, f"{key}[{i}]" if key not in ("start", "goal", "target") else key)
    return value


def _breakpoint(bp) -> dict:
    """A breakpoint of L as JSON: a one-sided limit where no word exists is null."""
    doc = bp.to_dict()
    doc["left"], doc["right"] = _finite([bp.left, bp.right])
    return doc


def tour_doc(doc: Mapping) -> dict:
    """Answer of ``POST /api/tour`` (see the module's docstring).

    >>> t = tour_doc({"start": [0, 0, 0], "goal": [4, 0, 0], "target": [2, 1], "radius": 1,
    ...               "samples": 16})
    >>> len(t["curve"]["alpha"]), t["legs"]["inbound"]["word"], t["at"]
    (17, 'LSR', None)"""
    _known(doc, _TOUR_KEYS)
    for key in ("start", "goal", "target", "radius"):
        if key not in doc:
            raise InvalidParameterError(f"{key}: missing", field=key)
    for key in ("start", "goal", "target", "radius", "approach", "depart"):
        if key in doc:
            _plain(doc[key], key)
    words = doc.get("words", "all")
    if not isinstance(words, str | list) or isinstance(words, list) and \
            not all(isinstance(w, str) for w in words):
        raise InvalidParameterError(f"words: expected a family name or a list of words, got "
                                    f"{json.dumps(words)}", field="words")
    samples = as_count(doc.get("samples", CURVE_SAMPLES), "samples", 16, MAX_CURVE_SAMPLES,
                       "points of the cost curve")
    began = time.perf_counter()
    r = solve_tour(doc["start"], doc["goal"], doc["target"], doc["radius"],
                   approach=doc.get("approach", 0.0), depart=doc.get("depart", 0.0),
                   words=words)
    p = r.problem
    a, b = r.segment
    alpha = np.linspace(0.0, 2 * math.pi, samples + 1)
    out = {
        "heading": r.heading, "heading_deg": r.heading_deg, "length": r.length,
        "legs_length": r.legs_length, "segment_length": p.segment_length,
        "optimum": r.optimum, "words": list(p.words), "radius": p.radius,
        "start": p.start.tolist(), "goal": p.goal.tolist(), "target": p.target.tolist(),
        "entry": a.tolist(), "exit": b.tolist(),
        "legs": {"inbound": leg_geometry(r.inbound), "outbound": leg_geometry(r.outbound)},
        "breakpoints": [_breakpoint(bp) for bp in r.breakpoints],
        "curve": {"alpha": alpha.tolist(), "length": _finite(p.length(alpha))},
        "at": None,
    }
    if doc.get("alpha") is not None:
        at = float(as_heading(_plain(doc["alpha"], "alpha"), "alpha")) % (2 * math.pi)
        inbound, outbound = p.legs(at)
        a, b = p.constraint(np.array(at))
        ok = inbound is not None and outbound is not None
        legs = inbound.length + outbound.length if ok else None
        out["at"] = {
            "alpha": at, "alpha_deg": math.degrees(at), "entry": a.tolist(), "exit": b.tolist(),
            "length": legs + p.segment_length if ok else None, "legs_length": legs,
            "legs": {"inbound": leg_geometry(inbound), "outbound": leg_geometry(outbound)},
            "error": None if ok else f"no tour with words {','.join(p.words)} at this heading",
        }
    out["compute_ms"] = 1e3 * (time.perf_counter() - began)
    return out


def attachment(filename: str) -> str:
    """A Content-Disposition header for a download: the name in UTF-8 (RFC 6266), and an
    ASCII stand-in for older clients.

    >>> print(attachment("Büren.plan"))
    attachment; filename="B_ren.plan"; filename*=UTF-8''B%C3%BCren.plan
    """
    ascii_name = re.sub(r"[^A-Za-z0-9._-]", "_", filename)
    return f"attachment; filename=\"{ascii_name}\"; filename*=UTF-8''{quote(filename)}"


def _errors(handler: Callable[[Mapping], Any]):
    """An endpoint: read the JSON body, run ``handler`` in a worker thread, answer JSON."""

    async def endpoint(request: Request) -> Response:
        try:
            doc = await read_json(request)
            out = await run_in_threadpool(handler, doc)
        except ApiError as exc:
            return JSONResponse(_error_body(str(exc), exc.field), exc.status)
        except RecursionError:  # JSON or TOML nested thousands deep: no mission is
            return JSONResponse(_error_body("body: nested too deeply to read", "body"), 400)
        except DubtourError as exc:
            message, field = str(exc), exc.field
            head, sep, rest = message.partition(": ")
            if sep and head.endswith(".toml"):  # the reader names the file first: the page
                message = rest                  # knows which it is
                if field == head:  # the file's name taken for a field: none was given
                    field = DubtourError(rest).field
            return JSONResponse(_error_body(message, field), 400)
        if isinstance(out, tuple):
            filename, media, text = out
            return Response(text.encode("utf-8"), media_type=media, headers={
                "Content-Disposition": attachment(filename)})
        return JSONResponse(out)

    return endpoint


class LoopbackHosts:
    """Refuse a request whose Host header is not one of ``hosts`` (a DNS-rebinding page on
    another site would send its own name); ``hosts=None`` lets every request through."""

    def __init__(self, app: ASGIApp, hosts: set[str] | None) -> None:
        self.app = app
        self.hosts = hosts

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http" and self.hosts is not None:
            host = dict(scope["headers"]).get(b"host", b"").decode("latin-1").lower()
            name = host[1:host.find("]")] if host.startswith("[") else host.split(":")[0]
            if name not in self.hosts:
                response = JSONResponse(_error_body(f"Host: {host!r} is not this server's "
                                                    f"address", "Host"), 400)
                await response(scope, receive, send)
                return
        await self.app(scope, receive, send)


_CSP = ("default-src 'self'; img-src 'self' data: blob: http: https:; style-src 'self'; "
        "script-src 'self'; connect-src 'self'; object-src 'none'; base-uri 'none'; "
        "frame-ancestors 'none'")


def create_app(mission: MissionSpec | None = None, *, hosts: set[str] | None = None
               ) -> ASGIApp:
    """The page's application; ``mission`` (read by the caller) is offered to the page.

    ``hosts``: the Host names the server answers to (None: any; :func:`dubtour.serve.run`
    passes the loopback names and the address it listens on).

    >>> from starlette.testclient import TestClient
    >>> TestClient(create_app()).get("/api/info").json()["mission"] is None
    True
    """
    initial = None if mission is None else {"name": mission.name,
                                            "mission": page_doc(mission)}

    async def index(request: Request) -> Response:
        return FileResponse(STATIC / "index.html", headers={
            "Content-Security-Policy": _CSP, "Cache-Control": "no-cache",
            "X-Content-Type-Options": "nosniff"})

    async def info(request: Request) -> Response:
        return JSONResponse({
            "version": __version__, "words": list(WORDS), "families": list(FAMILIES),
            "exports": list(EXPORTS),
            "limits": {"body_bytes": MAX_BODY, "targets": MAX_TARGETS,
                       "samples": MAX_PAGE_SAMPLES, "vehicles": MAX_VEHICLES},
            "mission": initial,
        })

    routes = [
        Route("/", index),
        Route("/api/info", info),
        Route("/api/tour", _errors(tour_doc), methods=["POST"]),
        Route("/api/mission", _errors(mission_result), methods=["POST"]),
        Route("/api/mission/import", _errors(mission_import), methods=["POST"]),
        Route("/api/mission/export", _errors(mission_export), methods=["POST"]),
        Mount("/static", StaticFiles(directory=STATIC), name="static"),
    ]
    return LoopbackHosts(Starlette(routes=routes), hosts)

"""``dubtour serve``: the planner page, a local web application (Starlette on uvicorn).

:func:`run` listens on a loopback address unless told otherwise, prints the page's address and
serves until Ctrl-C. The application is :func:`dubtour.serve.app.create_app`.
"""

from __future__ import annotations

import socket
from collections.abc import Callable

import uvicorn

from ..mission_file import MissionSpec, load_mission
from .app import create_app

LOOPBACK = {"127.0.0.1", "localhost", "::1"}
WILDCARD = {"", "0.0.0.0", "::"}


class ListenError(OSError):
    """The server cannot listen where it was told (the address is taken or not this
    machine's); the message names the address."""


def listen(host: str, port: int) -> socket.socket:
    """A listening TCP socket on ``host``:``port`` (port 0: any free one).

    >>> sock = listen("127.0.0.1", 0)
    >>> address(sock).startswith("http://127.0.0.1:")
    True
    >>> sock.close()
    """
    try:
        family, kind, proto, _, address = socket.getaddrinfo(
            host or None, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)[0]
        sock = socket.socket(family, kind, proto)
    except OSError as exc:
        raise ListenError(f"--host {host}: cannot listen there: {exc.strerror or exc}") from None
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(address)
        sock.listen(128)
    except OSError as exc:
        sock.close()
        raise ListenError(f"{host}:{port}: cannot listen there: {exc.strerror or exc}") from None
    return sock


def address(sock: socket.socket) -> str:
    """The page's URL for a listening socket (an IPv6 address in brackets).

    >>> sock = listen("127.0.0.1", 0)
    >>> address(sock) == f"http://127.0.0.1:{sock.getsockname()[1]}/"
    True
    >>> sock.close()
    """
    host, port = sock.getsockname()[:2]
    shown = f"[{host}]" if ":" in host else host
    return f"http://{shown}:{port}/"


def run(mission: str | None, host: str = "127.0.0.1", port: int = 8000,
        say: Callable[[str], None] = print) -> None:
    """Serve the planner page on ``host``:``port`` until Ctrl-C, offering ``mission`` (a
    mission file, read once now) to the page. ``say`` prints the address and notices.

    Example (from a shell): ``dubtour serve examples/multi-target.toml``.
    """
    spec: MissionSpec | None = load_mission(mission) if mission else None
    hosts = None if host in WILDCARD else LOOPBACK | {host.lower().strip("[]")}
    app = create_app(spec, hosts=hosts)
    sock = listen(host, port)
    config = uvicorn.Config(app, log_level="warning", access_log=False, lifespan="off")
    server = uvicorn.Server(config)
    say(f"dubtour serve: the planner page is at {address(sock)}  (Ctrl-C stops it)")
    if spec is not None:
        say(f"mission: {spec.path} ({len(spec.targets)} targets)")
        for warning in spec.warnings:
            say(f"warning: {warning}")
    if host not in LOOPBACK:
        say(f"warning: listening on {host}, not on a loopback address: anyone who can reach "
            f"this machine can use the page (it has no password)")
    try:
        server.run(sockets=[sock])
    except KeyboardInterrupt:
        pass
    finally:
        sock.close()
    say("dubtour serve: stopped")

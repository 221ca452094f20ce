"""``dubtour serve`` as a command: prints its address, answers on loopback, stops on Ctrl-C,
refuses a bad mission or a taken port before serving."""

from __future__ import annotations

import http.client
import json
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.parse
import urllib.request
from pathlib import Path

import pytest

pytest.importorskip("uvicorn", reason="pip install 'dubtour[serve]'")
from serve_helpers import Server  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _get(url: str) -> dict:
    with urllib.request.urlopen(url, timeout=10) as r:
        return json.load(r)


def test_serve_prints_its_address_serves_and_stops_on_ctrl_c(tmp_path):
    server = Server(str(EXAMPLES / "multi-target.toml"))
    try:
        assert server.url.startswith("http://127.0.0.1:")
        info = _get(server.url + "api/info")
        assert info["mission"]["name"] == "multi-target"
        assert len(info["mission"]["mission"]["targets"]) == 7
        with urllib.request.urlopen(server.url, timeout=10) as r:
            assert b"<title>dubtour planner</title>" in r.read()
    finally:
        status = server.interrupt()
    assert status == 0
    assert server.output[-1].strip() == "dubtour serve: stopped"
    assert not any("Traceback" in line for line in server.output)


def test_ctrl_c_with_a_browser_connection_still_open():
    server = Server()
    u = urllib.parse.urlparse(server.url)
    conn = http.client.HTTPConnection(u.hostname, u.port, timeout=10)  # kept alive, as a
    try:                                                                # browser keeps it
        conn.request("GET", "/api/info")
        assert conn.getresponse().read()
        began = time.monotonic()
        assert server.interrupt(timeout=10) == 0
        assert time.monotonic() - began < 5
    finally:
        conn.close()


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "dubtour.cli", "serve", *args],
                          capture_output=True, text=True, timeout=60)


def test_a_bad_mission_is_refused_before_serving(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text((EXAMPLES / "multi-target.toml").read_text().replace('"150 m"', '"150"'))
    r = _run("--port", "0", str(bad))
    assert r.returncode == 2
    assert "vehicle.radius" in r.stderr and "has no unit" in r.stderr
    assert "http://" not in r.stdout


def test_a_taken_port_is_refused():
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        port = taken.getsockname()[1]
        r = _run("--port", str(port))
    assert r.returncode == 2
    assert f"127.0.0.1:{port}: cannot listen there" in r.stderr


def test_bad_options():
    assert _run("--port", "70000").returncode == 2
    r = _run("--port", "0", "no-such-mission.toml")
    assert r.returncode == 2 and "does not exist" in r.stderr


def test_the_real_server_refuses_an_oversized_body_and_a_foreign_host():
    server = Server()
    try:
        request = urllib.request.Request(server.url + "api/tour", data=b" " * (2**20 + 1),
                                         headers={"Content-Type": "application/json"})
        with pytest.raises(urllib.error.HTTPError) as info:
            urllib.request.urlopen(request, timeout=10)
        assert info.value.code == 413
        assert json.load(info.value)["field"] == "body"
        request = urllib.request.Request(server.url + "api/info",
                                         headers={"Host": "rebound.example"})
        with pytest.raises(urllib.error.HTTPError) as info:
            urllib.request.urlopen(request, timeout=10)
        assert info.value.code == 400 and json.load(info.value)["field"] == "Host"
    finally:
        assert server.interrupt() == 0


def test_localhost_by_name_is_loopback():
    server = Server("--host", "localhost")
    try:
        assert server.url.startswith(("http://127.0.0.1:", "http://[::1]:"))
        assert _get(server.url + "api/info")["mission"] is None
        assert not any("warning" in line for line in server.output)
    finally:
        assert server.interrupt() == 0

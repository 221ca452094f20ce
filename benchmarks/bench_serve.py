"""The planner page's latency: API updates on loopback, and page load in headless Chromium.

    python benchmarks/bench_serve.py [--requests 200] [--targets 20] [--loads 10]
                                     [--optimized 20]

Starts ``dubtour serve --port 0`` as a process and talks to it over one keep-alive HTTP
connection on 127.0.0.1, as the page does. A single-tour update is what one drag frame
sends: the tour, its breakpoints and L(alpha) at 720 headings, the target moved a little
each request. A mission update is a random mission of ``--targets`` targets (metres, radius
150 m, free headings, approach and depart up to 200 m, the page's 72 headings per target),
one target moved each request, solved in full and as the drafts the page asks for while a
handle is dragged; then the same with the order optimized (in full, ``--optimized``
requests, and as the drafts that keep the order of a first full solve). Times are wall
clock per request, client side (request sent to answer parsed), median and 95th
percentile; "server" is the answer's own compute_ms.
Page load is from navigation until the first tour is drawn (the page's ready flag and the
tour view idle), in Debian's Chromium driven by Playwright, ``--loads`` fresh pages; a drag
in the page is 100 mouse steps of the target, each timed until its answer is drawn (an upper
bound: it includes Playwright's round trip and the wait for the next animation frame); a
drag in the mission view is a target of a 20-target mission moved at 60 mouse events a
second for two seconds, each draft timed by the page from the change it answers to its
drawing.
"""

from __future__ import annotations

import argparse
import http.client
import json
import os
import platform
import shutil
import sys
import time
from pathlib import Path
from urllib.parse import urlparse

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from serve_helpers import Server  # noqa: E402


def percentiles(ms: list[float]) -> str:
    a = np.array(ms)
    return f"median {np.median(a):7.2f} ms   p95 {np.percentile(a, 95):7.2f} ms"


def timed(conn: http.client.HTTPConnection, path: str, body: dict) -> tuple[float, dict]:
    data = json.dumps(body).encode()
    t0 = time.perf_counter()
    conn.request("POST", path, data, {"Content-Type": "application/json"})
    response = conn.getresponse()
    answer = json.loads(response.read())
    elapsed = 1e3 * (time.perf_counter() - t0)
    if response.status != 200:
        raise RuntimeError(f"{path}: {response.status} {answer}")
    return elapsed, answer


def tours(conn, n: int, rng) -> None:
    base = {"start": [0, 0, np.pi / 2], "goal": [0, -1, -np.pi / 2], "radius": 1.0,
            "approach": 1.0, "depart": -0.5, "words": "all"}
    wall, server = [], []
    for i in range(n + 5):
        target = [0.5 + 0.5 * np.cos(i / 7), -0.5 + 0.5 * np.sin(i / 5)]
        ms, answer = timed(conn, "/api/tour", {**base, "target": target})
        if i >= 5:  # after a warm-up
            wall.append(ms)
            server.append(answer["compute_ms"])
    print(f"single-tour update ({n} requests): {percentiles(wall)}   "
          f"(server {np.median(server):.2f} ms)")


def random_mission(count: int, rng) -> dict:
    """A mission of ``count`` targets as the page sends it (see the module's docstring)."""
    side = 600.0 * np.sqrt(count)
    targets = [{"name": f"T{k + 1}", "x": f"{x:.1f} m", "y": f"{y:.1f} m",
                "approach": f"{a:.0f} m", "depart": f"{d:.0f} m"}
               for k, (x, y, a, d) in enumerate(zip(rng.uniform(-side, side, count),
                                                    rng.uniform(-side, side, count),
                                                    rng.uniform(0, 200, count),
                                                    rng.uniform(0, 200, count), strict=True))]
    return {"vehicle": {"radius": "150 m", "speed": "20 m/s"},
            "start": {"x": "0 m", "y": "0 m", "heading": "90 deg"},
            "goal": {"x": "0 m", "y": "-300 m", "heading": "-90 deg"},
            "targets": targets, "planner": {"words": "all", "samples": 72}}


def missions(conn, n: int, count: int, rng, draft: bool, order: str = "given",
             hold: bool = False) -> None:
    """``n`` updates of one random mission, a target moved a little each: full solves, or
    drafts (under ``order="optimize"`` drafts keep the routes of a first full solve, as the
    page's do; with ``hold`` every heading of that solve is held but the moved target's and
    its neighbours', as the page's drafts while a target is dragged)."""
    doc = random_mission(count, rng)
    doc["planner"]["order"] = order
    targets = doc["targets"]
    extra = {}
    if draft and (order == "optimize" or hold):
        _, first = timed(conn, "/api/mission", {"name": "bench", "mission": doc})
        if order == "optimize":
            extra = {"routes": [v["order"] for v in first["vehicles"]]}
        headings = [0.0] * count
        visit = [0] * count
        for row in first["targets"]:
            headings[row["index"]] = row["heading_rad"]
            visit[row["index"]] = row["visit"]
    wall, server, size = [], [], []
    for i in range(n + 3):
        k = i % count
        x = float(targets[k]["x"].split()[0]) + 5.0 * np.cos(i)
        targets[k] = {**targets[k], "x": f"{x:.1f} m"}
        if hold:
            extra["hold"] = [None if abs(visit[j] - visit[k]) <= 1 else headings[j]
                             for j in range(count)]
        ms, answer = timed(conn, "/api/mission", {"name": "bench", "mission": doc,
                                                  "draft": draft, **extra})
        if i >= 3:
            wall.append(ms)
            server.append(answer["compute_ms"])
            size.append(len(json.dumps(answer)))
    what = "draft (while dragging)" if draft else "full"
    if order == "optimize":
        what += ", order optimized" + (" (the order kept)" if draft else "")
    if hold:
        what += ", other headings held"
    print(f"{count}-target mission update, {what} ({n} requests): {percentiles(wall)}   "
          f"(server {np.median(server):.2f} ms, answer {np.median(size) / 1e3:.0f} kB)")


def page_loads(url: str, n: int) -> None:
    chromium = shutil.which("chromium")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        chromium = None
    if chromium is None:
        print("page load: skipped (needs Debian's chromium and playwright)")
        return
    times = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        for _ in range(n + 1):
            page = browser.new_page(viewport={"width": 1400, "height": 820})
            t0 = time.perf_counter()
            page.goto(url)
            page.wait_for_function("() => document.body.dataset.ready === '1' && "
                                   "document.body.dataset.tour === 'idle' && "
                                   "document.querySelector('#tour-length').textContent !== '–'")
            times.append(1e3 * (time.perf_counter() - t0))
            if len(times) <= n:
                page.close()
        print(f"page load to the first tour drawn ({n} loads): {percentiles(times[1:])}")
        # A drag in the page: each mouse step until its answer is drawn (the view idle).
        box = page.locator("#tour-target-handle").bounding_box()
        x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        page.mouse.move(x, y)
        page.mouse.down()
        steps, inside, phases = [], [], []
        for k in range(1, 101):
            t0 = time.perf_counter()
            page.mouse.move(x + 1.5 * k, y + 0.8 * k)
            page.wait_for_function("() => document.body.dataset.tour === 'idle'", polling="raf")
            steps.append(1e3 * (time.perf_counter() - t0))
            inside.append(float(page.get_attribute("body", "data-tour-ms")))
            phases.append([float(v) for v in
                           page.get_attribute("body", "data-tour-phases").split(",")])
        page.mouse.up()
        mission_drag(page, count=20)
        print(f"target drag in the page, mouse step to tour and curve drawn (100 steps): "
              f"{percentiles(steps)}")
        print(f"  the same, timed by the page (first change to drawn):        "
              f"{percentiles(inside)}")
        waits, requests, drawing = np.median(np.array(phases), axis=0)
        print(f"  of which (medians): to the next frame {waits:.1f} ms, request {requests:.1f} "
              f"ms, drawing {drawing:.1f} ms")
        browser.close()


def mission_drag(page, count: int) -> None:
    """A target of a ``count``-target mission dragged in the page at 60 mouse events a
    second for two seconds: each draft drawn, timed by the page from the change it answers."""
    import tempfile

    from dubtour.serve.mission_doc import to_toml

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "bench.toml"
        path.write_text(to_toml(random_mission(count, np.random.default_rng(1))))
        page.click("#tab-mission")
        page.set_input_files("#mission-file", str(path))
        page.wait_for_function("() => document.querySelector('#mission-name').value === "
                               "'bench' && document.body.dataset.mission === 'idle'")
    page.evaluate("() => { delete document.body.dataset.missionMs; }")
    box = page.locator("#m-target-0").bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    page.wait_for_function("() => document.body.dataset.mission === 'idle'")
    page.evaluate("() => { document.body.dataset.missionMs = ''; }")
    t0 = time.perf_counter()
    for k in range(1, 121):
        page.mouse.move(x + 1.2 * k, y + 0.6 * k)
        wait = t0 + k / 60 - time.perf_counter()
        if wait > 0:
            time.sleep(wait)
    seconds = time.perf_counter() - t0
    page.wait_for_function("() => document.body.dataset.mission === 'idle'")
    drawn = [float(v) for v in (page.get_attribute("body", "data-mission-ms") or "").split(",")
             if v]
    page.mouse.up()
    print(f"{count}-target mission drag in the page, change to draft drawn ({len(drawn)} "
          f"drafts drawn in {seconds:.1f} s, {len(drawn) / seconds:.0f} a second): "
          f"{percentiles(drawn)}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--requests", type=int, default=200)
    ap.add_argument("--targets", type=int, default=20)
    ap.add_argument("--loads", type=int, default=10)
    ap.add_argument("--optimized", type=int, default=20,
                    help="requests of the full solve choosing the order (about 1 s each)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}, load average {os.getloadavg()[0]:.2f}")
    rng = np.random.default_rng(args.seed)
    server = Server()
    try:
        u = urlparse(server.url)
        conn = http.client.HTTPConnection(u.hostname, u.port, timeout=60)
        tours(conn, args.requests, rng)
        missions(conn, args.requests, args.targets, np.random.default_rng(args.seed), False)
        missions(conn, args.requests, args.targets, np.random.default_rng(args.seed), True)
        missions(conn, args.requests, args.targets, np.random.default_rng(args.seed), True,
                 hold=True)
        missions(conn, args.optimized, args.targets, np.random.default_rng(args.seed), False,
                 "optimize")
        missions(conn, args.requests, args.targets, np.random.default_rng(args.seed), True,
                 "optimize", hold=True)
        conn.close()
        page_loads(server.url, args.loads)
    finally:
        server.close()


if __name__ == "__main__":
    main()

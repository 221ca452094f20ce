"""The planner page in a real browser: headless Chromium (Debian's ``chromium``) driven by
Playwright, against ``dubtour serve`` started as a process on a free loopback port.

Skipped, with a message saying how to get them, where Chromium or Playwright is missing.
Set DUBTOUR_SCREENSHOTS=docs to write the screenshots of both views into docs/ (they go to
a temporary folder otherwise).
"""

from __future__ import annotations

import json
import math
import os
import shutil
from pathlib import Path

import pytest

HOW = ("the browser tests need headless Chromium and Playwright: apt-get install chromium "
       "(Debian's package) and pip install '.[test]' (no 'playwright install' needed)")
CHROMIUM = next((p for p in (os.environ.get("DUBTOUR_CHROMIUM"), shutil.which("chromium"),
                             shutil.which("chromium-browser")) if p), None)
if CHROMIUM is None:
    pytest.skip(f"no Chromium found; {HOW}", allow_module_level=True)
sync_api = pytest.importorskip("playwright.sync_api", reason=f"no Playwright; {HOW}")
pytest.importorskip("uvicorn", reason="pip install 'dubtour[serve]'")

from serve_helpers import Server  # noqa: E402

import dubtour  # noqa: E402
from dubtour.mission_file import load_mission, parse_mission  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
DEG = math.pi / 180


@pytest.fixture(scope="module")
def server():
    s = Server()
    yield s
    assert s.interrupt() == 0  # Ctrl-C stops it cleanly
    assert s.output[-1].strip() == "dubtour serve: stopped"


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield b
        b.close()


@pytest.fixture()
def page(browser, server):
    context = browser.new_context(viewport={"width": 1400, "height": 820}, accept_downloads=True)
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    expected = "the server responded with a status of 400"  # bad input, answered
    page.on("console", lambda m: errors.append(m.text)
            if m.type == "error" and expected not in m.text else None)
    page.goto(server.url)
    page.wait_for_function("() => document.body.dataset.ready === '1'")
    _idle(page, "tour")
    yield page
    context.close()
    assert errors == []  # no script error, nothing the page's security policy blocked


@pytest.fixture(scope="module")
def shots(tmp_path_factory):
    folder = os.environ.get("DUBTOUR_SCREENSHOTS")
    if folder:
        Path(folder).mkdir(parents=True, exist_ok=True)
        return Path(folder)
    return tmp_path_factory.mktemp("screenshots")


def _idle(page, view: str) -> None:
    page.wait_for_function(f"() => document.body.dataset.{view} === 'idle'", timeout=20000)


def _number(page, selector: str) -> float | str:
    """A field as the page sends it: a number when it reads as one, else the text."""
    text = page.input_value(selector)
    try:
        return float(text)
    except ValueError:
        return text


def _tour_inputs(page) -> dict:
    words = page.eval_on_selector_all("#tour-words input:checked", "es => es.map(e => e.value)")
    return {
        "start": [_number(page, "#tour-start-x"), _number(page, "#tour-start-y"),
                  _number(page, "#tour-start-h") * DEG],
        "goal": [_number(page, "#tour-goal-x"), _number(page, "#tour-goal-y"),
                 _number(page, "#tour-goal-h") * DEG],
        "target": [_number(page, "#tour-target-x"), _number(page, "#tour-target-y")],
        "radius": _number(page, "#tour-radius"), "approach": _number(page, "#tour-approach"),
        "depart": _number(page, "#tour-depart"), "words": words,
    }


def _solve(doc: dict) -> dubtour.TourResult:
    return dubtour.solve_tour(doc["start"], doc["goal"], doc["target"], doc["radius"],
                              approach=doc["approach"], depart=doc["depart"],
                              words=doc["words"])


def _centre(page, selector: str) -> tuple[float, float]:
    box = page.locator(selector).bounding_box()
    return box["x"] + box["width"] / 2, box["y"] + box["height"] / 2


def test_dragging_the_target_shows_the_solved_length(page, shots):
    before = _tour_inputs(page)
    assert page.text_content("#tour-length") == f"{_solve(before).length:.6f}"
    x, y = _centre(page, "#tour-target-handle")
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + 90, y + 50, steps=12)  # real mouse events, a frame's worth apart
    page.mouse.up()
    _idle(page, "tour")
    after = _tour_inputs(page)
    assert after["target"] != before["target"]
    assert after["target"][0] > before["target"][0] and after["target"][1] < before["target"][1]
    want = _solve(after)
    assert page.text_content("#tour-length") == f"{want.length:.6f}"
    assert page.text_content("#tour-word-in") == want.inbound.word
    assert page.text_content("#tour-word-out") == want.outbound.word
    # the target handle sits where the fields say, and so does the drawn constraint segment
    hx, hy = _centre(page, "#tour-target-handle")
    assert abs(hx - (x + 90)) < 2 and abs(hy - (y + 50)) < 2
    page.screenshot(path=str(shots / "serve-tour.png"))


def test_dragging_a_heading_knob_turns_the_start(page):
    box = page.locator("#tour-map").bounding_box()
    line = page.locator("#tour-start-heading-line")  # from the start to its knob
    x = box["x"] + float(line.get_attribute("x1"))
    y = box["y"] + float(line.get_attribute("y1"))
    kx, ky = _centre(page, "#tour-start-heading-handle")
    page.mouse.move(kx, ky)
    page.mouse.down()
    page.mouse.move(x + 40, y, steps=8)  # due east of the start
    page.mouse.up()
    _idle(page, "tour")
    heading = _number(page, "#tour-start-h")
    assert min(abs(heading), abs(heading - 360)) < 3.0
    assert page.text_content("#tour-length") == f"{_solve(_tour_inputs(page)).length:.6f}"


def test_clicking_the_cost_curve_flies_that_heading(page):
    box = page.locator("#tour-curve").bounding_box()
    left, right = 56, 14  # the plot area's margins in curve.js
    want_deg = 120.0
    cx = box["x"] + left + want_deg / 360 * (box["width"] - left - right)
    page.mouse.click(cx, box["y"] + box["height"] / 2)
    _idle(page, "tour")
    assert not page.locator("#tour-at-box").is_hidden()
    line = page.locator("#tour-constraint")
    alpha = float(line.get_attribute("data-alpha"))
    per_pixel = 2 * math.pi / (box["width"] - left - right)
    assert abs(alpha - want_deg * DEG) < 1.5 * per_pixel
    x1, y1, x2, y2 = (float(line.get_attribute(k)) for k in ("x1", "y1", "x2", "y2"))
    drawn = math.atan2(-(y2 - y1), x2 - x1) % (2 * math.pi)  # screen y points down
    assert abs(drawn - alpha) < 0.02
    p = _solve(_tour_inputs(page)).problem
    assert page.text_content("#tour-at-alpha") == f"{math.degrees(alpha):.2f}°"
    assert page.text_content("#tour-at-length") == f"{p.length(alpha):.6f}"
    page.click("#tour-back")
    _idle(page, "tour")
    assert page.locator("#tour-at-box").is_hidden()


@pytest.mark.parametrize("typed", ["-1", "abc", "0"])
def test_a_bad_radius_shows_the_library_message_next_to_the_field(page, typed):
    page.fill("#tour-radius", typed)
    _idle(page, "tour")
    with pytest.raises(dubtour.DubtourError) as info:
        _solve(_tour_inputs(page))
    error = page.locator('[data-error-for="radius"]')
    assert error.is_visible() and error.text_content() == info.value.reason
    assert "invalid" in page.get_attribute("#tour-radius", "class")
    page.fill("#tour-radius", "1")
    _idle(page, "tour")
    assert error.is_hidden()


def test_import_a_mission_and_download_the_plan(page, shots, tmp_path):
    page.click("#tab-mission")
    _idle(page, "mission")
    page.set_input_files("#mission-file", str(EXAMPLES / "geographic.toml"))
    page.wait_for_function("() => document.querySelector('#mission-name').value === 'geographic'")
    _idle(page, "mission")
    spec = load_mission(EXAMPLES / "geographic.toml")
    result = spec.solve()
    assert page.text_content("#mission-length") == f"{result.length:.1f} m"
    rows = page.locator("#mission-targets tbody tr")
    assert rows.count() == len(spec.targets)
    assert page.locator("#mission-targets tbody tr >> nth=0 >> td.name").text_content() \
        == spec.targets[0].name
    with page.expect_download() as download:
        page.click("#export-plan")
    assert download.value.suggested_filename == "geographic.plan"
    plan = json.loads(Path(download.value.path()).read_text(encoding="utf-8"))
    # read independently: the QGroundControl plan's waypoints follow the solved track
    assert plan["fileType"] == "Plan" and plan["groundStation"] == "QGroundControl"
    items = plan["mission"]["items"]
    track = spec.track(result, 25.0)
    assert len(items) == len(track)
    first = items[0]["params"]
    lat, lon = spec.origin.to_latlon(*spec.start[:2])
    assert first[4] == pytest.approx(lat, abs=1e-6) and first[5] == pytest.approx(lon, abs=1e-6)
    page.screenshot(path=str(shots / "serve-mission.png"))


def test_mission_targets_added_edited_and_deleted(page):
    page.click("#tab-mission")
    _idle(page, "mission")
    count = page.locator("#mission-targets tbody tr").count()
    box = page.locator("#mission-map").bounding_box()
    page.mouse.click(box["x"] + 40, box["y"] + 40)  # an empty corner of the map
    _idle(page, "mission")
    assert page.locator("#mission-targets tbody tr").count() == count + 1
    assert not page.locator("#m-target").is_hidden()  # the new target is selected
    page.fill("#t-approach", "abc")
    _idle(page, "mission")
    error = page.locator("#t-errors .error")
    assert error.is_visible() and "'abc' is not a number followed by a unit" in \
        error.text_content()
    assert "invalid" in page.get_attribute("#t-approach", "class")
    page.fill("#t-approach", "100")
    _idle(page, "mission")
    assert error.is_hidden()
    page.click("#t-delete")
    _idle(page, "mission")
    assert page.locator("#mission-targets tbody tr").count() == count


def test_dragging_a_mission_target_shows_the_solved_length(page):
    page.click("#tab-mission")
    _idle(page, "mission")
    x, y = _centre(page, "#m-target-0")
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x - 60, y + 30, steps=10)
    page.mouse.up()
    _idle(page, "mission")
    assert "draft" not in page.text_content("#mission-summary")  # solved in full at the end
    cells = page.locator("#mission-targets tbody tr >> nth=0 >> td")
    moved_x, moved_y = float(cells.nth(2).text_content()), float(cells.nth(3).text_content())
    assert (moved_x, moved_y) != (800.0, 1200.0)
    # the page's opening mission (mission.js, DEFAULT) with the target where the table says
    spec = parse_mission({
        "vehicle": {"radius": "150 m", "speed": "20 m/s"},
        "start": {"x": "0 m", "y": "0 m", "heading": "90 deg"},
        "goal": {"x": "0 m", "y": "-300 m", "heading": "-90 deg"},
        "targets": [{"name": "T1", "x": f"{moved_x} m", "y": f"{moved_y} m"},
                    {"name": "T2", "x": "2000 m", "y": "1600 m", "approach": "300 m",
                     "depart": "200 m"},
                    {"name": "T3", "x": "2600 m", "y": "-400 m", "approach": "250 m",
                     "depart": "250 m", "heading": "180 deg"}],
        "planner": {"words": "all", "samples": 72}})
    assert page.text_content("#mission-length") == f"{spec.solve().length:.1f} m"


def test_a_mission_file_dropped_on_the_view_is_imported(page):
    page.click("#tab-mission")
    _idle(page, "mission")
    text = (EXAMPLES / "paper-d.toml").read_text(encoding="utf-8")
    drop = page.evaluate_handle("""(text) => {
        const data = new DataTransfer();
        data.items.add(new File([text], "paper-d.toml", { type: "text/plain" }));
        return data;
    }""", text)
    page.dispatch_event("#view-mission", "drop", {"dataTransfer": drop})
    page.wait_for_function("() => document.querySelector('#mission-name').value === 'paper-d'")
    _idle(page, "mission")
    want = load_mission(EXAMPLES / "paper-d.toml").solve()
    assert page.text_content("#mission-length") == f"{want.length:.1f} m"
    # a file that is not a mission: the reader's message, where the import is
    bad = page.evaluate_handle("""() => {
        const data = new DataTransfer();
        data.items.add(new File(["[vehicle\\n"], "broken.toml"));
        return data;
    }""")
    page.dispatch_event("#view-mission", "drop", {"dataTransfer": bad})
    error = page.locator('[data-error-for="import"]')
    error.wait_for(state="visible")
    assert error.text_content().startswith("line 1, column")
    assert page.input_value("#mission-name") == "paper-d"  # the mission shown is kept


def test_a_fixed_heading_turned_by_its_knob(page):
    page.click("#tab-mission")
    _idle(page, "mission")
    knob = page.locator("#m-target-2-heading")  # T3 of the opening mission: fixed, 180 deg
    assert knob.is_visible()
    kx, ky = _centre(page, "#m-target-2-heading")
    tx, ty = _centre(page, "#m-target-2")
    page.mouse.move(kx, ky)
    page.mouse.down()
    page.mouse.move(tx, ty - 44, steps=8)  # due north of the target
    page.mouse.up()
    _idle(page, "mission")
    page.locator("#mission-targets tbody tr >> nth=2").click()
    assert float(page.input_value("#t-heading")) == pytest.approx(90.0, abs=1.5)
    assert float(_cell(page, 2, "heading°")) == pytest.approx(
        float(page.input_value("#t-heading")), abs=0.01)  # the heading flown is the one set


def _cell(page, index: int, header: str) -> str:
    """The text of the per-target table's cell of target ``index`` (as given) under
    ``header``."""
    headers = page.locator("#mission-targets thead th").all_text_contents()
    row = page.locator(f'#mission-targets tbody tr[data-index="{index}"] >> td')
    return row.nth(headers.index(header)).text_content()


def _png() -> bytes:
    """A 1 x 1 grey PNG, made here (the tile server the test stands in for)."""
    import struct
    import zlib

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(
            ">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 1, 1, 8, 0, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(b"\x00\x80")) + chunk(b"IEND", b""))


def test_an_optional_tile_background(page):
    """Tiles come from the URL the user gives; the test answers them itself (no network)."""
    asked: list[str] = []

    def tile(route):
        asked.append(route.request.url)
        route.fulfill(status=200, content_type="image/png", body=_png())

    page.route("http://tiles.test/**", tile)
    page.click("#tab-mission")
    _idle(page, "mission")
    assert page.locator("#mission-map image.tile").count() == 0  # none without a URL
    page.set_input_files("#mission-file", str(EXAMPLES / "geographic.toml"))
    page.wait_for_function("() => document.querySelector('#mission-name').value === 'geographic'")
    _idle(page, "mission")
    page.fill("#m-tiles", "http://tiles.test/{z}/{x}/{y}.png")
    tiles = page.locator("#mission-map image.tile")
    tiles.first.wait_for(state="attached")
    assert 0 < tiles.count() <= 80
    page.wait_for_function("() => document.querySelectorAll('#mission-map image.tile').length"
                           " > 0")
    # the tile under the origin (home, at local 0, 0) is the one Web Mercator puts it in
    z = int(tiles.first.get_attribute("data-tile").split("/")[0])
    n = 2 ** z
    lat, lon = 47.1816, 7.4172
    tx = int((lon + 180) / 360 * n)
    ty = int((1 - math.asinh(math.tan(math.radians(lat))) / math.pi) / 2 * n)
    home = page.locator(f'#mission-map image.tile[data-tile="{z}/{tx}/{ty}"]')
    assert home.count() == 1
    # ... and it is drawn under the origin: where the grid's two axes cross
    axes = page.locator("#mission-map .grid line.axis")
    ox = oy = None
    for k in range(axes.count()):
        a = axes.nth(k)
        x1, y1, x2, y2 = (float(a.get_attribute(key)) for key in ("x1", "y1", "x2", "y2"))
        if x1 == x2:
            ox = x1
        if y1 == y2:
            oy = y1
    left, top, width, height = (float(home.get_attribute(k))
                                for k in ("x", "y", "width", "height"))
    assert left <= ox <= left + width and top <= oy <= top + height
    page.wait_for_timeout(200)
    assert any(url.endswith(f"/{z}/{tx}/{ty}.png") for url in asked)


def test_a_target_placed_by_latitude_and_longitude(page):
    page.click("#tab-mission")
    _idle(page, "mission")
    page.set_input_files("#mission-file", str(EXAMPLES / "geographic.toml"))
    page.wait_for_function("() => document.querySelector('#mission-name').value === 'geographic'")
    _idle(page, "mission")
    page.locator("#mission-targets tbody tr >> nth=0").click()
    assert page.locator("#t-lat").is_visible()
    assert float(page.input_value("#t-lat")) == pytest.approx(47.1995, abs=1e-7)
    page.fill("#t-lat", "47.2050")
    _idle(page, "mission")
    cells = page.locator("#mission-targets tbody tr >> nth=0 >> td")
    assert cells.nth(4).text_content() == "47.205000"  # lat, as the reader placed it
    assert cells.nth(5).text_content() == "7.424500"   # lon kept
    spec = load_mission(EXAMPLES / "geographic.toml")
    x, y = spec.origin.from_latlon(47.2050, 7.4245)
    assert float(cells.nth(2).text_content()) == pytest.approx(float(x), abs=0.05)
    assert float(cells.nth(3).text_content()) == pytest.approx(float(y), abs=0.05)
    assert float(page.input_value("#t-y")) == pytest.approx(float(y), abs=0.05)


# ------------------------------------------------- the order chosen, teams and footprints

SCRAMBLED = {  # five targets listed in a poor order: choosing it shortens the mission
    "vehicle": {"radius": "150 m", "speed": "20 m/s"},
    "start": {"x": "0 m", "y": "0 m", "heading": "90 deg"},
    "goal": {"x": "0 m", "y": "-300 m", "heading": "-90 deg"},
    "targets": [{"name": "far", "x": "3000 m", "y": "0 m"},
                {"name": "near", "x": "500 m", "y": "1000 m"},
                {"name": "east", "x": "2600 m", "y": "1400 m", "approach": "200 m"},
                {"name": "west", "x": "-800 m", "y": "600 m"},
                {"name": "south", "x": "1500 m", "y": "-1200 m", "heading": "180 deg"}],
    "planner": {"words": "all", "samples": 72},
}


def _open_scrambled(page, tmp_path) -> Path:
    from dubtour.serve.app import to_toml

    path = tmp_path / "scrambled.toml"
    path.write_text(to_toml(SCRAMBLED), encoding="utf-8")
    page.click("#tab-mission")
    _idle(page, "mission")
    page.set_input_files("#mission-file", str(path))
    page.wait_for_function("() => document.querySelector('#mission-name').value === 'scrambled'")
    _idle(page, "mission")
    return path


def _shown_length(page) -> float:
    return float(page.text_content("#mission-length").split()[0])


def test_optimize_order_shows_solve_mission_optimize(page, tmp_path):
    path = _open_scrambled(page, tmp_path)
    spec = load_mission(path)
    listed = spec.solve()
    assert _shown_length(page) == pytest.approx(listed.length, abs=0.05)
    page.select_option("#m-order", "optimize")
    _idle(page, "mission")
    assert "draft" not in page.text_content("#mission-summary")
    want = dubtour.solve_mission(spec.start, spec.goal, spec.targets, spec.vehicle.radius,
                                 samples=72, order="optimize")
    assert want.length < listed.length - 100  # the choice matters here
    assert page.text_content("#mission-length") == f"{want.length:.1f} m"
    names = [spec.targets[i].name for i in want.order]
    assert page.text_content("#mission-order") == " → ".join(names)
    assert page.text_content("#mission-bound") == f"{want.lower_bound:.1f} m"
    visits = page.locator("#mission-targets tbody tr >> td:nth-child(3)").all_text_contents()
    assert visits == names  # the table in flight order


def test_a_drag_under_optimize_order_ends_optimized(page, tmp_path):
    path = _open_scrambled(page, tmp_path)
    page.select_option("#m-order", "optimize")
    _idle(page, "mission")
    seen: list[str] = []
    page.on("request", lambda r: seen.append(r.post_data or "")
            if r.url.endswith("/api/mission") else None)
    x, y = _centre(page, "#m-target-0")  # "far"
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x - 120, y + 80, steps=12)
    page.mouse.up()
    _idle(page, "mission")
    bodies = [json.loads(s) for s in seen]
    drafts = [b for b in bodies if b["draft"]]
    assert drafts and all(b.get("routes") for b in drafts)  # cheap: the order kept...
    held = [b["hold"] for b in drafts if "hold" in b]  # ...and the headings far from it
    assert held and all(h[0] is None and sum(v is None for v in h) <= 3 for h in held)
    assert bodies[-1]["draft"] is False  # then the order chosen again
    assert "draft" not in page.text_content("#mission-summary")
    moved = (float(_cell(page, 0, "x m")), float(_cell(page, 0, "y m")))
    assert moved != (3000.0, 0.0)
    spec = load_mission(path)
    targets = [dubtour.Target(*moved, name="far")] + spec.targets[1:]
    want = dubtour.solve_mission(spec.start, spec.goal, targets, spec.vehicle.radius,
                                 samples=72, order="optimize")
    assert page.text_content("#mission-length") == f"{want.length:.1f} m"


def test_a_second_vehicle_splits_the_targets(page, tmp_path, shots):
    from dubtour.team import Vehicle, solve_team

    path = _open_scrambled(page, tmp_path)
    page.click("#m-add-vehicle")
    for key, value in {"name": "V2", "sx": "2500", "sy": "-600", "sh": "180",
                       "speed": "25"}.items():
        page.fill(f"#v2-{key}", value)
    page.select_option("#m-objective", "makespan")
    _idle(page, "mission")
    assert "draft" not in page.text_content("#mission-summary")
    spec = load_mission(path)
    team = [Vehicle(spec.start, spec.goal, radius=150.0, speed=20.0, name="V1"),
            Vehicle((2500.0, -600.0, math.pi), None, radius=150.0, speed=25.0, name="V2")]
    want = solve_team(team, spec.targets, objective="makespan")
    assert page.text_content("#mission-length") == f"{want.length:.1f} m"
    assert all(route.order for route in want.routes)  # both fly: two routes drawn
    for k in range(2):
        assert page.locator(f"#mission-map polyline.leg.vehicle-{k}").count() > 0
    rows = page.locator("#mission-vehicles tbody tr")
    assert rows.count() == 2
    lengths = page.locator("#mission-vehicles td.vehicle-length").all_text_contents()
    assert lengths == [f"{r.length:.1f}" for r in want.routes]
    legs = page.locator('#mission-legs tbody tr[data-vehicle="1"]')
    assert legs.count() >= 2 * len(want.routes[1].order) + 1 - sum(
        1 for i in want.routes[1].order if spec.targets[i].approach == 0)
    page.screenshot(path=str(shots / "serve-team.png"))
    page.click("#v2-delete")  # one vehicle again: the order as listed
    _idle(page, "mission")
    assert page.locator("#mission-map polyline.leg.vehicle-1").count() == 0
    assert page.text_content("#mission-length") == f"{spec.solve().length:.1f} m"


def test_a_footprint_is_drawn_and_flown_through(page):
    page.click("#tab-mission")
    _idle(page, "mission")
    page.locator('#mission-targets tbody tr[data-index="0"]').click()
    page.fill("#t-within", "200")
    _idle(page, "mission")
    disk = page.locator("#m-disk-0")
    assert disk.count() == 1
    # its radius on screen is 200 m at the map's scale (from two targets' handles)
    (ax, ay), (bx, by) = _centre(page, "#m-target-0"), _centre(page, "#m-target-1")
    scale = math.hypot(bx - ax, by - ay) / math.hypot(2000 - 800, 1600 - 1200)
    assert float(disk.get_attribute("r")) == pytest.approx(200 * scale, rel=0.02)
    spec = parse_mission({
        "vehicle": {"radius": "150 m", "speed": "20 m/s"},
        "start": {"x": "0 m", "y": "0 m", "heading": "90 deg"},
        "goal": {"x": "0 m", "y": "-300 m", "heading": "-90 deg"},
        "targets": [{"name": "T1", "x": "800 m", "y": "1200 m", "within": "200 m"},
                    {"name": "T2", "x": "2000 m", "y": "1600 m", "approach": "300 m",
                     "depart": "200 m"},
                    {"name": "T3", "x": "2600 m", "y": "-400 m", "approach": "250 m",
                     "depart": "250 m", "heading": "180 deg"}],
        "planner": {"words": "all", "samples": 72}})
    assert page.text_content("#mission-length") == f"{spec.solve().length:.1f} m"
    page.fill("#t-within", "-3 m")
    _idle(page, "mission")
    error = page.locator("#t-errors .error")
    assert error.is_visible() and "within" in error.text_content()


def test_start_and_goal_typed_in_latitude_and_longitude(page):
    page.click("#tab-mission")
    _idle(page, "mission")
    page.set_input_files("#mission-file", str(EXAMPLES / "geographic.toml"))
    page.wait_for_function("() => document.querySelector('#mission-name').value === 'geographic'")
    _idle(page, "mission")
    spec = load_mission(EXAMPLES / "geographic.toml")
    assert page.locator("#m-start-lat").is_visible()
    assert float(page.input_value("#m-start-lat")) == pytest.approx(47.1838, abs=1e-7)
    page.fill("#m-start-lat", "47.1900")
    _idle(page, "mission")
    x, y = spec.origin.from_latlon(47.1900, 7.4268)  # lon as it was
    assert float(page.input_value("#m-start-x")) == pytest.approx(float(x), abs=0.05)
    assert float(page.input_value("#m-start-y")) == pytest.approx(float(y), abs=0.05)
    moved = parse_mission(_geographic_with_start(47.1900, 7.4268))
    assert page.text_content("#mission-length") == f"{moved.solve().length:.1f} m"


def _geographic_with_start(lat: float, lon: float) -> dict:
    from dubtour.mission_file import tomllib  # tomli before Python 3.11

    doc = tomllib.loads((EXAMPLES / "geographic.toml").read_text(encoding="utf-8"))
    doc["start"] = {**{k: v for k, v in doc["start"].items() if k not in ("lat", "lon")},
                    "lat": lat, "lon": lon}
    return doc


def test_a_second_vehicle_placed_by_latitude_and_longitude(page):
    page.click("#tab-mission")
    _idle(page, "mission")
    page.set_input_files("#mission-file", str(EXAMPLES / "geographic.toml"))
    page.wait_for_function("() => document.querySelector('#mission-name').value === 'geographic'")
    _idle(page, "mission")
    page.click("#m-add-vehicle")
    _idle(page, "mission")
    assert page.locator("#v2-slat").is_visible()  # the mission has an origin
    page.fill("#v2-slat", "47.1700")
    page.fill("#v2-slon", "7.4500")
    _idle(page, "mission")
    spec = load_mission(EXAMPLES / "geographic.toml")
    x, y = spec.origin.from_latlon(47.17, 7.45)
    assert float(page.input_value("#v2-sx")) == pytest.approx(float(x), abs=0.05)
    assert float(page.input_value("#v2-sy")) == pytest.approx(float(y), abs=0.05)
    assert page.locator("#mission-vehicles tbody tr").count() == 2

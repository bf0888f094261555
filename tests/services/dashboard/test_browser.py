"""The dashboard page in Debian's headless Chromium (Playwright) against a live fleet of 2 robots: the page
loads, robots appear and move, the map canvas shows the map's cells and every robot's marker where it is,
the table has one row per robot, a click sends a goal the robot drives to, and a drag sets the boundary that
/api/status reports. The fleet is ``octofleet up`` when that command exists (else the same services in
this process, stepped in a thread); OCTOFLEET_BROWSER_FLEET=inprocess forces the latter. Every wait has a
timeout, and no test's waits add up to more than half the 600 s pytest timeout."""

from __future__ import annotations

import base64
import io
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import numpy as np
import pytest
from PIL import Image

from services.bus.zenoh_bus import free_tcp_port
from services.dashboard.fleet_view import FleetView
from services.dashboard.harness import DashboardThread, LocalFleet
from services.dashboard.render import FREE_RGB, OCCUPIED_RGB
from services.dashboard.settings import DashboardSettings

playwright_sync = pytest.importorskip("playwright.sync_api")

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
TOKEN = "browser-test-token"
ROBOTS = ["r1", "r2"]
RTF = 2.0
NEAR_M = 0.4
# Timeouts: Playwright's in milliseconds, the others in seconds. The longest chain of waits in one test, the
# fleet's start with the first test (help, up, launch, goto, three page waits), is 300 s at most; a whole
# run usually takes under a minute.
PAGE_TIMEOUT_MS = 30_000
LAUNCH_TIMEOUT_MS = 30_000
MOVE_TIMEOUT_MS = 90_000
HTTP_TIMEOUT_S = 5
HELP_TIMEOUT_S = 30
UP_TIMEOUT_S = 120
LOCAL_TIMEOUT_S = 60
API_TIMEOUT_S = 30
TRAIL_TIMEOUT_S = 90
DRIVE_TIMEOUT_S = 90
STOP_TIMEOUTS_S = (30, 10)  # after SIGTERM, then after SIGKILL
POLL_S = 0.25
# What the canvas must show: the page draws r1, r2 in its first two marker colours (static/app.js COLOURS),
# each a disc of at least MARKER_RADIUS_PX around the robot's position, and the map's cells 1:1 in colour.
MARKER_RGB = {"r1": (0x4D, 0xAB, 0xF7), "r2": (0xFF, 0x92, 0x2B)}
MARKER_RADIUS_PX = 5
MIN_MARKER_FRACTION = 0.25  # of the disc: the heading line, outline and label cover the rest
# Of the pixels a cell kind should colour, how many are (recall); of the pixels of its colour on the map,
# how many belong to its cells (precision). Grid lines, trails, the boundary and robots cover some.
MIN_RECALL = {"free": 0.9, "occupied": 0.6}
MIN_PRECISION = {"free": 0.95, "occupied": 0.9}
# Only the map is drawn in the free colour; the background's anti-aliased grid lines can take the occupied
# one, so occupied precision counts the map's rectangle alone.
ONLY_THE_MAPS = {"free": True, "occupied": False}
COLOUR_TOLERANCE = 1
ROWS_JS = "document.querySelectorAll('#robots tbody tr').length === ROWS"
ANY_ROWS_JS = "document.querySelectorAll('#robots tbody tr').length > 0"
TOAST_JS = "document.querySelector('#toast').textContent.{}"
READY_JS = "window.dashboard.state.map !== null && window.dashboard.state.snap !== null"
# In one go (so all of it is one frame): the map canvas and the page's own map picture as PNGs, and where
# the page drew the map and each robot, in CSS pixels of the canvas.
CANVAS_JS = """() => {
  const d = window.dashboard, s = d.state, m = s.map;
  const picture = document.createElement("canvas");
  picture.width = m.nx; picture.height = m.ny;
  picture.getContext("2d").drawImage(m.bitmap, 0, 0);
  const corner = d.toCanvas(m.origin[0], m.origin[1] + m.ny * m.res);
  return {
    canvas: document.getElementById("map").toDataURL("image/png"),
    dpr: window.devicePixelRatio || 1,
    map: {picture: picture.toDataURL("image/png"), corner, cell_px: s.frame.s * m.res, nx: m.nx, ny: m.ny},
    robots: s.snap.robots.map((r) => ({name: r.name, at: d.toCanvas(r.pose.x, r.pose.y)})),
  };
}"""
ROWS_OF_TABLE_JS = """() => [...document.querySelectorAll('#robots tbody tr')]
  .map((tr) => [tr.dataset.robot, tr.cells[1].textContent])"""
PROMPTS: list[str] = []  # the page's dialogs (the token prompt)
UP_COMMAND = Path(__file__).resolve().parents[3] / "services" / "commands" / "up.py"

pytestmark = pytest.mark.skipif(not Path(CHROMIUM).exists(), reason="needs Debian's chromium")


def wait_for(predicate, timeout_s: float, what: str):
    """Poll ``predicate`` until it returns a truthy value (returned); fail after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            value = predicate()
        except (httpx.HTTPError, ValueError, KeyError):
            value = None
        if value:
            return value
        time.sleep(POLL_S)
    pytest.fail(f"timed out after {timeout_s:.0f} s waiting for {what}")


def _use_up() -> bool:
    """Return True when ``octofleet up`` exists and takes --dashboard-port."""
    if os.environ.get("OCTOFLEET_BROWSER_FLEET") == "inprocess" or not UP_COMMAND.exists():
        return False
    cmd = [sys.executable, "-m", "services.cli", "up", "--help"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=HELP_TIMEOUT_S)
    return out.returncode == 0 and "--dashboard-port" in out.stdout


def _stop_group(proc: subprocess.Popen) -> None:
    """SIGTERM the fleet's process group, then SIGKILL it if it lingers."""
    for sig, wait_s in zip((signal.SIGTERM, signal.SIGKILL), STOP_TIMEOUTS_S, strict=True):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=wait_s)
            return
        except subprocess.TimeoutExpired:
            continue


@pytest.fixture(scope="module")
def dashboard(tmp_path_factory) -> Iterator[str]:
    """Yield the base URL of a dashboard on a live 2-robot thesis-multi fleet."""
    port = free_tcp_port()
    base = f"http://127.0.0.1:{port}"
    if _use_up():
        yield from _up_fleet(port, base, tmp_path_factory.mktemp("up"))
    else:
        yield from _local_fleet(port, base)


def _up_fleet(port: int, base: str, runs: Path) -> Iterator[str]:
    cmd = [sys.executable, "-m", "services.cli", "up", "--world", "thesis-multi"]
    cmd += ["--robots", str(len(ROBOTS)), "--dashboard-port", str(port), "--rtf", str(RTF)]
    cmd += ["--fleet", "browser", "--runs-dir", str(runs)]
    log = (runs / "up.log").open("w")
    env = {**os.environ, "OCTOFLEET_TOKEN": TOKEN}
    proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        wait_for(lambda: _robot_names(base) == ROBOTS, UP_TIMEOUT_S, "2 robots")
        yield base
    finally:
        _stop_group(proc)
        log.close()


def _local_fleet(port: int, base: str) -> Iterator[str]:
    fleet = LocalFleet(robots=len(ROBOTS))
    view = FleetView(fleet.bus, fleet.fleet)
    server = DashboardThread(DashboardSettings(fleet=fleet.fleet, port=port, token=TOKEN), view)
    try:
        server.start()
        fleet.start(rtf=RTF)
        wait_for(lambda: _robot_names(base) == ROBOTS, LOCAL_TIMEOUT_S, "2 robots")
        yield base
        assert fleet.errors == []
    finally:
        server.stop()
        view.close()
        fleet.close()


@pytest.fixture(scope="module")
def page(dashboard: str):
    """Yield a Chromium page on the dashboard; the token prompt is answered (and counted)."""
    with playwright_sync.sync_playwright() as pw:
        browser = pw.chromium.launch(
            executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True, timeout=LAUNCH_TIMEOUT_MS
        )
        try:
            pg = browser.new_page(viewport={"width": 1500, "height": 900})
            pg.set_default_timeout(PAGE_TIMEOUT_MS)  # every implicit wait (locators, navigation)
            pg.on("dialog", lambda d: (PROMPTS.append(d.message), d.accept(TOKEN)))
            pg.goto(dashboard, timeout=PAGE_TIMEOUT_MS)
            yield pg
        finally:
            browser.close()


def _robots(base: str) -> dict[str, dict]:
    """Return every robot (with its trail) by name, from the REST API."""
    return {r["name"]: r for r in httpx.get(f"{base}/api/robots?trail=1000", timeout=HTTP_TIMEOUT_S).json()}


def _robot_names(base: str) -> list[str]:
    """Return the names of the robots in the fleet, from the REST API."""
    return [r["name"] for r in httpx.get(f"{base}/api/robots", timeout=HTTP_TIMEOUT_S).json()]


def _status(base: str) -> dict:
    """Return /api/status."""
    return httpx.get(f"{base}/api/status", timeout=HTTP_TIMEOUT_S).json()


def _decode(data_url: str) -> np.ndarray:
    """Return the RGB pixels (rows, columns, 3) of a PNG data URL."""
    png = base64.b64decode(data_url.split(",", 1)[1])
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def _is(rgb: np.ndarray, colour: tuple[int, int, int]) -> np.ndarray:
    """Return the mask of the pixels of ``colour`` (within COLOUR_TOLERANCE per channel)."""
    return np.all(np.abs(rgb - np.array(colour)) <= COLOUR_TOLERANCE, axis=-1)


def _frame(page) -> dict:
    """Return one frame of the map canvas: its pixels, the page's map picture, map and robot places."""
    page.wait_for_function(READY_JS, timeout=PAGE_TIMEOUT_MS)
    frame = page.evaluate(CANVAS_JS)
    frame["canvas"] = _decode(frame["canvas"])
    frame["map"]["picture"] = _decode(frame["map"]["picture"])
    return frame


def _canvas_point(page, x: float, y: float) -> tuple[float, float]:
    """Return the page coordinates of the root-frame point (x, y) on the map canvas."""
    box = page.locator("#map").bounding_box()
    px, py = page.evaluate("([x, y]) => window.dashboard.toCanvas(x, y)", [x, y])
    return box["x"] + px, box["y"] + py


def test_page_loads_and_shows_both_robots(page):
    assert page.title() == "OctoFleet dashboard"
    page.wait_for_selector("#conn.on", timeout=PAGE_TIMEOUT_MS)
    page.wait_for_function(ROWS_JS.replace("ROWS", str(len(ROBOTS))), timeout=PAGE_TIMEOUT_MS)
    names = page.locator("#robots tbody tr td:nth-child(2)").all_inner_texts()
    assert names == ROBOTS
    page.wait_for_function("window.dashboard.state.map !== null", timeout=PAGE_TIMEOUT_MS)


def test_robots_move_on_the_page(page):
    start = page.evaluate("window.dashboard.state.snap.robots.map(r => [r.pose.x, r.pose.y])")
    page.wait_for_function(
        """(start) => window.dashboard.state.snap.robots.some((r, i) =>
            Math.hypot(r.pose.x - start[i][0], r.pose.y - start[i][1]) > 0.3)""",
        arg=start,
        timeout=MOVE_TIMEOUT_MS,
    )
    before = page.evaluate("window.dashboard.state.snapshots")
    time.sleep(2.0)
    assert page.evaluate("window.dashboard.state.snapshots") - before >= 4  # pushed at >= 2 Hz
    page.wait_for_function("window.dashboard.state.snap.history.length >= 2", timeout=PAGE_TIMEOUT_MS)


def _map_rect(frame: dict) -> tuple[float, float, float, float]:
    """Return the canvas pixels (left, top, right, bottom) the page drew its map picture into."""
    m, dpr = frame["map"], frame["dpr"]
    left, top = (v * dpr for v in m["corner"])
    side = m["cell_px"] * dpr
    return left, top, left + m["nx"] * side, top + m["ny"] * side


def _expected_map(frame: dict) -> tuple[np.ndarray, np.ndarray]:
    """Return what the canvas should show of the map (each pixel its cell's colour) and where it applies."""
    rgb, picture = frame["canvas"], frame["map"]["picture"]
    left, top, _, _ = _map_rect(frame)
    side = frame["map"]["cell_px"] * frame["dpr"]
    rows, cols = np.indices(rgb.shape[:2])
    i = np.floor((rows + 0.5 - top) / side).astype(int)
    j = np.floor((cols + 0.5 - left) / side).astype(int)
    covered = (i >= 0) & (i < picture.shape[0]) & (j >= 0) & (j < picture.shape[1])
    expected = picture[np.clip(i, 0, picture.shape[0] - 1), np.clip(j, 0, picture.shape[1] - 1)]
    return expected, covered


@pytest.mark.parametrize(("kind", "colour"), [("free", FREE_RGB), ("occupied", OCCUPIED_RGB)])
def test_canvas_draws_the_map_cells_where_they_are(page, kind, colour):
    f = _frame(page)
    expected, covered = _expected_map(f)
    want = _is(expected, colour) & covered
    found = _is(f["canvas"], colour)
    got = found if ONLY_THE_MAPS[kind] else found & covered
    assert want.any(), f"the page's map has no {kind} cells"
    hits = (want & got).sum()
    recall, precision = hits / want.sum(), hits / max(1, got.sum())
    drawn = f"{kind}: {recall:.0%} of its cells' pixels drawn so, {precision:.0%} of such pixels its cells'"
    assert recall >= MIN_RECALL[kind] and precision >= MIN_PRECISION[kind], drawn
    print(drawn)


def marker_fractions(frame: dict, colours: dict[str, tuple[int, int, int]]) -> dict[str, float]:
    """Return per robot the fraction of the disc around where the page drew it that is in its colour."""
    rgb, dpr = frame["canvas"], frame["dpr"]
    rows, cols = np.indices(rgb.shape[:2])
    out = {}
    for robot in frame["robots"]:
        x, y = (v * dpr for v in robot["at"])
        disc = (cols + 0.5 - x) ** 2 + (rows + 0.5 - y) ** 2 <= (MARKER_RADIUS_PX * dpr) ** 2
        out[robot["name"]] = (_is(rgb, colours[robot["name"]]) & disc).sum() / disc.sum()
    return out


def test_canvas_draws_every_robot_where_it_is(page):
    f = _frame(page)
    assert [r["name"] for r in f["robots"]] == ROBOTS
    at = {r["name"]: r["at"] for r in f["robots"]}
    for name, fraction in marker_fractions(f, MARKER_RGB).items():
        assert fraction >= MIN_MARKER_FRACTION, f"{name} at {at[name]}: {fraction:.0%} its colour"
        print(f"{name}: {fraction:.0%} of the disc in its colour")


def test_table_has_one_row_per_robot(page, dashboard):
    fleet = _robot_names(dashboard)
    assert fleet == ROBOTS
    page.wait_for_function(ANY_ROWS_JS, timeout=PAGE_TIMEOUT_MS)
    rows = page.evaluate(ROWS_OF_TABLE_JS)
    assert rows == [[name, name] for name in fleet], f"table rows {rows} for the fleet {fleet}"


def _trail_target(robot: dict) -> tuple[float, float] | None:
    """Return a point the robot already drove through, 1.0-2.5 m from where it is (None if none yet)."""
    here = (robot["pose"]["x"], robot["pose"]["y"])
    far = [p for p in robot.get("trail", []) if 1.0 <= math.dist(p, here) <= 2.5]
    return tuple(min(far, key=lambda p: abs(math.dist(p, here) - 1.5))) if far else None


def test_click_sends_a_goal_the_robot_drives_to(page, dashboard):
    name = page.evaluate("window.dashboard.state.selected")
    assert name == "r1"
    target = wait_for(lambda: _trail_target(_robots(dashboard)[name]), TRAIL_TIMEOUT_S, f"{name} to move 1 m")
    page.mouse.click(*_canvas_point(page, *target))
    page.wait_for_function(TOAST_JS.format("includes('sent to r1')"), timeout=PAGE_TIMEOUT_MS)
    assert len(PROMPTS) == 1  # the token was asked for once
    sent = page.locator("#toast").inner_text()

    def goal_set():
        g = _robots(dashboard)[name]["goal"]
        return g is not None and math.dist((g["x"], g["y"]), target) < 0.15

    wait_for(goal_set, API_TIMEOUT_S, f"{name}'s goal to become the clicked point ({sent})")

    def arrived():
        p = _robots(dashboard)[name]["pose"]
        return math.dist((p["x"], p["y"]), target) < NEAR_M

    wait_for(arrived, DRIVE_TIMEOUT_S, f"{name} to reach {target}")


def test_drag_sets_the_boundary_status_reports(page, dashboard):
    corners = wait_for(
        lambda: _status(dashboard)["boundary_published"]["corners"], API_TIMEOUT_S, "a published boundary"
    )
    xs, ys = [c[0] for c in corners], [c[1] for c in corners]
    lo = (min(xs) + 0.2 * (max(xs) - min(xs)), min(ys) + 0.25 * (max(ys) - min(ys)))
    hi = (max(xs) - 0.15 * (max(xs) - min(xs)), max(ys) - 0.2 * (max(ys) - min(ys)))
    page.mouse.move(*_canvas_point(page, lo[0], hi[1]))
    page.mouse.down()
    page.mouse.move(*_canvas_point(page, hi[0], lo[1]), steps=12)
    page.mouse.up()
    page.wait_for_function(TOAST_JS.format("startsWith('boundary set')"), timeout=PAGE_TIMEOUT_MS)

    def boundary_changed():
        b = _status(dashboard)["boundary"]
        got = (*b["min"][:2], *b["max"][:2])
        return all(abs(g - w) < 0.05 for g, w in zip(got, (*lo, *hi), strict=True))

    wait_for(boundary_changed, API_TIMEOUT_S, f"/api/status to report the dragged boundary {lo}..{hi}")
    assert len(PROMPTS) == 1


def test_screenshot_shows_the_map_and_both_robots(page, tmp_path_factory):
    time.sleep(2.5)  # the boundary's re-publication and one more map refresh
    out = tmp_path_factory.mktemp("artifacts") / "dashboard.png"
    page.screenshot(path=str(out), full_page=True)
    box = page.locator("#map").bounding_box()
    shot = np.asarray(Image.open(out).convert("RGB")).astype(int)
    top, left = int(box["y"]), int(box["x"])
    map_area = shot[top : top + int(box["height"]), left : left + int(box["width"])]
    for name, colour in {"free": FREE_RGB, "occupied": OCCUPIED_RGB, **MARKER_RGB}.items():
        assert _is(map_area, colour).any(), f"the screenshot's map shows no {name} pixels"
    keep = os.environ.get("OCTOFLEET_ARTIFACTS")
    if keep:
        Path(keep).mkdir(parents=True, exist_ok=True)
        shutil.copy(out, Path(keep) / out.name)
    print(f"screenshot: {out}")

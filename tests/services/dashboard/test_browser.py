"""The dashboard page in Debian's headless Chromium (Playwright) against a live fleet of 2 robots: the page
loads, robots appear and move, a click sends a goal the robot drives to, and a drag sets the boundary that
/api/status reports. The fleet is ``octofleet up`` when that command exists (else the same services in
this process, stepped in a thread); OCTOFLEET_BROWSER_FLEET=inprocess forces the latter."""

from __future__ import annotations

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
import pytest

from services.bus.zenoh_bus import free_tcp_port
from services.dashboard.fleet_view import FleetView
from services.dashboard.harness import DashboardThread, LocalFleet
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
RTF = 2.0
NEAR_M = 0.4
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
        time.sleep(0.25)
    pytest.fail(f"timed out after {timeout_s:.0f} s waiting for {what}")


def _use_up() -> bool:
    """Return True when ``octofleet up`` exists and takes --dashboard-port."""
    if os.environ.get("OCTOFLEET_BROWSER_FLEET") == "inprocess" or not UP_COMMAND.exists():
        return False
    out = subprocess.run(
        [sys.executable, "-m", "services.cli", "up", "--help"], capture_output=True, text=True, timeout=60
    )
    return out.returncode == 0 and "--dashboard-port" in out.stdout


def _stop_group(proc: subprocess.Popen) -> None:
    """SIGTERM the fleet's process group, then SIGKILL it if it lingers."""
    for sig, wait_s in ((signal.SIGTERM, 30), (signal.SIGKILL, 10)):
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
    cmd = [sys.executable, "-m", "services.cli", "up", "--world", "thesis-multi", "--robots", "2"]
    cmd += ["--dashboard-port", str(port), "--rtf", str(RTF), "--fleet", "browser", "--runs-dir", str(runs)]
    log = (runs / "up.log").open("w")
    env = {**os.environ, "OCTOFLEET_TOKEN": TOKEN}
    proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        wait_for(lambda: len(httpx.get(f"{base}/api/robots", timeout=5).json()) == 2, 180, "2 robots")
        yield base
    finally:
        _stop_group(proc)
        log.close()


def _local_fleet(port: int, base: str) -> Iterator[str]:
    fleet = LocalFleet(robots=2)
    view = FleetView(fleet.bus, fleet.fleet)
    server = DashboardThread(DashboardSettings(fleet=fleet.fleet, port=port, token=TOKEN), view)
    try:
        server.start()
        fleet.start(rtf=RTF)
        wait_for(lambda: len(httpx.get(f"{base}/api/robots", timeout=5).json()) == 2, 60, "2 robots")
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
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        try:
            pg = browser.new_page(viewport={"width": 1500, "height": 900})
            pg.set_default_timeout(30_000)
            pg.on("dialog", lambda d: (PROMPTS.append(d.message), d.accept(TOKEN)))
            pg.goto(dashboard)
            yield pg
        finally:
            browser.close()


def _robots(base: str) -> dict[str, dict]:
    return {r["name"]: r for r in httpx.get(f"{base}/api/robots?trail=1000", timeout=5).json()}


def _canvas_point(page, x: float, y: float) -> tuple[float, float]:
    """Return the page coordinates of the root-frame point (x, y) on the map canvas."""
    box = page.locator("#map").bounding_box()
    px, py = page.evaluate("([x, y]) => window.dashboard.toCanvas(x, y)", [x, y])
    return box["x"] + px, box["y"] + py


def test_page_loads_and_shows_both_robots(page):
    assert page.title() == "OctoFleet dashboard"
    page.wait_for_selector("#conn.on")
    page.wait_for_function("document.querySelectorAll('#robots tbody tr').length === 2")
    names = page.locator("#robots tbody tr td:nth-child(2)").all_inner_texts()
    assert names == ["r1", "r2"]
    page.wait_for_function("window.dashboard.state.map !== null")


def test_robots_move_on_the_page(page):
    start = page.evaluate("window.dashboard.state.snap.robots.map(r => [r.pose.x, r.pose.y])")
    page.wait_for_function(
        """(start) => window.dashboard.state.snap.robots.some((r, i) =>
            Math.hypot(r.pose.x - start[i][0], r.pose.y - start[i][1]) > 0.3)""",
        arg=start,
        timeout=90_000,
    )
    before = page.evaluate("window.dashboard.state.snapshots")
    time.sleep(2.0)
    assert page.evaluate("window.dashboard.state.snapshots") - before >= 4  # pushed at >= 2 Hz
    page.wait_for_function("window.dashboard.state.snap.history.length >= 2")


def _trail_target(robot: dict) -> tuple[float, float] | None:
    """Return a point the robot already drove through, 1.0-2.5 m from where it is (None if none yet)."""
    here = (robot["pose"]["x"], robot["pose"]["y"])
    far = [p for p in robot.get("trail", []) if 1.0 <= math.dist(p, here) <= 2.5]
    return tuple(min(far, key=lambda p: abs(math.dist(p, here) - 1.5))) if far else None


def test_click_sends_a_goal_the_robot_drives_to(page, dashboard):
    name = page.evaluate("window.dashboard.state.selected")
    assert name == "r1"
    target = wait_for(lambda: _trail_target(_robots(dashboard)[name]), 120, f"{name} to move 1 m")
    page.mouse.click(*_canvas_point(page, *target))
    page.wait_for_function("document.querySelector('#toast').textContent.includes('sent to r1')")
    assert len(PROMPTS) == 1  # the token was asked for once
    sent = page.locator("#toast").inner_text()

    def goal_set():
        g = _robots(dashboard)[name]["goal"]
        return g is not None and math.dist((g["x"], g["y"]), target) < 0.15

    wait_for(goal_set, 30, f"{name}'s goal to become the clicked point ({sent})")

    def arrived():
        p = _robots(dashboard)[name]["pose"]
        return math.dist((p["x"], p["y"]), target) < NEAR_M

    wait_for(arrived, 120, f"{name} to reach {target}")


def test_drag_sets_the_boundary_status_reports(page, dashboard):
    corners = wait_for(
        lambda: httpx.get(f"{dashboard}/api/status", timeout=5).json()["boundary_published"]["corners"],
        30,
        "a published boundary",
    )
    xs, ys = [c[0] for c in corners], [c[1] for c in corners]
    lo = (min(xs) + 0.2 * (max(xs) - min(xs)), min(ys) + 0.25 * (max(ys) - min(ys)))
    hi = (max(xs) - 0.15 * (max(xs) - min(xs)), max(ys) - 0.2 * (max(ys) - min(ys)))
    page.mouse.move(*_canvas_point(page, lo[0], hi[1]))
    page.mouse.down()
    page.mouse.move(*_canvas_point(page, hi[0], lo[1]), steps=12)
    page.mouse.up()
    page.wait_for_function("document.querySelector('#toast').textContent.startsWith('boundary set')")

    def boundary_changed():
        b = httpx.get(f"{dashboard}/api/status", timeout=5).json()["boundary"]
        got = (*b["min"][:2], *b["max"][:2])
        return all(abs(g - w) < 0.05 for g, w in zip(got, (*lo, *hi), strict=True))

    wait_for(boundary_changed, 30, f"/api/status to report the dragged boundary {lo}..{hi}")
    assert len(PROMPTS) == 1


def test_screenshot(page, tmp_path_factory):
    time.sleep(2.5)  # the boundary's re-publication and one more map refresh
    out = tmp_path_factory.mktemp("artifacts") / "dashboard.png"
    page.screenshot(path=str(out), full_page=True)
    assert out.stat().st_size > 10_000
    keep = os.environ.get("OCTOFLEET_ARTIFACTS")
    if keep:
        Path(keep).mkdir(parents=True, exist_ok=True)
        shutil.copy(out, Path(keep) / out.name)
    print(f"screenshot: {out}")

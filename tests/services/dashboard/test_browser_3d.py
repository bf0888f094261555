"""The dashboard's 3D view in Debian's headless Chromium (Playwright, WebGL on SwiftShader) against a live
fleet of 2 robots (test_browser's fleet fixture): the 2D map stays the default and three.js loads only on
the click on "3D"; then the canvas's pixels show the merged map's voxels in the height colour map (several
heights, the background not all) and each robot's marker where the camera projects it; a drag orbits and
the wheel zooms; with an empty map (the voxels route answering 404) no voxel colour is drawn while the
robots still are; back to 2D, the 3D view stops. One screenshot of the 3D view is checked, and written to
docs/img/dashboard-3d.png when OCTOFLEET_DOCS_SCREENSHOTS is set. Every wait has a timeout."""

from __future__ import annotations

import json
import os
import shutil
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from .test_browser import (
    CHROMIUM,
    CHROMIUM_ARGS,
    LAUNCH_TIMEOUT_MS,
    MARKER_RGB,
    PAGE_TIMEOUT_MS,
    PROMPTS,
    ROBOTS,
    TOKEN,
    _decode,
    _is,
    dashboard,  # noqa: F401 (the module's live fleet and dashboard)
    playwright_sync,
)

pytestmark = pytest.mark.skipif(not Path(CHROMIUM).exists(), reason="needs Debian's chromium")

# WebGL without a GPU: ANGLE on SwiftShader (Chromium refuses the software fallback without the flag).
WEBGL_ARGS = [a for a in CHROMIUM_ARGS if a != "--disable-gpu"] + [
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
]
VIEWPORT = {"width": 1250, "height": 875}
SCREENSHOT_SIZE = (1000, 700)  # the viewport scaled down, for the README
DOCS_IMG = Path(__file__).resolve().parents[3] / "docs" / "img" / "dashboard-3d.png"
VOXELS_TIMEOUT_MS = 60_000
DOCS_EXPLORED_JS = "window.dashboard.state.snap.explored_percent >= 90"
DOCS_EXPLORED_TIMEOUT_MS = 200_000
DOCS_SETTLE_S = 3.5
# The height colour map of static/view3d.js (HEIGHT_COLOURS) and its face shades (SHADES): the voxels are
# unlit, so each voxel pixel is exactly round(band colour x shade), within COLOUR_TOLERANCE.
HEIGHT_COLOURS = ["#440154", "#482878", "#3e4989", "#31688e", "#26828e", "#1f9e89", "#35b779", "#6ece58",
                  "#b5de2b", "#fde725"]  # fmt: skip
SHADES = (1.0, 0.8, 0.65, 0.45)
BACKGROUND_RGB = (0x0D, 0x0F, 0x12)
COLOUR_TOLERANCE = 1
MIN_VOXEL_FRACTION = 0.05  # of the canvas: observed about a third after the 10 s warm-up
MIN_BANDS = 4  # distinct heights seen: the floor and the walls' bands
MIN_BAND_PIXELS = 30
MAX_BACKGROUND_FRACTION = 0.9
MIN_EMPTY_BACKGROUND_FRACTION = 0.7  # with no voxels: the grid, boundary, robots and trails cover the rest
# Each robot's marker: of a disc around the middle of its body (MARKER_DISC of the body's radius on screen,
# at least MARKER_RADIUS_PX), at least MIN_MARKER_FRACTION in its colour (the heading mark covers some).
MARKER_RADIUS_PX = 3
MARKER_DISC = 0.6
MIN_MARKER_FRACTION = 0.5
ORBIT_DRAG_PX = 150
MIN_ORBIT_RAD = 0.3
WHEEL_PX = 500
VOXELS_ROUTE = "**/api/map/voxels*"
EMPTY_404 = {"detail": "the merged map has no occupied voxels", "status": 404}
_READY_3D_TEMPLATE = """() => {
  const d = window.dashboard3d;
  return d && d.stats.voxels >= %d && d.stats.frames > 0 && window.dashboard.state.snap?.robots.length === 2;
}"""
READY_3D_JS = _READY_3D_TEMPLATE % 1
# The colour test judges a map, not a start: under load the fleet can be seconds into its run when the 3D view
# first has voxels (1951 voxels drew 2 % of the canvas in one full-suite run), so it waits for this many.
MIN_VOXELS_DRAWN = 8000
READY_DRAWN_JS = _READY_3D_TEMPLATE % MIN_VOXELS_DRAWN
# In one go (one frame): the 3D canvas as PNG, the view's stats, the camera, and each robot's projection.
CANVAS_3D_JS = """() => {
  const d = window.dashboard3d;
  return {
    canvas: document.getElementById("map3d").toDataURL("image/png"),
    dpr: window.devicePixelRatio || 1,
    stats: {...d.stats},
    camera: d.camera(),
    robots: d.robots(),
  };
}"""
WEBGL_JS = """() => {
  const gl = document.createElement("canvas").getContext("webgl2");
  if (!gl) return null;
  const info = gl.getExtension("WEBGL_debug_renderer_info");
  return info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
}"""


def _rgb(hex_colour: str) -> np.ndarray:
    return np.array([int(hex_colour[i : i + 2], 16) for i in (1, 3, 5)], dtype=float)


def voxel_colours() -> list[list[tuple[int, int, int]]]:
    """Return, per height band, the exact colours its faces are drawn in."""
    return [
        [tuple(int(v) for v in np.round(_rgb(c) / 255 * s * 255)) for s in SHADES] for c in HEIGHT_COLOURS
    ]


def band_masks(rgb: np.ndarray) -> list[np.ndarray]:
    """Return, per height band, the mask of the pixels in one of its colours."""
    return [np.logical_or.reduce([_near(rgb, c) for c in band]) for band in voxel_colours()]


def _near(rgb: np.ndarray, colour) -> np.ndarray:
    return np.all(np.abs(rgb - np.array(colour)) <= COLOUR_TOLERANCE, axis=-1)


@pytest.fixture(scope="module")
def page3d(dashboard):  # noqa: F811
    """Yield a Chromium page (with WebGL) on the dashboard; the token prompt is answered."""
    with playwright_sync.sync_playwright() as pw:
        browser = pw.chromium.launch(
            executable_path=CHROMIUM, args=WEBGL_ARGS, headless=True, timeout=LAUNCH_TIMEOUT_MS
        )
        try:
            pg = browser.new_page(viewport=VIEWPORT)
            pg.set_default_timeout(PAGE_TIMEOUT_MS)
            errors: list[str] = []
            pg.on("pageerror", lambda e: errors.append(str(e)))
            pg.on("dialog", lambda d: (PROMPTS.append(d.message), d.accept(TOKEN)))
            pg.goto(dashboard, timeout=PAGE_TIMEOUT_MS)
            pg.wait_for_function("window.dashboard.state.map !== null", timeout=PAGE_TIMEOUT_MS)
            yield pg
            assert errors == [], errors
        finally:
            browser.close()


def _frame3d(page) -> dict:
    """Return one frame of the 3D canvas: its pixels (device px), stats, camera and robot projections."""
    frame = page.evaluate(CANVAS_3D_JS)
    frame["canvas"] = _decode(frame["canvas"])
    return frame


def _wait_frames_after(page, frames: int) -> None:
    """Wait until the 3D view drew a frame after ``frames``."""
    page.wait_for_function("(n) => window.dashboard3d.stats.frames > n", arg=frames, timeout=PAGE_TIMEOUT_MS)


def _markers(frame: dict) -> dict[str, float]:
    """Return, per robot, the fraction of a small disc around its projected marker in its colour."""
    rgb, dpr = frame["canvas"], frame["dpr"]
    rows, cols = np.indices(rgb.shape[:2])
    out = {}
    for robot in frame["robots"]:
        x, y = (v * dpr for v in robot["at"])
        radius = max(MARKER_RADIUS_PX, MARKER_DISC * robot["radius_px"]) * dpr
        disc = (cols + 0.5 - x) ** 2 + (rows + 0.5 - y) ** 2 <= radius**2
        out[robot["name"]] = (_is(rgb, MARKER_RGB[robot["name"]]) & disc).sum() / max(1, disc.sum())
    return out


def test_webgl_is_available(page3d):
    renderer = page3d.evaluate(WEBGL_JS)
    assert renderer, "no WebGL 2 context in headless Chromium"
    print(f"WebGL renderer: {renderer}")


def test_the_colour_map_is_distinct_from_background_and_markers():
    colours = [c for band in voxel_colours() for c in band]
    assert len(set(colours)) == len(HEIGHT_COLOURS) * len(SHADES)
    for other in [BACKGROUND_RGB, *MARKER_RGB.values()]:
        assert all(np.abs(np.array(c) - other).max() > 2 * COLOUR_TOLERANCE for c in colours), other


def test_2d_is_the_default_and_three_js_loads_on_demand(page3d):
    assert page3d.locator("#map").is_visible() and not page3d.locator("#map3d").is_visible()
    assert page3d.get_attribute("#view-2d", "aria-pressed") == "true"
    assert page3d.get_attribute("#view-3d", "aria-pressed") == "false"
    assert page3d.evaluate("window.dashboard3d === undefined")
    scripts = page3d.evaluate("performance.getEntriesByType('resource').map((e) => e.name)")
    assert not any("vendor/three" in s for s in scripts), scripts


def test_3d_canvas_draws_the_voxels_coloured_by_height(page3d):
    page3d.click("#view-3d")
    page3d.wait_for_function(READY_DRAWN_JS, timeout=VOXELS_TIMEOUT_MS)
    frames = page3d.evaluate("window.dashboard3d.stats.frames")
    page3d.evaluate("window.dashboard3d.render()")
    _wait_frames_after(page3d, frames)
    assert page3d.locator("#map3d").is_visible()
    assert page3d.get_attribute("#view-3d", "aria-pressed") == "true"
    assert page3d.evaluate("getComputedStyle(document.getElementById('map')).visibility") == "hidden"
    f = _frame3d(page3d)
    rgb = f["canvas"]
    masks = band_masks(rgb)
    voxel = np.logical_or.reduce(masks)
    fraction = voxel.mean()
    bands = [i for i, m in enumerate(masks) if m.sum() >= MIN_BAND_PIXELS]
    background = _near(rgb, BACKGROUND_RGB).mean()
    drawn = (
        f"{f['stats']['voxels']} voxels ({f['stats']['faces']} faces): {fraction:.0%} of the canvas in voxel"
        f" colours, height bands {bands}, background {background:.0%}"
    )
    assert fraction >= MIN_VOXEL_FRACTION and len(bands) >= MIN_BANDS, drawn
    assert background <= MAX_BACKGROUND_FRACTION, drawn
    markers = _markers(f)
    assert [r["name"] for r in f["robots"]] == ROBOTS
    assert all(v >= MIN_MARKER_FRACTION for v in markers.values()), f"robot markers {markers}; {drawn}"
    print(drawn, f"markers {markers}")


def test_3d_view_orbits_with_a_drag_and_zooms_with_the_wheel(page3d):
    box = page3d.locator("#map3d").bounding_box()
    cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    before = _frame3d(page3d)
    page3d.mouse.move(cx, cy)
    page3d.mouse.down()
    page3d.mouse.move(cx + ORBIT_DRAG_PX, cy, steps=10)
    page3d.mouse.up()
    _wait_frames_after(page3d, before["stats"]["frames"])
    after = _frame3d(page3d)
    turned = abs(after["camera"]["azimuth"] - before["camera"]["azimuth"])
    assert turned >= MIN_ORBIT_RAD, (before["camera"], after["camera"])
    assert after["camera"]["distance"] == pytest.approx(before["camera"]["distance"], rel=1e-3)
    assert (np.abs(after["canvas"] - before["canvas"]).max(axis=-1) > 0).mean() > 0.05  # the picture moved
    for sign, closer in ((-1, True), (1, False)):
        d0, n = (page3d.evaluate(f"window.dashboard3d.{k}") for k in ("camera().distance", "stats.frames"))
        page3d.mouse.wheel(0, sign * WHEEL_PX)
        _wait_frames_after(page3d, n)
        d1 = page3d.evaluate("window.dashboard3d.camera().distance")
        assert (d1 < 0.95 * d0) if closer else (d1 > 1.05 * d0), (sign, d0, d1)
    page3d.evaluate("window.dashboard3d.frame()")  # back to the framed view


def test_3d_canvas_draws_no_voxel_colour_for_an_empty_map(page3d):
    body = json.dumps(EMPTY_404)
    empty = lambda route: route.fulfill(status=404, content_type="application/json", body=body)  # noqa: E731
    page3d.route(VOXELS_ROUTE, empty)
    try:
        loads = page3d.evaluate("window.dashboard3d.stats.loads")
        page3d.evaluate("window.dashboard3d.refresh()")
        page3d.wait_for_function(
            """(n) => { const s = window.dashboard3d.stats;
              return s.loads > n && s.status === 404 && s.voxels === 0; }""",
            arg=loads,
            timeout=PAGE_TIMEOUT_MS,
        )
        frames = page3d.evaluate("window.dashboard3d.stats.frames")
        page3d.evaluate("window.dashboard3d.render()")
        _wait_frames_after(page3d, frames)
        f = _frame3d(page3d)
        voxel = np.logical_or.reduce(band_masks(f["canvas"]))
        background = _near(f["canvas"], BACKGROUND_RGB).mean()
        assert voxel.sum() == 0, f"{voxel.sum()} pixels in voxel colours with an empty map"
        assert background >= MIN_EMPTY_BACKGROUND_FRACTION, f"background {background:.0%}"
        markers = _markers(f)
        assert all(v >= MIN_MARKER_FRACTION for v in markers.values()), f"robot markers {markers}"
        assert "no occupied voxels" in page3d.locator("#legend3d").inner_text()
    finally:
        page3d.unroute(VOXELS_ROUTE, empty)
    loads = page3d.evaluate("window.dashboard3d.stats.loads")
    page3d.wait_for_function(
        "(n) => window.dashboard3d.stats.loads > n && window.dashboard3d.stats.voxels > 0",
        arg=loads,
        timeout=VOXELS_TIMEOUT_MS,
    )


def test_screenshot_shows_the_map_in_3d_with_both_robots(page3d, tmp_path_factory):
    page3d.wait_for_function(READY_3D_JS, timeout=VOXELS_TIMEOUT_MS)
    docs = bool(os.environ.get("OCTOFLEET_DOCS_SCREENSHOTS"))
    if docs:  # the README's picture: most of the world mapped
        page3d.wait_for_function(DOCS_EXPLORED_JS, timeout=DOCS_EXPLORED_TIMEOUT_MS)
        time.sleep(DOCS_SETTLE_S)  # one more voxel refresh
    time.sleep(1.0)  # one more snapshot for the robots' poses
    out = tmp_path_factory.mktemp("artifacts") / "dashboard-3d.png"
    page3d.screenshot(path=str(out))
    shot = Image.open(out).convert("RGB")
    box = page3d.locator("#map3d").bounding_box()
    area = np.asarray(shot).astype(int)[
        int(box["y"]) : int(box["y"] + box["height"]), int(box["x"]) : int(box["x"] + box["width"])
    ]
    bands = [i for i, m in enumerate(band_masks(area)) if m.sum() >= MIN_BAND_PIXELS]
    assert len(bands) >= MIN_BANDS, f"the screenshot's 3D view shows height bands {bands}"
    for name, colour in MARKER_RGB.items():
        assert _is(area, colour).any(), f"the screenshot's 3D view shows no {name} pixels"
    shot.resize(SCREENSHOT_SIZE, Image.LANCZOS).save(out, optimize=True)
    if docs:
        DOCS_IMG.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(out, DOCS_IMG)
    keep = os.environ.get("OCTOFLEET_ARTIFACTS")
    if keep:
        Path(keep).mkdir(parents=True, exist_ok=True)
        shutil.copy(out, Path(keep) / out.name)
    print(f"screenshot: {out}")


def test_back_to_2d_shows_the_2d_map_and_stops_the_3d_view(page3d):
    page3d.click("#view-2d")
    assert page3d.locator("#map").is_visible() and not page3d.locator("#map3d").is_visible()
    assert page3d.get_attribute("#view-2d", "aria-pressed") == "true"
    loads = page3d.evaluate("window.dashboard3d.stats.loads")
    time.sleep(7.0)  # over twice the 3D view's voxel refresh period
    assert page3d.evaluate("window.dashboard3d.stats.loads") - loads <= 1  # one may have been under way
    page3d.wait_for_function("window.dashboard.state.map !== null", timeout=PAGE_TIMEOUT_MS)

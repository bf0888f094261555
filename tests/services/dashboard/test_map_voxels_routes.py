"""The 3D map's route (/api/map/voxels) against the real services and hand-made server replies: the merged
map's occupied voxels as float32 triples and as JSON, decimation to the requested maximum, exact centres,
an empty map, no server, malformed replies (counted), open reads, invalid input; and the page's vendored
three.js, served from the package through the page's import map."""

from __future__ import annotations

import json
import re
import tomllib
from pathlib import Path

import msgpack
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from services.dashboard.fleet_view import FleetView, Voxels
from services.dashboard.routers.map import MAX_VOXELS, decimate
from shared.bus.keys import Keys
from shared.bus.memory import InMemoryNetwork
from shared.mapping import OCCUPIED

from .conftest import BARE_FLEET, BARE_TIMEOUT_S, bare_view, make_client

RESOLUTION_M = 0.05
URL = "/api/map/voxels"
F32 = "application/octet-stream"
ON_GRID_TOL = 1e-3  # in voxels: float32 centres of a map within tens of metres
MIN_WALL_M = 0.5  # after 10 s the map has walls this much above its floor
DECIMATED_MAX = 500
# A hand-made map: four voxels (global indices) at 10 cm, on both sides of the origin.
HAND_INDEX = np.array([[-3, 2, 0], [-3, 2, 1], [4, -1, 0], [0, 0, 5]], dtype=np.int64)
HAND_RES_M = 0.1
STATIC = Path(__file__).resolve().parents[3] / "services" / "dashboard" / "static"
THREE_VERSION = "0.185.1"
IMPORT_MAP_RE = re.compile(r'<script type="importmap">(.*?)</script>', re.S)


def voxels_reply(index: np.ndarray, res: float = HAND_RES_M) -> bytes:
    """Return a server map_voxels reply holding the voxels of global ``index`` (N, 3)."""
    lo = index.min(axis=0) if len(index) else np.zeros(3, dtype=np.int64)
    shape = index.max(axis=0) - lo + 1 if len(index) else np.zeros(3, dtype=np.int64)
    flat = np.ravel_multi_index(tuple((index - lo).T), tuple(shape)) if len(index) else np.zeros(0)
    idx = flat.astype("<u4").tobytes()
    return msgpack.packb({"v": 1, "res": res, "lo": lo.tolist(), "shape": shape.tolist(), "idx": idx})


def serving(reply: bytes | None) -> tuple[FleetView, object]:
    """A bare view whose fake server answers map_voxels with ``reply`` (None: no server)."""
    view, bus = bare_view()
    if reply is not None:
        bus.queryable(Keys(BARE_FLEET).server_map_voxels, lambda k, p: reply)
    return view, bus


def f32_centres(r) -> np.ndarray:
    """Return a float32 reply's centres (N, 3)."""
    return np.frombuffer(r.content, dtype="<f4").reshape(-1, 3).astype(np.float64)


def occupied_count(fleet) -> int:
    """Return how many voxels of the server's merged map are occupied."""
    m = fleet.ep.server.core.map
    lo, hi = m.extent()
    res = m.resolution_m
    states, _ = m.states_box(tuple((v + 0.5) * res for v in lo), tuple((v - 0.5) * res for v in hi))
    return int((states == OCCUPIED).sum())


def test_the_key_is_the_servers_map_voxels_queryable():
    assert Keys("f1").server_map_voxels == "octofleet/f1/server/map_voxels"


def test_voxels_are_the_merged_maps_occupied_voxels(client, fleet):
    fleet.ep.server.export.refresh_now()  # queries get the cycle's copy (map_export.py): of the map as it is
    r = client.get(URL)
    assert r.status_code == 200 and r.headers["content-type"] == F32
    assert r.headers["cache-control"] == "no-store"
    centres = f32_centres(r)
    count, total = int(r.headers["x-voxel-count"]), int(r.headers["x-voxel-total"])
    assert len(centres) == count == total == occupied_count(fleet) > 0  # no decimation after 10 s
    assert r.headers["x-voxel-decimation"] == "1"
    assert float(r.headers["x-voxel-resolution"]) == pytest.approx(RESOLUTION_M)
    cells = centres / RESOLUTION_M - 0.5
    assert np.abs(cells - np.round(cells)).max() < ON_GRID_TOL  # voxel centres on the map's key grid
    assert np.all(fleet.ep.server.core.map.states_at(centres) == OCCUPIED)
    assert len(np.unique(np.round(cells), axis=0)) == count  # each voxel once
    assert np.ptp(centres[:, 2]) > MIN_WALL_M  # the walls stand above the floor


def test_json_has_the_same_voxels(client):
    f32 = client.get(URL)
    r = client.get(f"{URL}?format=json")
    assert r.status_code == 200 and r.headers["content-type"] == "application/json"
    body = r.json()
    assert set(body) == {"resolution_m", "count", "total", "decimation", "centres"}
    assert body["count"] == int(f32.headers["x-voxel-count"]) and len(body["centres"]) == 3 * body["count"]
    assert body["decimation"] == 1 and body["resolution_m"] == pytest.approx(RESOLUTION_M)
    np.testing.assert_allclose(np.array(body["centres"]).reshape(-1, 3), f32_centres(f32), atol=1e-5)


def test_decimation_merges_blocks_to_at_most_the_maximum(client):
    full = f32_centres(client.get(URL))
    r = client.get(f"{URL}?max_voxels={DECIMATED_MAX}")
    assert r.status_code == 200
    coarse = f32_centres(r)
    f = int(r.headers["x-voxel-decimation"])
    edge = float(r.headers["x-voxel-resolution"])
    assert 0 < len(coarse) == int(r.headers["x-voxel-count"]) <= DECIMATED_MAX < len(full)
    assert int(r.headers["x-voxel-total"]) == len(full) and f >= 2 and edge == pytest.approx(f * RESOLUTION_M)
    # The blocks drawn are exactly the f x f x f blocks (from the lowest voxel) that hold occupied voxels.
    base = full.min(axis=0) - RESOLUTION_M / 2
    holding = {tuple(b) for b in np.floor((full - base) / edge + 1e-6).astype(int)}
    drawn = {tuple(b) for b in np.floor((coarse - base) / edge).astype(int)}
    assert drawn == holding


def test_a_hand_made_map_gives_exact_centres():
    view, bus = serving(voxels_reply(HAND_INDEX))
    with make_client(view) as c:
        r = c.get(URL)
        js = c.get(f"{URL}?format=json").json()
    assert r.status_code == 200 and r.headers["x-voxel-count"] == "4"
    want = (HAND_INDEX + 0.5) * HAND_RES_M
    got = f32_centres(r)
    assert sorted(map(tuple, np.round(got, 5))) == sorted(map(tuple, np.round(want, 5)))
    assert {k: v for k, v in js.items() if k != "centres"} == {
        "resolution_m": HAND_RES_M,
        "count": 4,
        "total": 4,
        "decimation": 1,
    }
    np.testing.assert_allclose(np.array(js["centres"]).reshape(-1, 3), got, atol=1e-6)
    bus.close()


def test_decimate_finds_the_least_block_that_fits():
    assert decimate(HAND_INDEX, 4)[1] == 1
    cells, f = decimate(HAND_INDEX, 3)  # 2-blocks: (-3, 2, 0..1) merge, the other two stay apart
    assert f == 2 and len(cells) == 3
    cells, f = decimate(HAND_INDEX, 1)  # one block holds everything, across the origin
    assert len(cells) == 1 and f > int(np.ptp(HAND_INDEX, axis=0).max())
    line = np.stack([np.arange(100), np.zeros(100, int), np.zeros(100, int)], axis=1)
    cells, f = decimate(line, 10)
    assert f == 10 and len(cells) == 10


def test_empty_map_is_404():
    view, bus = serving(voxels_reply(np.zeros((0, 3), dtype=np.int64)))
    with make_client(view) as c:
        r = c.get(URL)
    assert r.status_code == 404 and r.json()["detail"] == "the merged map has no occupied voxels"
    bus.close()


def test_voxels_without_a_server_are_503():
    view, bus = serving(None)
    with make_client(view) as c:
        r = c.get(URL)
    assert r.status_code == 503
    assert r.json()["detail"] == f"no map: the server did not answer within {BARE_TIMEOUT_S:.1f} s"
    bus.close()


def _bad(**change) -> bytes:
    body = msgpack.unpackb(voxels_reply(HAND_INDEX))
    body.update(change)
    return msgpack.packb(body)


@pytest.mark.parametrize(
    "reply",
    [
        b"\x93not a map",
        _bad(v=2),
        _bad(res=0.0),
        _bad(res=float("nan")),
        _bad(shape=[1, 1]),
        _bad(shape=[1, 1, 1]),  # the indices lie outside a 1-voxel box
        _bad(lo=[0, 0, 2**40]),
        _bad(idx=b"\x00\x00\x00"),  # not whole uint32s
        _bad(idx="text"),
        msgpack.packb([1, 2, 3]),
    ],
)
def test_malformed_voxels_reply_is_counted_and_503(reply):
    view, bus = serving(reply)
    with make_client(view) as c:
        assert c.get(URL).status_code == 503
        rejected = c.get("/api/status").json()["rejected"]["dashboard"]
    assert "map_voxels: malformed" in json.dumps(rejected), rejected
    bus.close()


_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(2**63), 2**64 - 1)
    | st.floats()
    | st.binary(max_size=16)
    | st.text(max_size=4),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=4), inner, max_size=4),
    max_leaves=8,
)


@settings(max_examples=150, deadline=None)
@given(
    reply=st.one_of(
        st.binary(max_size=64),
        st.fixed_dictionaries(
            {"v": st.just(1), "res": _values, "lo": _values, "shape": _values, "idx": _values}
        ).map(msgpack.packb),
        st.fixed_dictionaries(
            {
                "v": st.just(1),
                "res": st.floats(),
                "lo": st.lists(st.integers(-(2**40), 2**40), min_size=3, max_size=3),
                "shape": st.lists(st.integers(-2, 2**33), min_size=3, max_size=3),
                "idx": st.binary(max_size=32),
            }
        ).map(msgpack.packb),
    )
)
def test_fuzz_the_voxels_decoder(reply: bytes) -> None:
    net = InMemoryNetwork()
    server, dash = net.endpoint("server"), net.endpoint("dashboard")
    server.queryable(Keys("t").server_map_voxels, lambda key, payload: reply)
    view = FleetView(dash, "t", query_timeout_s=BARE_TIMEOUT_S)
    try:
        before = view.rejects.total
        out = view.map_voxels()
        assert isinstance(out, Voxels) or (out is None and view.rejects.total == before + 1)
        if out is not None:
            assert out.index.ndim == 2 and out.index.shape[1] == 3 and out.res > 0
    finally:
        view.close()
        dash.close()
        server.close()


def test_reads_need_no_token(view):
    with make_client(view, token=None) as c:
        assert c.get(URL).status_code == 200


@pytest.mark.parametrize(
    ("query", "status"),
    [
        ("max_voxels=0", 422),
        (f"max_voxels={MAX_VOXELS + 1}", 422),
        ("max_voxels=two", 422),
        ("max_voxels=1.5", 422),
        ("format=xml", 422),
        ("zoom=2", 400),
        ("format=json&max=5", 400),
    ],
)
def test_invalid_voxels_input_is_rejected(client, query, status):
    r = client.get(f"{URL}?{query}")
    assert r.status_code == status, r.text
    assert r.json()["detail"]


def test_the_page_loads_three_js_from_the_package(client):
    page = client.get("/").text
    assert '<button id="view-3d"' in page and '<canvas id="map3d"' in page
    imports = json.loads(IMPORT_MAP_RE.search(page).group(1))["imports"]
    assert set(imports) == {"three", "three/addons/controls/OrbitControls.js"}
    served = {}
    for url in [*imports.values(), "/static/view3d.js", "/static/vendor/three/three.core.min.js"]:
        assert url.startswith("/static/"), url
        r = client.get(url)
        assert r.status_code == 200 and "javascript" in r.headers["content-type"], url
        served[url] = r.text
    module, core = served[imports["three"]], served["/static/vendor/three/three.core.min.js"]
    assert 'from"./three.core.min.js"' in module and f'"{THREE_VERSION.split(".")[1]}"' in core
    assert "from 'three'" in served[imports["three/addons/controls/OrbitControls.js"]]  # the import map's job
    assert 'from "three"' in served["/static/view3d.js"] and "http" not in served["/static/view3d.js"]
    licence = client.get("/static/vendor/three/LICENSE")
    assert licence.status_code == 200 and "MIT License" in licence.text
    assert f"three {THREE_VERSION}" in client.get("/static/vendor/three/VERSION").text


def test_package_data_ships_every_static_file():
    config = tomllib.loads((STATIC.parents[2] / "pyproject.toml").read_text())
    globs = config["tool"]["setuptools"]["package-data"]["services.dashboard"]
    package = STATIC.parent
    shipped = {p for g in globs for p in package.glob(g) if p.is_file()}
    files = {p for p in STATIC.rglob("*") if p.is_file()}
    assert files == shipped, sorted(str(p.relative_to(package)) for p in files - shipped)

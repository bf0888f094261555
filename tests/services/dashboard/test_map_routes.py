"""The map router (/api/map.png, /api/map.bt) against the real services and hand-made server replies:
the picture and the OctoMap file, an empty map, no server, a malformed reply, open reads, invalid input."""

from __future__ import annotations

import io

import msgpack
import numpy as np
import pytest
from PIL import Image

from services.dashboard.render import FREE_RGB, OCCUPIED_RGB, UNKNOWN_RGB
from shared.mapping import FREE, OCCUPIED, UNKNOWN

from .conftest import BARE_TIMEOUT_S, bare_view, make_client

RESOLUTION_M = 0.05
OCTOMAP_HEADER = b"# Octomap OcTree binary file"
# A 3 x 2 grid: cells[i, j] is x = i, y = j; the picture is north-up, so row 0 is y = 1.
GRID = np.array([[FREE, UNKNOWN], [OCCUPIED, FREE], [UNKNOWN, OCCUPIED]], dtype=np.int8)
GRID_PICTURE = [[UNKNOWN_RGB, FREE_RGB, OCCUPIED_RGB], [FREE_RGB, OCCUPIED_RGB, UNKNOWN_RGB]]


def _map2d_reply(cells: np.ndarray, origin=(-1.5, 2.0), res: float = RESOLUTION_M) -> bytes:
    """Return a server map2d reply for ``cells``."""
    body = {"v": 1, "origin": list(origin), "res": res, "shape": list(cells.shape), "cells": cells.tobytes()}
    return msgpack.packb(body)


def test_map_png_is_the_occupancy_picture(client):
    r = client.get("/api/map.png?scale=2")
    assert r.status_code == 200 and r.headers["content-type"] == "image/png"
    nx, ny = (int(v) for v in r.headers["x-map-cells"].split(","))
    img = Image.open(io.BytesIO(r.content))
    assert img.size == (2 * nx, 2 * ny)
    colours = {c for _, c in img.getcolors(maxcolors=16)}
    assert colours == {UNKNOWN_RGB, FREE_RGB, OCCUPIED_RGB}  # all three kinds of cell after 10 s
    assert float(r.headers["x-map-resolution"]) == pytest.approx(RESOLUTION_M)
    assert r.headers["cache-control"] == "no-store"


def test_map_png_places_every_cell_north_up():
    view, bus = bare_view(_map2d_reply(GRID))
    with make_client(view) as c:
        r = c.get("/api/map.png?scale=1")
        big = c.get("/api/map.png")
    assert r.status_code == 200
    picture = np.asarray(Image.open(io.BytesIO(r.content)))
    assert np.array_equal(picture, np.array(GRID_PICTURE, dtype=np.uint8))
    assert r.headers["x-map-origin"] == "-1.500000,2.000000"
    assert r.headers["x-map-cells"] == "3,2" and r.headers["x-map-resolution"] == "0.050000"
    assert Image.open(io.BytesIO(big.content)).size == (12, 8)  # 4 pixels per cell by default
    bus.close()


def test_map_bt_is_an_octomap_file(client):
    r = client.get("/api/map.bt")
    assert r.status_code == 200
    assert r.headers["content-type"] == "application/octet-stream"
    assert r.headers["content-disposition"] == 'attachment; filename="octofleet-episode.bt"'
    assert r.content.startswith(OCTOMAP_HEADER)


def test_empty_map_is_404():
    view, bus = bare_view(_map2d_reply(np.zeros((0, 0), dtype=np.int8)))
    with make_client(view) as c:
        r = c.get("/api/map.png")
    assert r.status_code == 404 and r.json()["detail"] == "the merged map is empty"
    bus.close()


@pytest.mark.parametrize("url", ["/api/map.jpg", "/api/map", "/api/map.png/x"])
def test_unknown_route_is_404_with_a_clear_message(client, url):
    r = client.get(url)
    assert r.status_code == 404
    assert r.json()["detail"] == f"no such route: GET {url}"


@pytest.mark.parametrize("url", ["/api/map.png", "/api/map.bt"])
def test_map_without_a_server_is_503(url):
    view, bus = bare_view()
    with make_client(view) as c:
        r = c.get(url)
    assert r.status_code == 503
    assert r.json()["detail"] == f"no map: the server did not answer within {BARE_TIMEOUT_S:.1f} s"
    bus.close()


def test_malformed_map_reply_is_counted_and_503():
    view, bus = bare_view(b"\x93not a map")
    with make_client(view) as c:
        assert c.get("/api/map.png").status_code == 503
        assert c.get("/api/status").json()["rejected"]["dashboard"]
    bus.close()


@pytest.mark.parametrize("url", ["/api/map.png", "/api/map.bt"])
def test_reads_need_no_token(view, url):
    with make_client(view, token=None) as c:
        assert c.get(url).status_code == 200


@pytest.mark.parametrize(
    ("url", "status"),
    [
        ("/api/map.png?scale=0", 422),
        ("/api/map.png?scale=17", 422),
        ("/api/map.png?scale=two", 422),
        ("/api/map.png?zoom=2", 400),
        ("/api/map.bt?format=xml", 400),
    ],
)
def test_invalid_read_input_is_rejected(client, url, status):
    r = client.get(url)
    assert r.status_code == status, r.text
    assert r.json()["detail"]

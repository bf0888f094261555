"""/api/map.png renders a picture once per distinct 2D map and scale: a poll of an unchanged map is answered
from the kept picture (a 20 x 20 m map at 4 pixels per cell takes a tenth of a second to encode)."""

from __future__ import annotations

import msgpack
import numpy as np

from services.dashboard.routers import map as map_router
from shared.mapping import FREE, OCCUPIED, UNKNOWN

from .conftest import bare_view, make_client


def _reply(cells: np.ndarray) -> bytes:
    body = {"v": 1, "origin": [0.0, 0.0], "res": 0.05, "shape": list(cells.shape), "cells": cells.tobytes()}
    return msgpack.packb(body)


def test_an_unchanged_map_is_rendered_once_per_scale(monkeypatch):
    rendered = []
    real = map_router.render_png
    monkeypatch.setattr(map_router, "render_png", lambda m, s: rendered.append(s) or real(m, s))
    map_router._png_cache.clear()
    cells = np.array([[FREE, UNKNOWN, OCCUPIED], [OCCUPIED, FREE, UNKNOWN]], dtype=np.int8)
    view, bus = bare_view(_reply(cells))
    with make_client(view) as c:
        first = [c.get("/api/map.png").content for _ in range(3)]
        other_scale = c.get("/api/map.png?scale=2").content
    assert first[0] == first[1] == first[2] != other_scale
    assert rendered == [map_router.DEFAULT_SCALE, 2]
    bus.close()
    changed = cells.copy()
    changed[0, 1] = FREE
    view, bus = bare_view(_reply(changed))
    with make_client(view) as c:
        assert c.get("/api/map.png").content != first[0]
    assert rendered == [map_router.DEFAULT_SCALE, 2, map_router.DEFAULT_SCALE]
    bus.close()

"""The top-down map as a PNG: unknown, free and occupied cells in three colours, north-up."""

from __future__ import annotations

import io

import numpy as np
from PIL import Image

from services.dashboard.fleet_view import Map2D
from shared.mapping import FREE, OCCUPIED

UNKNOWN_RGB = (52, 58, 66)
FREE_RGB = (226, 232, 240)
OCCUPIED_RGB = (15, 17, 20)
# Indexed by a cell's colour index: 0 unknown, 1 free, 2 occupied.
COLOURS = np.array([UNKNOWN_RGB, FREE_RGB, OCCUPIED_RGB], dtype=np.uint8)
PNG_COMPRESS_LEVEL = 1


def render_png(m: Map2D, scale: int) -> bytes:
    """Return the grid as a PNG: +x to the right, +y up, ``scale`` pixels per cell."""
    index = np.zeros(m.cells.shape, dtype=np.uint8)
    index[m.cells == FREE] = 1
    index[m.cells == OCCUPIED] = 2
    rgb = COLOURS[index.T[::-1]]
    if scale > 1:
        rgb = rgb.repeat(scale, axis=0).repeat(scale, axis=1)
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(rgb), "RGB").save(buf, "PNG", compress_level=PNG_COMPRESS_LEVEL)
    return buf.getvalue()


def map_headers(m: Map2D) -> dict[str, str]:
    """Return the headers that place the picture: lower-left corner, metres per cell, cells."""
    nx, ny = m.cells.shape
    return {
        "X-Map-Origin": f"{m.origin[0]:.6f},{m.origin[1]:.6f}",
        "X-Map-Resolution": f"{m.res:.6f}",
        "X-Map-Cells": f"{nx},{ny}",
        "Cache-Control": "no-store",
    }

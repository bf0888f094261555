"""Memory of the merged map: measured on a world after robots wandered in it, and projected to a large site.

Run: ``.venv/bin/python -m services.bench.map_memory [world] [robots] [sim_s]`` (default: campus-20x20, 8
robots, 60 sim s). It prints the dense grid's bytes (log-odds, scan stamps, change tracker), how many of its
8 x 8 x 8 blocks hold an observed voxel and how many of those are uniform (one value throughout), and
projects the dense grid and a blocked store (voxblox / OpenVDB style: only observed blocks, a uniform block
kept as one value) to a 100 x 100 m site at 5 cm with a 2 m sensor band (docs/memory.md).
"""

from __future__ import annotations

import sys

import numpy as np

from services.worlds import load_world
from shared.mapping.voxel_map import VoxelMap
from shared.world import World

BLOCK = 8  # voxels per block edge of the blocked store (voxblox uses 8 or 16, OpenVDB's leaves are 8)
BLOCK_INDEX_BYTES = 48  # per stored block: a hash-map entry (key, pointer, bucket), as in voxblox
SITE_M = 100.0
SITE_RES_M = 0.05
SITE_BAND_M = 2.0
GIB = 1024.0**3
MIB = 1024.0**2


def build_map(world: World, robots: int, sim_s: float) -> VoxelMap:
    """Return the server's merged map after ``robots`` wandered for ``sim_s`` (bench_server's frames)."""
    from services.bench.recorded_frames import wander_frames
    from services.server.service import build_server_core
    from services.server.settings import ServerSettings

    ev = world.evaluation
    core = build_server_core(ServerSettings(area_min=ev.lo, area_max=ev.hi, input_workers=0))
    for now, starts, poses, frames in wander_frames(world, robots, sim_s):
        for name, own in poses.items():
            core.on_state(name, starts[name], own, now, "server")
        for f in frames:
            core.on_cloud(f)
        core.merge_pending()
    return core.map


def measure(vmap: VoxelMap) -> dict:
    """Return the map's dense bytes and its block statistics."""
    logodds = vmap._logodds
    dense = logodds.nbytes + vmap._stamp.nbytes + vmap._block_scan.nbytes
    nx, ny, nz = (s - s % BLOCK for s in logodds.shape)
    blocks = logodds[:nx, :ny, :nz].reshape(nx // BLOCK, BLOCK, ny // BLOCK, BLOCK, nz // BLOCK, BLOCK)
    blocks = blocks.transpose(0, 2, 4, 1, 3, 5).reshape(-1, BLOCK**3)
    known = ~np.isnan(blocks)
    observed = known.any(axis=1)
    filled = np.where(known, blocks, np.float32(np.inf))  # unknown voxels count as one more value
    uniform = observed & (filled == filled[:, :1]).all(axis=1)
    return {
        "shape": logodds.shape,
        "voxels": int(logodds.size),
        "dense_bytes": int(dense),
        "bytes_per_voxel": dense / logodds.size,
        "known_voxels": int(known.sum()),
        "blocks": int(len(blocks)),
        "observed_blocks": int(observed.sum()),
        "uniform_blocks": int(uniform.sum()),
    }


def blocked_bytes(observed: float, uniform: float) -> float:
    """Return a blocked store's bytes: observed blocks indexed, non-uniform ones with float32 voxels."""
    return observed * BLOCK_INDEX_BYTES + (observed - uniform) * BLOCK**3 * 4 + uniform * 4


def project(m: dict) -> dict:
    """Return the 100 x 100 m projection: dense bytes, and blocked bytes if every band block is observed
    with the measured share of uniform blocks (and with the measured share of observed blocks)."""
    n_xy = round(SITE_M / SITE_RES_M)
    voxels = n_xy * n_xy * round(SITE_BAND_M / SITE_RES_M)
    blocks = voxels / BLOCK**3
    uniform_share = m["uniform_blocks"] / max(m["observed_blocks"], 1)
    observed_share = m["observed_blocks"] / m["blocks"]
    return {
        "voxels": voxels,
        "dense_bytes": voxels * m["bytes_per_voxel"],
        "dense_logodds_only_bytes": voxels * 4.0,
        "blocked_all_observed_bytes": blocked_bytes(blocks, blocks * uniform_share),
        "blocked_as_measured_bytes": blocked_bytes(
            blocks * observed_share, blocks * observed_share * uniform_share
        ),
        "uniform_share": uniform_share,
        "observed_share": observed_share,
    }


def main(argv: list[str]) -> None:
    """Print the measured map memory and the projection."""
    world = load_world(argv[0] if argv else "campus-20x20")
    robots = int(argv[1]) if len(argv) > 1 else 8
    sim_s = float(argv[2]) if len(argv) > 2 else 60.0
    m = measure(build_map(world, robots, sim_s))
    p = project(m)
    sx, sy, sz = m["shape"]
    print(f"map of {world.name} after {robots} robots wandered {sim_s:.0f} sim s, 5 cm:")
    print(
        f"  dense grid {sx} x {sy} x {sz} = {m['voxels'] / 1e6:.1f} M voxels, "
        f"{m['dense_bytes'] / MIB:.1f} MiB "
        f"({m['bytes_per_voxel']:.2f} B/voxel: float32 log-odds + int32 scan stamp + change tracker)"
    )
    print(
        f"  {m['known_voxels'] / 1e6:.2f} M voxels observed; {m['observed_blocks']} of {m['blocks']} "
        f"{BLOCK}^3 blocks hold one ({100 * p['observed_share']:.1f} %), {m['uniform_blocks']} of those are "
        f"uniform ({100 * p['uniform_share']:.1f} %)"
    )
    site = f"{SITE_M:.0f} x {SITE_M:.0f} m at {SITE_RES_M * 100:.0f} cm, {SITE_BAND_M:.0f} m band"
    print(f"projection to {site}:")
    print(
        f"  dense: {p['voxels'] / 1e6:.0f} M voxels, {p['dense_bytes'] / GIB:.2f} GiB per map "
        f"({p['dense_logodds_only_bytes'] / GIB:.2f} GiB for the log-odds alone)"
    )
    print(
        f"  blocked ({BLOCK}^3, uniform blocks as one value): "
        f"{p['blocked_all_observed_bytes'] / GIB:.2f} GiB "
        f"with every block observed, {p['blocked_as_measured_bytes'] / GIB:.2f} GiB at the measured share"
    )


if __name__ == "__main__":
    main(sys.argv[1:])

"""VoxelMap's box reads, in place (now) against the copy into a NaN-filled block first (before d026ff6), on
the planning bench's 20 x 20 m map at 5 cm: median process time of 30 calls each, and the same states.

Run: .venv/bin/python docs/results/tour/box_read_bench.py
"""

import time

import numpy as np

from services.bench.planning_bench import median_ms as bench_median_ms
from services.bench.planning_bench import synthetic_partly_explored_map
from shared.mapping import FREE, OCCUPIED, UNKNOWN
from shared.mapping.raycast_kernels import project_columns_into

CALLS = 30
BAND_LO = (-1.0, -1.0)  # m: the planner's projection of the whole area with its margin
BAND_HI = (21.0, 21.0)
BOX = ((-0.5, -0.5, 0.0), (20.5, 20.5, 0.5))  # m: the frontier's states box over the area


def copied_states(m, lo, hi):
    """states_box as it was: copy the box's log-odds, then classify."""
    index, shape = m._index_box(lo, hi)
    return m._classify(m._logodds_block(index, shape))


def copied_projection(m, z_lo, z_hi, lo, hi):
    """project_2d as it was: copy the box's log-odds, then project."""
    index, shape = m._index_box((lo[0], lo[1], z_lo), (hi[0], hi[1], z_hi))
    values = np.ascontiguousarray(m._logodds_block(index, shape), dtype=np.float32)
    grid = np.empty(values.shape[:2], np.int8)
    project_columns_into(values, m._threshold, UNKNOWN, FREE, OCCUPIED, grid)
    return grid


def median_ms(call) -> float:
    """Return the median process time of ``call`` in ms (after one untimed call)."""
    return bench_median_ms(call, CALLS, time.process_time)


def main() -> None:
    """Print both ways' times, after checking that they give the same states."""
    vmap, _, _ = synthetic_partly_explored_map(seed=1)
    assert np.array_equal(vmap.states_box(*BOX)[0], copied_states(vmap, *BOX))
    assert np.array_equal(vmap.project_2d(0.05, 0.5, BAND_LO, BAND_HI)[0],
                          copied_projection(vmap, 0.05, 0.5, BAND_LO, BAND_HI))
    print(f"projection: in place {median_ms(lambda: vmap.project_2d(0.05, 0.5, BAND_LO, BAND_HI)):.2f} ms, "
          f"copied {median_ms(lambda: copied_projection(vmap, 0.05, 0.5, BAND_LO, BAND_HI)):.2f} ms")
    print(f"states box: in place {median_ms(lambda: vmap.states_box(*BOX)):.2f} ms, "
          f"copied {median_ms(lambda: copied_states(vmap, *BOX)):.2f} ms")


if __name__ == "__main__":
    main()

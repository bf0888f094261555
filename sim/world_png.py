"""A top-down PNG of a world (matplotlib Agg, no display): walls, obstacles, evaluation box, starts."""

from __future__ import annotations

import math
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, FancyArrow, Polygon, Rectangle

from shared.world import Arena, Box, Cylinder, Obstacle, World

FLOOR_COLOUR = "#f4f1ea"
WALL_COLOUR = "#555555"
BOX_COLOUR = "#c97b4a"
CYLINDER_COLOUR = "#4a86c9"
SPHERE_COLOUR = "#5aa45a"
START_COLOUR = "#c0392b"
START_ARROW_M = 0.35


def _box_corners(box: Box) -> list[tuple[float, float]]:
    """Return the four footprint corners of a (yawed) box, counter-clockwise."""
    yaw_rad = math.radians(box.yaw_deg)
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    half_x, half_y = box.size[0] / 2, box.size[1] / 2
    local = [(-half_x, -half_y), (half_x, -half_y), (half_x, half_y), (-half_x, half_y)]
    return [(box.center[0] + c * x - s * y, box.center[1] + s * x + c * y) for x, y in local]


def _obstacle_patch(obstacle: Obstacle) -> Polygon | Circle:
    """Return the footprint patch of one obstacle."""
    if isinstance(obstacle, Box):
        return Polygon(_box_corners(obstacle), closed=True, facecolor=BOX_COLOUR, edgecolor="black", lw=0.6)
    colour = CYLINDER_COLOUR if isinstance(obstacle, Cylinder) else SPHERE_COLOUR
    hatch = None if isinstance(obstacle, Cylinder) else "...."
    center_xy = (obstacle.center[0], obstacle.center[1])
    return Circle(center_xy, obstacle.radius, facecolor=colour, edgecolor="black", lw=0.6, hatch=hatch)


def _draw_arena(ax, arena: Arena) -> None:
    """Draw the floor and, when the walls have height, the perimeter walls outside it."""
    (x0, y0), (x1, y1) = arena.min_xy, arena.max_xy
    if arena.wall_height_m > 0:
        t = arena.wall_thickness_m
        ax.add_patch(Rectangle((x0 - t, y0 - t), x1 - x0 + 2 * t, y1 - y0 + 2 * t, facecolor=WALL_COLOUR))
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, facecolor=FLOOR_COLOUR, edgecolor="black", lw=0.8))


def _draw_starts(ax, world: World) -> None:
    """Draw each start as an arrow along its heading, labelled with its robot number (1-based)."""
    for index, (x, y, yaw_deg) in enumerate(world.starts):
        yaw_rad = math.radians(yaw_deg)
        dx, dy = START_ARROW_M * math.cos(yaw_rad), START_ARROW_M * math.sin(yaw_rad)
        ax.add_patch(
            FancyArrow(
                x,
                y,
                dx,
                dy,
                width=0.04,
                head_width=0.14,
                head_length=0.12,
                length_includes_head=True,
                color=START_COLOUR,
                zorder=5,
            )
        )
        ax.text(
            x - 0.4 * dx,
            y - 0.4 * dy,
            str(index + 1),
            color=START_COLOUR,
            fontsize=9,
            ha="center",
            va="center",
            fontweight="bold",
            zorder=6,
        )


def _draw_evaluation(ax, world: World) -> None:
    """Draw the evaluation box's footprint as a dashed rectangle."""
    lo, hi = world.evaluation.lo, world.evaluation.hi
    ax.add_patch(
        Rectangle(
            (lo[0], lo[1]),
            hi[0] - lo[0],
            hi[1] - lo[1],
            fill=False,
            ls="--",
            lw=1.2,
            edgecolor="#7d3c98",
            zorder=4,
        )
    )


def _figure_size_in(arena: Arena) -> tuple[float, float]:
    """Return a figure size in inches that roughly follows the arena's aspect ratio."""
    width_m = arena.max_xy[0] - arena.min_xy[0]
    height_m = arena.max_xy[1] - arena.min_xy[1]
    ratio = min(max(height_m / width_m, 0.4), 2.5)
    return (8.0, 8.0 * ratio + 0.6) if ratio <= 1 else ((8.0 / ratio) + 0.6, 8.0)


def draw_world_png(world: World, path: str | Path) -> Path:
    """Draw ``world`` from above into a PNG file at ``path`` and return the path."""
    fig = Figure(figsize=_figure_size_in(world.arena), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    _draw_arena(ax, world.arena)
    for obstacle in world.obstacles:
        ax.add_patch(_obstacle_patch(obstacle))
    _draw_evaluation(ax, world)
    _draw_starts(ax, world)
    margin_m = world.arena.wall_thickness_m + 0.3
    ax.set_xlim(world.arena.min_xy[0] - margin_m, world.arena.max_xy[0] + margin_m)
    ax.set_ylim(world.arena.min_xy[1] - margin_m, world.arena.max_xy[1] + margin_m)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(
        f"{world.name}: {len(world.obstacles)} obstacles, {len(world.starts)} starts "
        "(box / cylinder / dotted sphere; dashed = evaluated)",
        fontsize=9,
    )
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out)
    return out

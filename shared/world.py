"""The OctoFleet world model (format ``octofleet-world/1``, docs/world-format.md): data types and parser."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import yaml

from shared.geometry import Aabb, Pose2D

FORMAT_ID = "octofleet-world/1"
NAME_PATTERN = re.compile(r"[a-z0-9-]+")
TOP_REQUIRED = ("format", "name", "arena", "evaluation", "starts")
TOP_OPTIONAL = ("description", "obstacles")
SHAPE_KEYS = {
    "box": (("shape", "center", "size"), ("yaw",)),
    "cylinder": (("shape", "center", "radius", "height"), ()),
    "sphere": (("shape", "center", "radius"), ()),
}


class WorldError(ValueError):
    """A world file breaks the format. ``str()`` names the file, the key path and the fault."""

    def __init__(self, source: str, key_path: str, fault: str) -> None:
        self.source, self.key_path, self.fault = source, key_path, fault
        super().__init__(f"{source}: {key_path}: {fault}" if key_path else f"{source}: {fault}")


@dataclass(frozen=True)
class Box:
    """A box resting in the world; ``yaw_deg`` turns it about z."""

    center: tuple[float, float, float]
    size: tuple[float, float, float]
    yaw_deg: float = 0.0


@dataclass(frozen=True)
class Cylinder:
    """An upright cylinder; ``center`` is its middle, so it spans center.z ± height/2."""

    center: tuple[float, float, float]
    radius: float
    height: float


@dataclass(frozen=True)
class Sphere:
    """A sphere."""

    center: tuple[float, float, float]
    radius: float


Obstacle = Box | Cylinder | Sphere


@dataclass(frozen=True)
class Arena:
    """The floor rectangle [min, max] and the perimeter walls standing outside it."""

    min_xy: tuple[float, float]
    max_xy: tuple[float, float]
    wall_height_m: float = 1.0
    wall_thickness_m: float = 0.1


@dataclass(frozen=True)
class World:
    """A parsed, validated world. Starts are world-frame poses (yaw in degrees, as in the file)."""

    name: str
    description: str
    arena: Arena
    evaluation: Aabb
    obstacles: tuple[Obstacle, ...]
    starts: tuple[tuple[float, float, float], ...]
    source: str = "<memory>"

    def start_pose(self, index: int) -> Pose2D:
        """Return start ``index`` (0-based) as a Pose2D with yaw in radians; raise IndexError if absent."""
        if not 0 <= index < len(self.starts):
            raise IndexError(f"world {self.name} has {len(self.starts)} starts, asked for robot {index + 1}")
        x, y, yaw = self.starts[index]
        return Pose2D(x, y, math.radians(yaw))


# ---------------------------------------------------------------- geometry helpers

START_PROBE_TOP_M = 0.5  # a start collides when the segment z = 0 .. 0.5 m at (x, y) meets an obstacle


def _z_overlap(lo_a: float, hi_a: float, lo_b: float, hi_b: float) -> bool:
    """Return True when the closed intervals [lo_a, hi_a] and [lo_b, hi_b] meet."""
    return lo_a <= hi_b and lo_b <= hi_a


def _box_contains_xy(box: Box, x: float, y: float) -> bool:
    """Return True when (x, y) lies in the (yawed) footprint of ``box``."""
    yaw_rad = math.radians(box.yaw_deg)
    dx, dy = x - box.center[0], y - box.center[1]
    local_x = math.cos(yaw_rad) * dx + math.sin(yaw_rad) * dy
    local_y = -math.sin(yaw_rad) * dx + math.cos(yaw_rad) * dy
    return abs(local_x) <= box.size[0] / 2 and abs(local_y) <= box.size[1] / 2


def obstacle_footprint_contains(obstacle: Obstacle, x: float, y: float, z_lo: float, z_hi: float) -> bool:
    """Return True when the vertical segment at (x, y) from ``z_lo`` to ``z_hi`` meets the obstacle solid."""
    cx, cy, cz = obstacle.center
    if isinstance(obstacle, Box):
        half_z = obstacle.size[2] / 2
        return _box_contains_xy(obstacle, x, y) and _z_overlap(cz - half_z, cz + half_z, z_lo, z_hi)
    d_sq = (x - cx) ** 2 + (y - cy) ** 2
    if d_sq > obstacle.radius**2:
        return False
    is_cylinder = isinstance(obstacle, Cylinder)
    half_z = obstacle.height / 2 if is_cylinder else math.sqrt(obstacle.radius**2 - d_sq)
    return _z_overlap(cz - half_z, cz + half_z, z_lo, z_hi)


def obstacle_aabb(obstacle: Obstacle) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Return the (lo, hi) corners of the axis-aligned box bounding the obstacle, in metres."""
    cx, cy, cz = obstacle.center
    if isinstance(obstacle, Box):
        yaw_rad = math.radians(obstacle.yaw_deg)
        c, s = abs(math.cos(yaw_rad)), abs(math.sin(yaw_rad))
        sx, sy, sz = obstacle.size
        half = ((c * sx + s * sy) / 2, (s * sx + c * sy) / 2, sz / 2)
    elif isinstance(obstacle, Cylinder):
        half = (obstacle.radius, obstacle.radius, obstacle.height / 2)
    else:
        half = (obstacle.radius,) * 3
    return (cx - half[0], cy - half[1], cz - half[2]), (cx + half[0], cy + half[1], cz + half[2])


def check_robot_count(world: World, robots: int) -> None:
    """Raise WorldError when a run asks for more robots than ``world`` has starts (ValueError if < 1)."""
    if robots < 1:
        raise ValueError(f"a run needs at least one robot, asked for {robots}")
    if robots > len(world.starts):
        raise WorldError(
            world.source,
            "starts",
            f"the run asks for {robots} robots but world {world.name} lists only {len(world.starts)} starts",
        )


# ---------------------------------------------------------------- YAML loading


def _join(path: str, key: object) -> str:
    """Return the key path ``path.key`` (or ``key`` at the top level)."""
    return f"{path}.{key}" if path else str(key)


def _find_duplicate_key(node: yaml.Node, path: str, seen_ids: set[int]) -> tuple[str, int] | None:
    """Return (key path, 1-based line) of the first key repeated within one mapping, or None."""
    if id(node) in seen_ids:
        return None
    seen_ids.add(id(node))
    if isinstance(node, yaml.MappingNode):
        keys: set[str] = set()
        for key_node, value_node in node.value:
            child = _join(path, key_node.value)
            if isinstance(key_node, yaml.ScalarNode) and key_node.value in keys:
                return child, key_node.start_mark.line + 1
            keys.add(key_node.value if isinstance(key_node, yaml.ScalarNode) else id(key_node))
            found = _find_duplicate_key(value_node, child, seen_ids)
            if found:
                return found
    elif isinstance(node, yaml.SequenceNode):
        for index, item in enumerate(node.value):
            found = _find_duplicate_key(item, f"{path}[{index}]", seen_ids)
            if found:
                return found
    return None


class _StrictLoader(yaml.SafeLoader):
    """A SafeLoader that refuses a key repeated within one mapping."""

    def load_document(self, source: str) -> object:
        """Return the single document, raising WorldError on an empty file or a duplicate key."""
        node = self.get_single_node()
        if node is None:
            raise WorldError(source, "", "the file is empty")
        duplicate = _find_duplicate_key(node, "", set())
        if duplicate:
            raise WorldError(source, duplicate[0], f"duplicate key (line {duplicate[1]})")
        try:
            return self.construct_document(node)
        except ValueError as exc:
            raise WorldError(source, "", f"a value cannot be read: {exc}") from exc


def _load_yaml(text: str, source: str) -> object:
    """Parse ``text`` as one YAML document; raise WorldError on bad YAML."""
    loader = _StrictLoader(text)
    try:
        return loader.load_document(source)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark else ""
        parts = (getattr(exc, "context", None), getattr(exc, "problem", None))
        problem = " ".join(part for part in parts if part) or str(exc)
        raise WorldError(source, "", f"not valid YAML: {problem}{where}") from exc
    finally:
        loader.dispose()


# ---------------------------------------------------------------- field checks


def _mapping(
    value: object, source: str, path: str, required: tuple[str, ...], optional: tuple[str, ...]
) -> dict:
    """Return ``value`` as a dict after checking its type, that it has no unknown and no missing keys."""
    if not isinstance(value, dict):
        what = "must" if path else "the top level must"
        raise WorldError(source, path, f"{what} be a mapping, got {_describe(value)}")
    allowed = required + optional
    for key in value:
        if key not in allowed:
            raise WorldError(source, _join(path, key), f"unknown key (allowed: {', '.join(allowed)})")
    for key in required:
        if key not in value:
            raise WorldError(source, _join(path, key), "required key is missing")
    return value


def _describe(value: object) -> str:
    """Return a short description of a YAML value for error messages."""
    if value is None:
        return "nothing (null)"
    text = repr(value)
    return f"{type(value).__name__} {text if len(text) <= 40 else text[:37] + '...'}"


def _number(value: object, source: str, path: str) -> float:
    """Return ``value`` as a float; it must be a finite int or float (not a bool or a string)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise WorldError(source, path, f"must be a number, got {_describe(value)}")
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        raise WorldError(source, path, f"must be a finite number, got {_describe(value)}")
    return number


def _positive(value: object, source: str, path: str) -> float:
    """Return ``value`` as a float that must be > 0."""
    number = _number(value, source, path)
    if number <= 0:
        raise WorldError(source, path, f"must be > 0, got {number:g}")
    return number


def _vector(value: object, source: str, path: str, length: int) -> tuple[float, ...]:
    """Return ``value`` as a tuple of ``length`` finite numbers."""
    if not isinstance(value, list):
        raise WorldError(source, path, f"must be a list of {length} numbers, got {_describe(value)}")
    if len(value) != length:
        raise WorldError(source, path, f"must have exactly {length} numbers, got {len(value)}")
    return tuple(_number(item, source, f"{path}[{index}]") for index, item in enumerate(value))


def _check_max_above_min(lo: tuple[float, ...], hi: tuple[float, ...], source: str, path: str) -> None:
    """Raise WorldError at ``path.max`` unless max > min on every axis."""
    for axis, (low, high) in zip("xyz", zip(lo, hi, strict=True), strict=False):
        if high <= low:
            raise WorldError(source, f"{path}.max", f"{axis} must exceed {path}.min ({high:g} <= {low:g})")


# ---------------------------------------------------------------- sections


def _parse_name(raw: dict, source: str) -> str:
    """Return the world name; it must match [a-z0-9-]+."""
    name = raw["name"]
    if not isinstance(name, str) or not NAME_PATTERN.fullmatch(name):
        raise WorldError(source, "name", f"must match [a-z0-9-]+, got {_describe(name)}")
    return name


def _parse_header(raw: dict, source: str) -> tuple[str, str]:
    """Check ``format`` and return (name, description)."""
    if raw["format"] != FORMAT_ID:
        raise WorldError(source, "format", f"must be exactly {FORMAT_ID!r}, got {_describe(raw['format'])}")
    description = raw.get("description", "")
    if not isinstance(description, str):
        raise WorldError(source, "description", f"must be text, got {_describe(description)}")
    return _parse_name(raw, source), description


def _parse_arena(value: object, source: str) -> Arena:
    """Return the Arena from the ``arena`` mapping."""
    raw = _mapping(value, source, "arena", ("min", "max"), ("wall_height", "wall_thickness"))
    lo = _vector(raw["min"], source, "arena.min", 2)
    hi = _vector(raw["max"], source, "arena.max", 2)
    _check_max_above_min(lo, hi, source, "arena")
    wall_height_m = _number(raw.get("wall_height", 1.0), source, "arena.wall_height")
    if wall_height_m < 0:
        raise WorldError(source, "arena.wall_height", f"must be >= 0 (0 = no walls), got {wall_height_m:g}")
    wall_thickness_m = _positive(raw.get("wall_thickness", 0.1), source, "arena.wall_thickness")
    return Arena(lo, hi, wall_height_m, wall_thickness_m)  # type: ignore[arg-type]


def _parse_evaluation(value: object, arena: Arena, source: str) -> Aabb:
    """Return the evaluation box; it must lie inside the arena and above the floor."""
    raw = _mapping(value, source, "evaluation", ("min", "max"), ())
    lo = _vector(raw["min"], source, "evaluation.min", 3)
    hi = _vector(raw["max"], source, "evaluation.max", 3)
    _check_max_above_min(lo, hi, source, "evaluation")
    if lo[2] < 0:
        raise WorldError(source, "evaluation.min", f"z must be >= 0 (the floor), got {lo[2]:g}")
    for axis in (0, 1):
        if lo[axis] < arena.min_xy[axis]:
            fault = f"{'xy'[axis]} = {lo[axis]:g} lies outside the arena (min {arena.min_xy[axis]:g})"
            raise WorldError(source, "evaluation.min", fault)
        if hi[axis] > arena.max_xy[axis]:
            fault = f"{'xy'[axis]} = {hi[axis]:g} lies outside the arena (max {arena.max_xy[axis]:g})"
            raise WorldError(source, "evaluation.max", fault)
    return Aabb(lo, hi)  # type: ignore[arg-type]


def _parse_shape(value: object, source: str, path: str) -> str:
    """Return the obstacle's ``shape``, which must be box, cylinder or sphere."""
    if not isinstance(value, dict):
        raise WorldError(source, path, f"must be a mapping, got {_describe(value)}")
    if "shape" not in value:
        raise WorldError(source, f"{path}.shape", "required key is missing")
    if value["shape"] not in SHAPE_KEYS:
        raise WorldError(
            source, f"{path}.shape", f"must be box, cylinder or sphere, got {_describe(value['shape'])}"
        )
    if value["shape"] != "box" and "yaw" in value:
        raise WorldError(source, f"{path}.yaw", f"yaw is allowed on boxes only, not on a {value['shape']}")
    return value["shape"]


def _parse_obstacle(value: object, source: str, path: str) -> Obstacle:
    """Return one obstacle from its mapping."""
    shape = _parse_shape(value, source, path)
    raw = _mapping(value, source, path, *SHAPE_KEYS[shape])
    center = _vector(raw["center"], source, f"{path}.center", 3)
    if shape == "box":
        size = _vector(raw["size"], source, f"{path}.size", 3)
        for index, edge_m in enumerate(size):
            _positive(edge_m, source, f"{path}.size[{index}]")
        return Box(center, size, _number(raw.get("yaw", 0.0), source, f"{path}.yaw"))  # type: ignore[arg-type]
    radius_m = _positive(raw["radius"], source, f"{path}.radius")
    if shape == "cylinder":
        return Cylinder(center, radius_m, _positive(raw["height"], source, f"{path}.height"))  # type: ignore[arg-type]
    return Sphere(center, radius_m)  # type: ignore[arg-type]


def _parse_obstacles(value: object, source: str) -> tuple[Obstacle, ...]:
    """Return the obstacles from the ``obstacles`` list."""
    if not isinstance(value, list):
        raise WorldError(source, "obstacles", f"must be a list, got {_describe(value)}")
    return tuple(_parse_obstacle(item, source, f"obstacles[{index}]") for index, item in enumerate(value))


def _check_start_free(
    start: tuple[float, ...], arena: Arena, obstacles: tuple[Obstacle, ...], source: str, path: str
) -> None:
    """Raise WorldError when the start lies outside the arena interior or inside an obstacle."""
    x, y = start[0], start[1]
    if not (arena.min_xy[0] < x < arena.max_xy[0] and arena.min_xy[1] < y < arena.max_xy[1]):
        raise WorldError(
            source, path, f"({x:g}, {y:g}) is not strictly inside the arena (in or beyond a wall)"
        )
    for index, obstacle in enumerate(obstacles):
        if obstacle_footprint_contains(obstacle, x, y, 0.0, START_PROBE_TOP_M):
            raise WorldError(source, path, f"({x:g}, {y:g}) lies inside obstacles[{index}]")


def _parse_starts(value: object, arena: Arena, obstacles: tuple[Obstacle, ...], source: str) -> tuple:
    """Return the start poses (x, y, yaw_deg); at least one, each free of walls and obstacles."""
    if not isinstance(value, list):
        raise WorldError(source, "starts", f"must be a list of [x, y, yaw] poses, got {_describe(value)}")
    if not value:
        raise WorldError(source, "starts", "must list at least one start pose")
    starts = []
    for index, item in enumerate(value):
        start = _vector(item, source, f"starts[{index}]", 3)
        _check_start_free(start, arena, obstacles, source, f"starts[{index}]")
        starts.append(start)
    return tuple(starts)


# ---------------------------------------------------------------- public entry points


def parse_world(text: str, source: str) -> World:
    """Parse and validate world-file ``text``; ``source`` names the file in errors."""
    raw = _mapping(_load_yaml(text, source), source, "", TOP_REQUIRED, TOP_OPTIONAL)
    name, description = _parse_header(raw, source)
    arena = _parse_arena(raw["arena"], source)
    evaluation = _parse_evaluation(raw["evaluation"], arena, source)
    obstacles = _parse_obstacles(raw.get("obstacles", []), source)
    starts = _parse_starts(raw["starts"], arena, obstacles, source)
    return World(name, description, arena, evaluation, obstacles, starts, source)

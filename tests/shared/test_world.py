"""The world format (docs/world-format.md): one test per rule, the example file, shipped worlds, geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage

from services.worlds import load_world, shipped_world_names, shipped_worlds_dir
from shared.world import (
    Arena,
    Box,
    Cylinder,
    Sphere,
    World,
    WorldError,
    check_robot_count,
    obstacle_aabb,
    obstacle_footprint_contains,
    parse_world,
)

SOURCE = "bad.yaml"

BASE = """\
format: octofleet-world/1
name: tiny
arena:
  min: [-2.0, -2.0]
  max: [2.0, 2.0]
evaluation:
  min: [-1.5, -1.5, 0.0]
  max: [1.5, 1.5, 0.5]
obstacles:
  - {shape: box, center: [1.0, 1.0, 0.25], size: [0.5, 0.5, 0.5], yaw: 30}
  - {shape: cylinder, center: [-1.0, 1.0, 0.3], radius: 0.2, height: 0.6}
  - {shape: sphere, center: [1.0, -1.0, 0.25], radius: 0.25}
starts:
  - [0.0, 0.0, 90]
"""

BOX = "{shape: box, center: [1.0, 1.0, 0.25], size: [0.5, 0.5, 0.5], yaw: 30}"
CYL = "{shape: cylinder, center: [-1.0, 1.0, 0.3], radius: 0.2, height: 0.6}"
SPH = "{shape: sphere, center: [1.0, -1.0, 0.25], radius: 0.25}"
START = "  - [0.0, 0.0, 90]\n"
ARENA_MAX = "  max: [2.0, 2.0]\n"
EVAL_MIN = "  min: [-1.5, -1.5, 0.0]\n"
EVAL_MAX = "  max: [1.5, 1.5, 0.5]\n"
OBSTACLES = f"obstacles:\n  - {BOX}\n  - {CYL}\n  - {SPH}\n"

# (old text in BASE, replacement, expected key path): each breaks exactly one rule.
BROKEN = {
    "format-wrong": ("format: octofleet-world/1", "format: octofleet-world/2", "format"),
    "format-missing": ("format: octofleet-world/1\n", "", "format"),
    "name-pattern": ("name: tiny", "name: Tiny_World", "name"),
    "name-not-text": ("name: tiny", "name: 42", "name"),
    "name-missing": ("name: tiny\n", "", "name"),
    "description-not-text": ("name: tiny", "name: tiny\ndescription: [a, b]", "description"),
    "unknown-top-key": ("name: tiny", "name: tiny\ncolour: red", "colour"),
    "duplicate-top-key": ("name: tiny", "name: tiny\nname: other", "name"),
    "duplicate-nested-key": (ARENA_MAX, ARENA_MAX + "  max: [3.0, 3.0]\n", "arena.max"),
    "arena-missing": ("arena:\n  min: [-2.0, -2.0]\n" + ARENA_MAX, "", "arena"),
    "arena-not-mapping": ("arena:\n  min: [-2.0, -2.0]\n" + ARENA_MAX, "arena: 4\n", "arena"),
    "arena-unknown-key": (ARENA_MAX, ARENA_MAX + "  colour: red\n", "arena.colour"),
    "arena-max-missing": (ARENA_MAX, "", "arena.max"),
    "arena-min-length": ("  min: [-2.0, -2.0]\n", "  min: [-2.0, -2.0, 0.0]\n", "arena.min"),
    "arena-max-length": (ARENA_MAX, "  max: [2.0]\n", "arena.max"),
    "arena-min-not-list": ("  min: [-2.0, -2.0]\n", "  min: -2.0\n", "arena.min"),
    "arena-min-string": ("  min: [-2.0, -2.0]\n", "  min: [a, -2.0]\n", "arena.min[0]"),
    "arena-max-x-not-above-min": (ARENA_MAX, "  max: [-2.0, 2.0]\n", "arena.max"),
    "arena-max-y-not-above-min": (ARENA_MAX, "  max: [2.0, -3.0]\n", "arena.max"),
    "wall-height-negative": (ARENA_MAX, ARENA_MAX + "  wall_height: -0.5\n", "arena.wall_height"),
    "wall-height-bool": (ARENA_MAX, ARENA_MAX + "  wall_height: true\n", "arena.wall_height"),
    "wall-height-quoted": (ARENA_MAX, ARENA_MAX + "  wall_height: '1.0'\n", "arena.wall_height"),
    "wall-height-nan": (ARENA_MAX, ARENA_MAX + "  wall_height: .nan\n", "arena.wall_height"),
    "wall-height-huge-int": (ARENA_MAX, ARENA_MAX + f"  wall_height: {10**400}\n", "arena.wall_height"),
    "wall-thickness-zero": (ARENA_MAX, ARENA_MAX + "  wall_thickness: 0\n", "arena.wall_thickness"),
    "wall-thickness-inf": (ARENA_MAX, ARENA_MAX + "  wall_thickness: .inf\n", "arena.wall_thickness"),
    "evaluation-missing": ("evaluation:\n" + EVAL_MIN + EVAL_MAX, "", "evaluation"),
    "evaluation-unknown-key": (EVAL_MAX, EVAL_MAX + "  step: 0.1\n", "evaluation.step"),
    "evaluation-min-length": (EVAL_MIN, "  min: [-1.5, -1.5]\n", "evaluation.min"),
    "evaluation-max-z-not-above-min": (EVAL_MAX, "  max: [1.5, 1.5, 0.0]\n", "evaluation.max"),
    "evaluation-below-floor": (EVAL_MIN, "  min: [-1.5, -1.5, -0.1]\n", "evaluation.min"),
    "evaluation-min-outside-arena": (EVAL_MIN, "  min: [-2.5, -1.5, 0.0]\n", "evaluation.min"),
    "evaluation-max-outside-arena": (EVAL_MAX, "  max: [1.5, 2.1, 0.5]\n", "evaluation.max"),
    "obstacles-not-list": (OBSTACLES, "obstacles: 3\n", "obstacles"),
    "obstacles-null": (OBSTACLES, "obstacles:\n", "obstacles"),
    "obstacle-not-mapping": (BOX, "5", "obstacles[0]"),
    "shape-missing": (BOX, "{center: [1.0, 1.0, 0.25], size: [0.5, 0.5, 0.5]}", "obstacles[0].shape"),
    "shape-unknown": (CYL, CYL.replace("cylinder", "cone"), "obstacles[1].shape"),
    "obstacle-unknown-key": (BOX, BOX.replace("yaw: 30", "yaw: 30, mass: 2"), "obstacles[0].mass"),
    "box-size-missing": (BOX, BOX.replace(" size: [0.5, 0.5, 0.5],", ""), "obstacles[0].size"),
    "box-size-length": (BOX, BOX.replace("[0.5, 0.5, 0.5]", "[0.5, 0.5]"), "obstacles[0].size"),
    "box-size-zero": (BOX, BOX.replace("[0.5, 0.5, 0.5]", "[0.5, 0.5, 0]"), "obstacles[0].size[2]"),
    "box-yaw-not-number": (BOX, BOX.replace("yaw: 30", "yaw: north"), "obstacles[0].yaw"),
    "center-missing": (SPH, "{shape: sphere, radius: 0.25}", "obstacles[2].center"),
    "center-length": (SPH, SPH.replace("[1.0, -1.0, 0.25]", "[1.0, -1.0]"), "obstacles[2].center"),
    "center-inf": (SPH, SPH.replace("[1.0, -1.0, 0.25]", "[.inf, -1.0, 0.25]"), "obstacles[2].center[0]"),
    "cylinder-yaw": (CYL, CYL.replace("height: 0.6", "height: 0.6, yaw: 10"), "obstacles[1].yaw"),
    "sphere-yaw": (SPH, SPH.replace("radius: 0.25", "radius: 0.25, yaw: 0"), "obstacles[2].yaw"),
    "cylinder-radius-negative": (CYL, CYL.replace("radius: 0.2", "radius: -0.2"), "obstacles[1].radius"),
    "cylinder-height-zero": (CYL, CYL.replace("height: 0.6", "height: 0"), "obstacles[1].height"),
    "cylinder-height-missing": (CYL, CYL.replace(", height: 0.6", ""), "obstacles[1].height"),
    "sphere-radius-zero": (SPH, SPH.replace("radius: 0.25", "radius: 0"), "obstacles[2].radius"),
    "sphere-height": (SPH, SPH.replace("radius: 0.25", "radius: 0.25, height: 1"), "obstacles[2].height"),
    "starts-missing": ("starts:\n" + START, "", "starts"),
    "starts-empty": ("starts:\n" + START, "starts: []\n", "starts"),
    "starts-not-list": ("starts:\n" + START, "starts: {x: 0}\n", "starts"),
    "start-length": (START, "  - [0.0, 0.0]\n", "starts[0]"),
    "start-yaw-bool": (START, "  - [0.0, 0.0, yes]\n", "starts[0][2]"),
    "start-on-wall-line": (START, START + "  - [2.0, 0.0, 0]\n", "starts[1]"),
    "start-outside-arena": (START, START + "  - [0.0, -2.05, 0]\n", "starts[1]"),
    "start-in-box": (START, START + "  - [1.0, 1.0, 0]\n", "starts[1]"),
    "start-in-cylinder": (START, START + "  - [-1.1, 1.1, 0]\n", "starts[1]"),
    "start-in-sphere": (START, START + "  - [1.2, -1.0, 0]\n", "starts[1]"),
}


def _broken(old: str, new: str) -> str:
    """Return BASE with ``old`` (which must occur exactly once) replaced by ``new``."""
    assert BASE.count(old) == 1, old
    return BASE.replace(old, new)


def _parse(text: str) -> World:
    """Parse ``text`` as the file SOURCE."""
    return parse_world(text, SOURCE)


def test_base_snippet_is_valid() -> None:
    """The snippet the rule tests break is itself a valid world."""
    world = _parse(BASE)
    assert world.name == "tiny" and len(world.obstacles) == 3 and world.source == SOURCE


@pytest.mark.parametrize(("old", "new", "key_path"), list(BROKEN.values()), ids=list(BROKEN))
def test_each_rule_is_enforced(old: str, new: str, key_path: str) -> None:
    """A snippet that breaks one rule raises a WorldError naming the file and the offending key."""
    with pytest.raises(WorldError) as caught:
        _parse(_broken(old, new))
    err = caught.value
    assert err.key_path == key_path
    assert err.source == SOURCE
    assert str(err).startswith(f"{SOURCE}: {key_path}: ")
    assert err.fault


@pytest.mark.parametrize(
    "text",
    ["", "# only a comment\n", "- 1\n- 2\n", "just text\n", "name: [unclosed\n", "a: 1\n---\nb: 2\n",
     "name: !!python/object:os.system ls\n", "a: " + "9" * 5000 + "\n"],
    ids=["empty", "comment", "top-list", "top-scalar", "bad-yaml", "two-docs", "python-tag", "giant-int"],
)
def test_file_level_errors(text: str) -> None:
    """Empty files, non-mapping top levels and broken YAML are errors that name the file."""
    with pytest.raises(WorldError) as caught:
        _parse(text)
    assert caught.value.key_path == ""
    assert str(caught.value).startswith(f"{SOURCE}: ")


def test_example_file_parses_to_expected_values() -> None:
    """The format's example file parses field by field to what it says."""
    world = load_world("example-format")
    assert world.name == "example-format"
    assert world.description.startswith("A small room")
    assert world.arena == Arena((-2.0, -2.0), (2.0, 2.0), 1.0, 0.1)
    assert world.evaluation.lo == (-1.8, -1.8, 0.0) and world.evaluation.hi == (1.8, 1.8, 0.5)
    assert world.obstacles == (
        Box((0.8, 0.8, 0.2), (0.4, 0.6, 0.4), 20.0),
        Cylinder((-0.9, 0.7, 0.3), 0.2, 0.6),
        Sphere((0.6, -0.9, 0.25), 0.25),
    )
    assert world.starts == ((-1.2, -1.2, 45.0), (1.2, -1.4, 135.0))
    assert world.source.endswith("example-format.yaml")


def test_numbers_come_back_as_floats() -> None:
    """Integers in the file become floats in the World."""
    world = _parse(BASE)
    assert all(isinstance(v, float) for v in world.starts[0])
    assert isinstance(world.obstacles[0].yaw_deg, float)


def test_defaults_apply() -> None:
    """wall_height 1.0, wall_thickness 0.1, yaw 0, description '' and no obstacles by default."""
    text = _broken(OBSTACLES, "")
    world = _parse(text)
    assert world.arena.wall_height_m == 1.0 and world.arena.wall_thickness_m == 0.1
    assert world.description == "" and world.obstacles == ()
    box = _parse(_broken(BOX, BOX.replace(", yaw: 30", ""))).obstacles[0]
    assert box.yaw_deg == 0.0


def test_zero_wall_height_means_no_walls() -> None:
    """wall_height 0 is allowed."""
    world = _parse(_broken(ARENA_MAX, ARENA_MAX + "  wall_height: 0\n"))
    assert world.arena.wall_height_m == 0.0


def test_empty_obstacle_list_and_touching_arena_edge_evaluation_are_fine() -> None:
    """An explicit empty obstacle list and an evaluation box equal to the arena are valid."""
    text = _broken(OBSTACLES, "obstacles: []\n")
    text = text.replace(EVAL_MIN, "  min: [-2.0, -2.0, 0.0]\n").replace(EVAL_MAX, "  max: [2.0, 2.0, 3.0]\n")
    world = _parse(text)
    assert world.obstacles == () and world.evaluation.lo == (-2.0, -2.0, 0.0)


def _yawed_box_world(start_xy: tuple[float, float]) -> str:
    """Return a world with one thin box (1.0 x 0.2 m) turned 45 degrees at (1, 1) and a start at start_xy."""
    box = "{shape: box, center: [1.0, 1.0, 0.25], size: [1.0, 0.2, 0.5], yaw: 45}"
    text = _broken(OBSTACLES, f"obstacles:\n  - {box}\n")
    return text.replace(START, START + f"  - [{start_xy[0]!r}, {start_xy[1]!r}, 0]\n")


def test_start_inside_yawed_box_is_caught() -> None:
    """A start 0.4 m along the turned box's long axis is inside it (it would miss the unturned box)."""
    along = 0.4 / math.sqrt(2)
    with pytest.raises(WorldError) as caught:
        _parse(_yawed_box_world((1.0 + along, 1.0 + along)))
    assert caught.value.key_path == "starts[1]"
    assert "obstacles[0]" in caught.value.fault


def test_start_just_outside_yawed_box_is_fine() -> None:
    """A start 2 cm beyond the turned box's side face is valid."""
    across = (0.1 + 0.02) / math.sqrt(2)
    world = _parse(_yawed_box_world((1.0 - across, 1.0 + across)))
    assert len(world.starts) == 2


def test_start_under_floating_obstacle_is_fine() -> None:
    """Only obstacles meeting z = 0 .. 0.5 m above the start count; a box from 0.6 m up does not."""
    high = "{shape: box, center: [0.0, 0.0, 0.8], size: [0.4, 0.4, 0.4]}"
    world = _parse(_broken(BOX, high))
    assert world.obstacles[0].center == (0.0, 0.0, 0.8)


def test_start_under_low_sphere_is_caught() -> None:
    """A sphere whose bottom reaches down to 0.45 m above the start blocks it."""
    low = "{shape: sphere, center: [0.0, 0.0, 0.75], radius: 0.3}"
    with pytest.raises(WorldError) as caught:
        _parse(_broken(SPH, low))
    assert caught.value.key_path == "starts[0]"


def test_footprint_contains_per_shape() -> None:
    """The vertical-segment test respects each solid's horizontal and vertical extent."""
    box = Box((0.0, 0.0, 0.5), (2.0, 0.2, 1.0), 90.0)
    assert obstacle_footprint_contains(box, 0.0, 0.9, 0.0, 0.5)
    assert not obstacle_footprint_contains(box, 0.9, 0.0, 0.0, 0.5)
    assert not obstacle_footprint_contains(box, 0.0, 0.0, 1.1, 2.0)
    cylinder = Cylinder((0.0, 0.0, 1.0), 0.5, 0.4)
    assert obstacle_footprint_contains(cylinder, 0.4, 0.0, 0.0, 0.85)
    assert not obstacle_footprint_contains(cylinder, 0.4, 0.0, 0.0, 0.75)
    sphere = Sphere((0.0, 0.0, 1.0), 0.5)
    assert obstacle_footprint_contains(sphere, 0.0, 0.0, 0.0, 0.55)
    assert not obstacle_footprint_contains(sphere, 0.4, 0.0, 0.0, 0.65)
    assert not obstacle_footprint_contains(sphere, 0.51, 0.0, 0.0, 2.0)


def test_obstacle_aabb() -> None:
    """Bounding boxes grow with yaw for boxes and are exact for cylinders and spheres."""
    lo, hi = obstacle_aabb(Box((1.0, 2.0, 0.5), (1.0, 1.0, 1.0), 45.0))
    assert hi[0] - lo[0] == pytest.approx(math.sqrt(2)) and (lo[2], hi[2]) == (0.0, 1.0)
    assert obstacle_aabb(Cylinder((0.0, 0.0, 0.3), 0.2, 0.6)) == ((-0.2, -0.2, 0.0), (0.2, 0.2, 0.6))
    assert obstacle_aabb(Sphere((1.0, 1.0, 1.0), 0.5)) == ((0.5, 0.5, 0.5), (1.5, 1.5, 1.5))


def test_check_robot_count() -> None:
    """Asking for more robots than starts is an error; zero robots is a ValueError."""
    world = load_world("example-format")
    check_robot_count(world, 2)
    with pytest.raises(WorldError) as caught:
        check_robot_count(world, 3)
    assert caught.value.key_path == "starts" and "3 robots" in str(caught.value)
    with pytest.raises(ValueError):
        check_robot_count(world, 0)


def test_start_pose_is_in_radians() -> None:
    """World.start_pose turns the file's degrees into radians."""
    pose = load_world("example-format").start_pose(1)
    assert (pose.x, pose.y) == (1.2, -1.4) and pose.yaw == pytest.approx(math.radians(135))


def test_load_world_by_path(tmp_path) -> None:
    """load_world accepts any file path, and errors name that path."""
    good = tmp_path / "mine.yaml"
    good.write_text(BASE, encoding="utf-8")
    assert load_world(str(good)).source == str(good)
    bad = tmp_path / "broken.yaml"
    bad.write_text(_broken("name: tiny", "name: Tiny"), encoding="utf-8")
    with pytest.raises(WorldError, match=r"broken\.yaml: name: "):
        load_world(str(bad))


def test_load_world_missing_file(tmp_path) -> None:
    """A missing file is a WorldError naming the path."""
    missing = tmp_path / "nope.yaml"
    with pytest.raises(WorldError, match="no such file") as caught:
        load_world(str(missing))
    assert caught.value.source == str(missing)


# ---------------------------------------------------------------- shipped worlds

ROBOT_RADIUS_M = 0.18
START_CLEARANCE_M = 0.4
GRID_M = 0.04


def test_shipped_world_names() -> None:
    """The required worlds ship, each as shared/worlds/<name>.yaml."""
    names = shipped_world_names()
    assert {"thesis-single", "thesis-multi", "office", "cluttered-hall", "example-format"} <= set(names)
    assert all((shipped_worlds_dir() / f"{name}.yaml").is_file() for name in names)


@pytest.mark.parametrize("name", shipped_world_names())
def test_shipped_world_validates(name: str) -> None:
    """Every shipped world parses, and its name matches its file name."""
    world = load_world(name)
    assert world.name == name and world.starts


def _occupancy(world: World) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (occupied grid, x centres, y centres) of obstacles meeting z = 0 .. 0.5 m, GRID_M cells."""
    xs = np.arange(world.arena.min_xy[0] + GRID_M / 2, world.arena.max_xy[0], GRID_M)
    ys = np.arange(world.arena.min_xy[1] + GRID_M / 2, world.arena.max_xy[1], GRID_M)
    occupied = np.zeros((len(xs), len(ys)), dtype=bool)
    for obstacle in world.obstacles:
        lo, hi = obstacle_aabb(obstacle)
        for i in np.nonzero((xs >= lo[0]) & (xs <= hi[0]))[0]:
            for j in np.nonzero((ys >= lo[1]) & (ys <= hi[1]))[0]:
                occupied[i, j] |= obstacle_footprint_contains(obstacle, xs[i], ys[j], 0.0, 0.5)
    return occupied, xs, ys


def _drivable_components(world: World, body_radius_m: float) -> tuple[np.ndarray, int, list[int]]:
    """Return (labels, count, start labels) of the floor a disc of ``body_radius_m`` can centre on."""
    occupied, xs, ys = _occupancy(world)
    clearance_m = ndimage.distance_transform_edt(np.pad(~occupied, 1))[1:-1, 1:-1] * GRID_M
    labels, count = ndimage.label(clearance_m > body_radius_m + GRID_M)
    cells = [(int((x - xs[0]) / GRID_M + 0.5), int((y - ys[0]) / GRID_M + 0.5)) for x, y, _ in world.starts]
    return labels, count, [int(labels[c]) for c in cells]


@pytest.mark.parametrize("name", shipped_world_names())
def test_shipped_world_is_one_reachable_region(name: str) -> None:
    """A 0.18 m robot can reach the whole floor from every start: one drivable region, all starts in it."""
    _, count, start_labels = _drivable_components(load_world(name), ROBOT_RADIUS_M)
    assert count == 1 and set(start_labels) == {1}


@pytest.mark.parametrize("name", shipped_world_names())
def test_shipped_world_gaps_are_generous(name: str) -> None:
    """Even a 0.6 m wide body reaches the whole floor, so no gap narrower than about 0.6 m cuts it off."""
    _, count, start_labels = _drivable_components(load_world(name), 0.3 - GRID_M)
    assert count == 1 and set(start_labels) == {1}


@pytest.mark.parametrize("name", shipped_world_names())
def test_shipped_starts_keep_clear_of_obstacles_and_walls(name: str) -> None:
    """Every start is at least 0.4 m from the walls and from every obstacle."""
    world = load_world(name)
    for x, y, _ in world.starts:
        assert min(x - world.arena.min_xy[0], world.arena.max_xy[0] - x) >= START_CLEARANCE_M
        assert min(y - world.arena.min_xy[1], world.arena.max_xy[1] - y) >= START_CLEARANCE_M
        ring = [(x + r * math.cos(a), y + r * math.sin(a)) for r in (0.1, 0.2, 0.3, 0.4)
                for a in np.linspace(0, 2 * math.pi, 48, endpoint=False)]
        for obstacle in world.obstacles:
            assert not any(obstacle_footprint_contains(obstacle, px, py, 0.0, 0.5) for px, py in ring)


def _floor_area_m2(world: World) -> float:
    """Return the floor area the obstacles cover (overlaps counted once), in m²."""
    return float(_occupancy(world)[0].sum()) * GRID_M**2


def test_thesis_single_matches_the_thesis_setup() -> None:
    """6 x 6 m arena, 5 x 5 m x 0.5 m evaluation, ~1.6 m² of mixed obstacles, first start near a corner."""
    world = load_world("thesis-single")
    assert world.arena.min_xy == (-3.0, -3.0) and world.arena.max_xy == (3.0, 3.0)
    assert world.evaluation.lo == (-2.5, -2.5, 0.0) and world.evaluation.hi == (2.5, 2.5, 0.5)
    assert {type(o) for o in world.obstacles} == {Box, Cylinder, Sphere}
    assert 1.4 <= _floor_area_m2(world) <= 1.8
    assert world.starts[0] == (-2.0, -2.0, 45.0) and len(world.starts) == 3


def test_thesis_multi_matches_the_thesis_setup() -> None:
    """10 x 10 m arena, all of it evaluated, three starts side by side facing +y, a fourth for joining."""
    world = load_world("thesis-multi")
    assert world.arena.min_xy == (-5.0, -5.0) and world.arena.max_xy == (5.0, 5.0)
    assert world.evaluation.lo == (-5.0, -5.0, 0.0) and world.evaluation.hi == (5.0, 5.0, 0.5)
    assert world.starts[:3] == ((-1.0, -4.0, 90.0), (0.0, -4.0, 90.0), (1.0, -4.0, 90.0))
    assert len(world.starts) == 4


def test_office_and_hall_sizes() -> None:
    """The office has walls and 4 corridor starts; the hall has 20-30 obstacles and 4 starts."""
    office, hall = load_world("office"), load_world("cluttered-hall")
    assert len(office.starts) == 4 and len(office.obstacles) >= 10
    assert len(hall.starts) == 4 and 20 <= len(hall.obstacles) <= 30

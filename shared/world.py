"""The OctoFleet world model (format ``octofleet-world/1``, see WORLD_FORMAT.md): data types and parser."""

from __future__ import annotations

from dataclasses import dataclass

from shared.geometry import Aabb, Pose2D

FORMAT_ID = "octofleet-world/1"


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
        import math

        if not 0 <= index < len(self.starts):
            raise IndexError(f"world {self.name} has {len(self.starts)} starts, asked for robot {index + 1}")
        x, y, yaw = self.starts[index]
        return Pose2D(x, y, math.radians(yaw))

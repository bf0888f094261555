"""The PyBullet simulation backend: static world, differential-drive robots, odometry, SLAM and depth.

Each robot is a fixed base joined to its round body through prismatic-x, prismatic-y and revolute-z
joints, driven by velocity motors with finite forces: kinematics are exact while nothing is touched,
and walls and other robots really stop it.
"""

from __future__ import annotations

import contextlib
import math
import zlib
from dataclasses import dataclass, field, fields

import numpy as np

from shared.body import DEFAULT_BODY, RobotBody
from shared.geometry import Pose2D, wrap_angle
from shared.sensor import SensorSpec, ray_directions
from shared.world import Box, Cylinder, Sphere, World
from sim.backend import DepthFrame, Odometry, RobotTruth, SimBackend, SlamPose
from sim.bullet import p
from sim.raycast import Open3dRaycaster, PyBulletRaycaster, RobotCylinder, wall_boxes

# The body's collision shape floats this far above the floor so it never touches it, in metres.
BODY_LIFT_M = 0.01
BODY_MASS_KG = 6.3  # a TurtleBot 2 base
HELPER_MASS_KG = 0.05  # the massless-in-spirit links between the fixed base and the body
MOTOR_FORCE_N = 150.0  # finite, so contacts win: ~24x what the 0.6 m/s² ramp needs
MOTOR_TORQUE_NM = 20.0
# A contact starts below ENTER and ends above LEAVE (metres): hysteresis so grazing a wall counts once.
CONTACT_ENTER_M = 1e-3
CONTACT_LEAVE_M = 5e-3
# Driving is blocked when the heading points into a contact normal by more than this cosine (~1 degree).
BLOCK_COS = 0.02
RAYCASTERS = ("open3d", "pybullet")


@dataclass(frozen=True)
class SimSettings:
    """Physics, robot limits and noise of the simulation (units in the names).

    The robot's radius and height are stored flat (tests and callers set and read them by name), with the
    defaults of the one RobotBody; ``body`` returns them as a RobotBody."""

    physics_dt_s: float = 1.0 / 120.0
    max_speed_mps: float = 0.4
    max_yaw_rate_radps: float = 1.2
    max_accel_mps2: float = 0.6
    max_yaw_accel_radps2: float = 2.5
    robot_radius_m: float = DEFAULT_BODY.radius_m
    robot_height_m: float = DEFAULT_BODY.height_m
    # Odometry random walk: 1 sigma after 1 m (1 rad), growing with the square root of distance (angle).
    odom_trans_noise_frac: float = 0.02
    odom_yaw_noise_frac: float = 0.02
    odom_yaw_bias_radpm: float = 0.005  # systematic yaw drift per metre driven
    slam_noise_xy_m: float = 0.01
    slam_noise_yaw_rad: float = 0.005
    sensor: SensorSpec = field(default_factory=SensorSpec)
    sensor_noise: bool = True
    raycaster: str = "open3d"  # "open3d" (fast) or "pybullet" (reference)

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float | int) and not isinstance(value, bool) and not math.isfinite(value):
                raise ValueError(f"SimSettings.{f.name} must be finite, got {value}")
        positive = (
            "physics_dt_s",
            "max_speed_mps",
            "max_yaw_rate_radps",
            "max_accel_mps2",
            "max_yaw_accel_radps2",
            "robot_radius_m",
            "robot_height_m",
        )
        for name in positive:
            if getattr(self, name) <= 0:
                raise ValueError(f"SimSettings.{name} must be > 0, got {getattr(self, name)}")
        non_negative = (
            "odom_trans_noise_frac",
            "odom_yaw_noise_frac",
            "slam_noise_xy_m",
            "slam_noise_yaw_rad",
        )
        for name in non_negative:
            if getattr(self, name) < 0:
                raise ValueError(f"SimSettings.{name} must be >= 0, got {getattr(self, name)}")
        if self.physics_dt_s > 0.05:
            raise ValueError(f"SimSettings.physics_dt_s must be <= 0.05 s, got {self.physics_dt_s}")
        if not isinstance(self.sensor, SensorSpec):
            raise ValueError("SimSettings.sensor must be a SensorSpec")
        if self.raycaster not in RAYCASTERS:
            raise ValueError(f"SimSettings.raycaster must be one of {RAYCASTERS}, got {self.raycaster!r}")

    @property
    def body(self) -> RobotBody:
        """Return the simulated robots' body."""
        return RobotBody(radius_m=self.robot_radius_m, height_m=self.robot_height_m)


class _Robot:
    """Book-keeping for one robot: body, commands, truth cache, odometry and noise streams."""

    def __init__(self, body: int, start: Pose2D, seed: int, name: str) -> None:
        self.body = body
        self.start = start
        self.start_inv = start.inverse()
        self.cmd_v_mps = 0.0
        self.cmd_w_radps = 0.0
        self.ramp_v_mps = 0.0
        self.ramp_w_radps = 0.0
        self.pose = start
        self.v_mps = 0.0
        self.w_radps = 0.0
        self.a_mps2 = 0.0
        self.collisions = 0
        self.in_contact = False
        self.touch_normals: list[tuple[float, float]] = []  # planar contact normals, pointing at the robot
        self.odom = Pose2D()
        self.odom_v_mps = 0.0
        self.odom_w_radps = 0.0
        key = zlib.crc32(name.encode())  # noise depends on the seed and the name, not the spawn order
        self.odom_rng, self.slam_rng, self.depth_rng = (
            np.random.default_rng(s) for s in np.random.SeedSequence([seed, key]).spawn(3)
        )


class PyBulletSim(SimBackend):
    """PyBullet in DIRECT mode: one physics client per instance, so several sims can coexist."""

    def __init__(self, world: World, settings: SimSettings | None = None, seed: int = 0) -> None:
        self.world = world
        self.settings = settings or SimSettings()
        self.seed = seed
        self._client = p.connect(p.DIRECT)
        self._steps = 0
        self._robots: dict[str, _Robot] = {}
        self._setup_physics()
        self._floor = self._add_floor()
        self._static_bodies = self._add_walls() + [self._add_obstacle(ob) for ob in world.obstacles]
        spec = self.settings.sensor
        self._dirs = np.array(ray_directions(spec))
        self._open3d = Open3dRaycaster(world) if self.settings.raycaster == "open3d" else None
        self._bullet_rays = PyBulletRaycaster(self._client, spec.max_range_m)

    # ---- setup -------------------------------------------------------------------------------------

    def _setup_physics(self) -> None:
        """Set gravity, the fixed step and determinism."""
        c = self._client
        p.setGravity(0, 0, -9.81, physicsClientId=c)
        p.setPhysicsEngineParameter(
            fixedTimeStep=self.settings.physics_dt_s,
            numSubSteps=0,
            deterministicOverlappingPairs=1,
            physicsClientId=c,
        )

    def _add_floor(self) -> int:
        """Add the floor plane at z = 0."""
        shape = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=self._client)
        return p.createMultiBody(0, shape, physicsClientId=self._client)

    def _static_box(self, center, size, yaw_rad: float) -> int:
        """Add a fixed box of full ``size`` at ``center``, turned ``yaw_rad`` about z."""
        c = self._client
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[s / 2.0 for s in size], physicsClientId=c)
        orn = p.getQuaternionFromEuler([0.0, 0.0, yaw_rad])
        return p.createMultiBody(0, shape, basePosition=center, baseOrientation=orn, physicsClientId=c)

    def _add_walls(self) -> list[int]:
        """Add the perimeter walls just outside the arena."""
        return [self._static_box(center, size, 0.0) for center, size in wall_boxes(self.world)]

    def _add_obstacle(self, ob) -> int:
        """Add one obstacle as a fixed body with its exact shape."""
        c = self._client
        if isinstance(ob, Box):
            return self._static_box(ob.center, ob.size, math.radians(ob.yaw_deg))
        if isinstance(ob, Cylinder):
            shape = p.createCollisionShape(
                p.GEOM_CYLINDER, radius=ob.radius, height=ob.height, physicsClientId=c
            )
        elif isinstance(ob, Sphere):
            shape = p.createCollisionShape(p.GEOM_SPHERE, radius=ob.radius, physicsClientId=c)
        else:
            raise TypeError(f"unknown obstacle type {type(ob).__name__}")
        return p.createMultiBody(0, shape, basePosition=ob.center, physicsClientId=c)

    def _create_robot_body(self, start: Pose2D) -> int:
        """Create the robot multibody: fixed base -> prismatic x -> prismatic y -> revolute z -> body."""
        c, s = self._client, self.settings
        body_shape = p.createCollisionShape(
            p.GEOM_CYLINDER,
            radius=s.robot_radius_m,
            height=s.robot_height_m,
            collisionFramePosition=[0.0, 0.0, BODY_LIFT_M + s.robot_height_m / 2.0],
            physicsClientId=c,
        )
        body = p.createMultiBody(
            baseMass=0.0,
            basePosition=[0.0, 0.0, 0.0],
            linkMasses=[HELPER_MASS_KG, HELPER_MASS_KG, BODY_MASS_KG],
            linkCollisionShapeIndices=[-1, -1, body_shape],
            linkVisualShapeIndices=[-1, -1, -1],
            linkPositions=[[0, 0, 0]] * 3,
            linkOrientations=[[0, 0, 0, 1]] * 3,
            linkInertialFramePositions=[[0, 0, 0]] * 3,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * 3,
            linkParentIndices=[0, 1, 2],
            linkJointTypes=[p.JOINT_PRISMATIC, p.JOINT_PRISMATIC, p.JOINT_REVOLUTE],
            linkJointAxis=[[1, 0, 0], [0, 1, 0], [0, 0, 1]],
            physicsClientId=c,
        )
        for j, q in enumerate(start.as_tuple()):
            p.resetJointState(body, j, q, 0.0, physicsClientId=c)
            p.changeDynamics(
                body,
                j,
                linearDamping=0.0,
                angularDamping=0.0,
                jointDamping=0.0,
                lateralFriction=0.2,
                physicsClientId=c,
            )
        p.setCollisionFilterPair(body, self._floor, 2, -1, 0, physicsClientId=c)  # the body never rests on it
        return body

    # ---- robots ------------------------------------------------------------------------------------

    def add_robot(self, name: str, start: Pose2D) -> None:
        """Spawn robot ``name`` at world pose ``start``; ValueError if taken or overlapping anything."""
        if name in self._robots:
            raise ValueError(f"robot {name!r} already exists")
        if not all(math.isfinite(v) for v in start.as_tuple()):
            raise ValueError(f"robot {name!r}: start pose must be finite, got {start}")
        reason = self._footprint_conflict(start.x, start.y)
        if reason:
            raise ValueError(f"robot {name!r} cannot start at ({start.x:.3f}, {start.y:.3f}): {reason}")
        start = Pose2D(start.x, start.y, wrap_angle(start.yaw))
        self._robots[name] = _Robot(self._create_robot_body(start), start, self.seed, name)

    def _footprint_conflict(self, x: float, y: float) -> str:
        """Return why a robot footprint at (x, y) overlaps the world or a robot, or "" if it is free."""
        r, z_lo, z_hi = self.settings.robot_radius_m, BODY_LIFT_M, BODY_LIFT_M + self.settings.robot_height_m
        a = self.world.arena
        has_walls = a.wall_height_m > 0 and a.wall_thickness_m > 0
        inside = a.min_xy[0] + r <= x <= a.max_xy[0] - r and a.min_xy[1] + r <= y <= a.max_xy[1] - r
        if has_walls and not inside:
            return "footprint crosses the arena walls"
        for i, ob in enumerate(self.world.obstacles):
            if obstacle_gap_m(ob, x, y, z_lo, z_hi) < r:
                return f"footprint overlaps obstacle {i} ({type(ob).__name__})"
        for other_name, other in self._robots.items():
            if math.hypot(other.pose.x - x, other.pose.y - y) < 2.0 * r:
                return f"footprint overlaps robot {other_name!r}"
        return ""

    def remove_robot(self, name: str) -> None:
        """Remove robot ``name``'s body."""
        robot = self._robot(name)
        p.removeBody(robot.body, physicsClientId=self._client)
        del self._robots[name]

    def robot_names(self) -> list[str]:
        """Return the robot names in spawn order."""
        return list(self._robots)

    def _robot(self, name: str) -> _Robot:
        """Return the robot called ``name``; KeyError if absent."""
        try:
            return self._robots[name]
        except KeyError:
            raise KeyError(f"unknown robot {name!r}") from None

    def set_cmd_vel(self, name: str, v_mps: float, w_radps: float) -> None:
        """Command body speeds, clipped to the limits (the ramp happens in ``step``)."""
        robot = self._robot(name)
        if not (math.isfinite(v_mps) and math.isfinite(w_radps)):
            raise ValueError(f"robot {name!r}: cmd_vel must be finite, got ({v_mps}, {w_radps})")
        s = self.settings
        robot.cmd_v_mps = min(max(float(v_mps), -s.max_speed_mps), s.max_speed_mps)
        robot.cmd_w_radps = min(max(float(w_radps), -s.max_yaw_rate_radps), s.max_yaw_rate_radps)

    # ---- time --------------------------------------------------------------------------------------

    @property
    def time_s(self) -> float:
        """Return the simulated time in seconds."""
        return self._steps * self.settings.physics_dt_s

    @property
    def dt_s(self) -> float:
        """Return the physics step in seconds."""
        return self.settings.physics_dt_s

    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` steps: ramp commands, drive motors, step, read back state."""
        if n < 0:
            raise ValueError(f"step count must be >= 0, got {n}")
        for _ in range(n):
            for robot in self._robots.values():
                self._drive(robot)
            p.stepSimulation(physicsClientId=self._client)
            self._steps += 1
            for robot in self._robots.values():
                self._read_back(robot)

    def _drive(self, robot: _Robot) -> None:
        """Ramp the command under the accel limits and set the world-frame joint velocity motors."""
        s, dt = self.settings, self.settings.physics_dt_s
        dv, dw = s.max_accel_mps2 * dt, s.max_yaw_accel_radps2 * dt
        robot.ramp_v_mps += min(max(robot.cmd_v_mps - robot.ramp_v_mps, -dv), dv)
        robot.ramp_w_radps += min(max(robot.cmd_w_radps - robot.ramp_w_radps, -dw), dw)
        yaw = robot.pose.yaw + robot.ramp_w_radps * dt / 2.0  # midpoint heading: the step follows the chord
        if self._blocked(robot, yaw):
            robot.ramp_v_mps = 0.0  # the wheels stall: no sideways sliding along what it pushes against
        v = robot.ramp_v_mps
        p.setJointMotorControlArray(
            robot.body,
            [0, 1, 2],
            p.VELOCITY_CONTROL,
            targetVelocities=[v * math.cos(yaw), v * math.sin(yaw), robot.ramp_w_radps],
            forces=[MOTOR_FORCE_N, MOTOR_FORCE_N, MOTOR_TORQUE_NM],
            physicsClientId=self._client,
        )

    def _read_back(self, robot: _Robot) -> None:
        """Update the robot's truth, odometry and contact state after a physics step."""
        (x, vx, _, _), (y, vy, _, _), (yaw, w, _, _) = p.getJointStates(
            robot.body, [0, 1, 2], physicsClientId=self._client
        )
        prev = robot.pose
        robot.pose = Pose2D(x, y, wrap_angle(yaw))
        yaw_mid = yaw - w * self.settings.physics_dt_s / 2.0  # the step's motion was along this heading
        v = math.cos(yaw_mid) * vx + math.sin(yaw_mid) * vy
        robot.a_mps2 = (v - robot.v_mps) / self.settings.physics_dt_s
        robot.v_mps, robot.w_radps = v, w
        self._integrate_odometry(robot, prev)
        self._update_contact(robot)

    def _integrate_odometry(self, robot: _Robot, prev: Pose2D) -> None:
        """Add the last step's measured wheel motion (true motion + distance-scaled noise + yaw bias)."""
        s, dt = self.settings, self.settings.physics_dt_s
        dyaw_rad = wrap_angle(robot.pose.yaw - prev.yaw)
        mid = prev.yaw + dyaw_rad / 2.0
        dx, dy = robot.pose.x - prev.x, robot.pose.y - prev.y
        ds_m = math.cos(mid) * dx + math.sin(mid) * dy  # wheels only measure motion along the heading
        n_trans, n_yaw = (float(n) for n in robot.odom_rng.standard_normal(2))
        ds_m += s.odom_trans_noise_frac * math.sqrt(abs(ds_m)) * n_trans  # variance grows with distance
        dyaw_rad += s.odom_yaw_noise_frac * math.sqrt(abs(dyaw_rad)) * n_yaw
        dyaw_rad += s.odom_yaw_bias_radpm * abs(ds_m)  # systematic drift, e.g. unequal wheel radii
        o = robot.odom
        mid = o.yaw + dyaw_rad / 2.0  # midpoint heading for the arc
        robot.odom = Pose2D(
            o.x + ds_m * math.cos(mid), o.y + ds_m * math.sin(mid), wrap_angle(o.yaw + dyaw_rad)
        )
        robot.odom_v_mps, robot.odom_w_radps = ds_m / dt, dyaw_rad / dt

    @staticmethod
    def _blocked(robot: _Robot, yaw_rad: float) -> bool:
        """Return True when driving along ``yaw_rad`` at the ramped speed pushes into a touching body."""
        if robot.ramp_v_mps == 0.0 or not robot.touch_normals:
            return False
        sign = 1.0 if robot.ramp_v_mps > 0 else -1.0
        hx, hy = sign * math.cos(yaw_rad), sign * math.sin(yaw_rad)
        return any(hx * nx + hy * ny < -BLOCK_COS for nx, ny in robot.touch_normals)

    def _update_contact(self, robot: _Robot) -> None:
        """Count a collision when the robot goes from no contact to contact with anything but the floor."""
        points = [
            pt
            for pt in p.getContactPoints(bodyA=robot.body, physicsClientId=self._client)
            if pt[2] != self._floor
        ]
        # Normals on the other body point towards the robot, i.e. away from what it touches.
        robot.touch_normals = [(pt[7][0], pt[7][1]) for pt in points if pt[8] <= CONTACT_ENTER_M]
        gap_m = min((pt[8] for pt in points), default=math.inf)
        if not robot.in_contact and gap_m <= CONTACT_ENTER_M:
            robot.in_contact = True
            robot.collisions += 1
        elif robot.in_contact and gap_m > CONTACT_LEAVE_M:
            robot.in_contact = False

    # ---- sensing -----------------------------------------------------------------------------------

    def truth(self, name: str) -> RobotTruth:
        """Return robot ``name``'s true world-frame state."""
        r = self._robot(name)
        return RobotTruth(r.pose, r.v_mps, r.w_radps, r.a_mps2, r.collisions)

    def odometry(self, name: str) -> Odometry:
        """Return robot ``name``'s drifting wheel odometry in its start frame."""
        r = self._robot(name)
        return Odometry(self.time_s, r.odom, r.odom_v_mps, r.odom_w_radps)

    def slam_pose(self, name: str) -> SlamPose:
        """Return the true pose in the start frame plus small Gaussian noise."""
        r, s = self._robot(name), self.settings
        rel = r.start_inv.compose(r.pose)
        nx, ny, nyaw = (float(n) for n in r.slam_rng.standard_normal(3))
        noisy = Pose2D(
            rel.x + s.slam_noise_xy_m * nx,
            rel.y + s.slam_noise_xy_m * ny,
            wrap_angle(rel.yaw + s.slam_noise_yaw_rad * nyaw),
        )
        return SlamPose(self.time_s, noisy)

    def depth_frame(self, name: str) -> DepthFrame:
        """Cast robot ``name``'s depth sensor now; other robots are visible."""
        r, spec = self._robot(name), self.settings.sensor
        c, s = math.cos(r.pose.yaw), math.sin(r.pose.yaw)
        origin = np.array(
            [r.pose.x + c * spec.mount_forward_m, r.pose.y + s * spec.mount_forward_m, spec.mount_height_m]
        )
        d = self._dirs
        dirs = np.column_stack([c * d[:, 0] - s * d[:, 1], s * d[:, 0] + c * d[:, 1], d[:, 2]])
        origins = np.broadcast_to(origin, dirs.shape)
        if self._open3d is not None:
            others = tuple(self._cylinder(o) for n, o in self._robots.items() if n != name)
            t = self._open3d.cast(origins, dirs, others)
        else:
            t = self._bullet_rays.cast(origins, dirs)
        ranges = self._sensor_model(t, r.depth_rng)
        return DepthFrame(self.time_s, ranges.reshape(spec.height_px, spec.width_px))

    def _cylinder(self, robot: _Robot) -> RobotCylinder:
        """Return the robot's body as a RobotCylinder at its true pose."""
        s = self.settings
        return RobotCylinder(
            robot.pose.x, robot.pose.y, s.robot_radius_m, BODY_LIFT_M, BODY_LIFT_M + s.robot_height_m
        )

    def _sensor_model(self, t_m: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Turn true hit distances into readings: max range for no return, 0 below min range, noise."""
        spec = self.settings.sensor
        hit = t_m < spec.max_range_m
        ranges = np.where(hit, t_m, spec.max_range_m)
        if self.settings.sensor_noise:
            sigma_m = spec.noise_a_m + spec.noise_b_per_m * (ranges - spec.min_range_m) ** 2
            noisy = ranges + sigma_m * rng.standard_normal(len(ranges))
            # A noisy return stays a return: inside [min, max) so the robot's hit/miss logic holds.
            noisy = np.clip(
                noisy, spec.min_range_m, np.nextafter(np.float32(spec.max_range_m), np.float32(0))
            )
            ranges = np.where(hit, noisy, ranges)
        ranges = np.where(t_m < spec.min_range_m, 0.0, ranges)
        return ranges.astype(np.float32)

    def close(self) -> None:
        """Disconnect the physics client; idempotent."""
        if self._client is not None:
            p.disconnect(physicsClientId=self._client)
            self._client = None

    def __del__(self) -> None:
        with contextlib.suppress(Exception):  # interpreter shutdown may have torn pybullet down already
            self.close()


def obstacle_gap_m(ob, x: float, y: float, z_lo_m: float, z_hi_m: float) -> float:
    """Return the planar distance from (x, y) to the obstacle's footprint within [z_lo, z_hi]; inf if none."""
    if isinstance(ob, Box):
        if ob.center[2] + ob.size[2] / 2 < z_lo_m or ob.center[2] - ob.size[2] / 2 > z_hi_m:
            return math.inf
        local = Pose2D(ob.center[0], ob.center[1], math.radians(ob.yaw_deg)).inverse().transform_point(x, y)
        qx = max(abs(local[0]) - ob.size[0] / 2, 0.0)
        qy = max(abs(local[1]) - ob.size[1] / 2, 0.0)
        return math.hypot(qx, qy)
    if isinstance(ob, Cylinder):
        if ob.center[2] + ob.height / 2 < z_lo_m or ob.center[2] - ob.height / 2 > z_hi_m:
            return math.inf
        return max(math.hypot(x - ob.center[0], y - ob.center[1]) - ob.radius, 0.0)
    if isinstance(ob, Sphere):
        dz = max(z_lo_m - ob.center[2], ob.center[2] - z_hi_m, 0.0)
        if dz >= ob.radius:
            return math.inf
        return max(math.hypot(x - ob.center[0], y - ob.center[1]) - math.sqrt(ob.radius**2 - dz**2), 0.0)
    raise TypeError(f"unknown obstacle type {type(ob).__name__}")

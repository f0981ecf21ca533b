"""The PyBullet backend of the swarm world (the paper's physics-engine experiment, docs/design.md §1-2).

:class:`PyBulletSwarmWorld` is a :class:`SwarmWorld` whose robots are moved by PyBullet:
dynamic spheres without gravity or damping, driven each physics substep by a velocity
controller toward their target; tasks are kinematic cubes that follow the world's own
precomputed path. Choices, binding, payment and rewards are the numpy world's, unchanged:
only step (3), :meth:`SwarmWorld._advance_robots`, is overridden.

With ``accel_limit=None`` and ``collisions=False`` the robots move exactly as in the numpy
world (straight toward the target's new position at their speed, stopping on it), up to
floating-point error; ``accel_limit`` (m/s^2) and ``collisions`` add the physics.

``pybullet`` is an optional dependency (the ``sim`` extra); it is imported on construction.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from sb3_swarm.envs.config import SwarmConfig
from sb3_swarm.envs.render import FREE_COLOR, task_colors
from sb3_swarm.envs.world import SwarmWorld

#: Collision groups (bit masks) of the bodies.
ROBOT_GROUP = 1
_BORDER_COLOR = (0.55, 0.55, 0.55, 1.0)
_FULL_TASK_COLOR = (160 / 255, 160 / 255, 160 / 255, 1.0)
_QUAT = (0.0, 0.0, 0.0, 1.0)
_VEL_TOLERANCE = 1e-9  # m/s: smaller controller changes keep the velocity already set


def _import_pybullet():
    try:
        import pybullet
    except ImportError as error:  # pragma: no cover - depends on the install
        raise ImportError("the pybullet backend needs pybullet: pip install 'sb3-swarm[sim]'") from error
    return pybullet


def disc_mesh(radius: float, segments: int = 48) -> tuple[list[list[float]], list[int], list[list[float]]]:
    """A flat triangle-fan disc in the z = 0 plane: ``(vertices, indices, normals)``.

    TinyRenderer draws cylinders as coarse polygons and alpha < 1 as opaque; a fan with
    many segments and a pre-blended colour gives a round, "transparent-looking" circle.
    """
    angles = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    vertices = [[0.0, 0.0, 0.0]] + [[radius * math.cos(a), radius * math.sin(a), 0.0] for a in angles]
    indices: list[int] = []
    for k in range(segments):
        indices += [0, 1 + k, 1 + (k + 1) % segments]
    normals = [[0.0, 0.0, 1.0]] * len(vertices)
    return vertices, indices, normals


def _rgba(color: np.ndarray) -> list[float]:
    return [float(c) / 255.0 for c in color[:3]] + [1.0]


class PyBulletSwarmWorld(SwarmWorld):
    """A :class:`SwarmWorld` whose robot motion PyBullet integrates.

    Parameters
    ----------
    config
        The world's :class:`SwarmConfig`.
    accel_limit
        Largest change of a robot's velocity, in m/s^2 (``None``: unlimited, the robot
        reaches its speed at once, as in the numpy world). Robots brake in time
        (speed <= sqrt(2 a d)) so that they stop on their target.
    collisions
        Whether robots collide with each other (tasks and binding discs never collide).
    physics_hz
        Physics rate; a decision step of ``tau`` seconds runs ``round(tau * physics_hz)``
        substeps of ``tau / substeps`` seconds each (exactly ``1 / physics_hz`` when
        ``tau * physics_hz`` is an integer, e.g. 60 substeps at 20 Hz and tau = 3 s).
    gui
        Open PyBullet's GUI (``p.GUI``) instead of the headless ``p.DIRECT`` client.
    robot_radius
        Collision radius of a robot, m.
    robot_visual_radius, task_visual_size
        Drawn sizes in m (a 3 m robot would be about one pixel in a 480 px picture of
        the 1000 m field).
    image_size
        Side of :meth:`render_rgb` pictures, px.

    Notes
    -----
    One physics client per world; every call passes ``physicsClientId``. Bodies are made
    at the first :meth:`reset` and reused by later ones. Free robots aim at their target's
    position at the end of the decision step (docs/design.md §2 step 3), while the task cubes move
    along their path, interpolated linearly over the substeps. Bound robots are moved
    kinematically with their task. ``robot_path`` sums the distances the robots moved in
    PyBullet while free; after the substeps the free robots' positions are read back
    from PyBullet into ``robot_pos``.
    """

    def __init__(self, config: SwarmConfig, accel_limit: float | None = None, collisions: bool = False,
                 physics_hz: float = 20, gui: bool = False, robot_radius: float = 0.5,
                 robot_visual_radius: float = 9.0, task_visual_size: float = 16.0,
                 image_size: int = 480) -> None:
        if accel_limit is not None and not (isinstance(accel_limit, (int, float, np.floating))
                                            and math.isfinite(accel_limit) and accel_limit > 0):
            raise ValueError(f"accel_limit={accel_limit!r}: must be None or a positive number (m/s^2)")
        if not (isinstance(physics_hz, (int, float, np.integer, np.floating))
                and math.isfinite(physics_hz) and physics_hz > 0):
            raise ValueError(f"physics_hz={physics_hz!r}: must be a positive number")
        if not isinstance(collisions, (bool, np.bool_)):
            raise ValueError(f"collisions={collisions!r}: must be True or False")
        for name, value in (("robot_radius", robot_radius), ("robot_visual_radius", robot_visual_radius),
                            ("task_visual_size", task_visual_size)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name}={value!r}: must be a positive number (m)")
        if not isinstance(image_size, (int, np.integer)) or image_size < 16:
            raise ValueError(f"image_size={image_size!r}: must be an integer >= 16")
        super().__init__(config)
        self._p = _import_pybullet()
        self.accel_limit = None if accel_limit is None else float(accel_limit)
        self.collisions = bool(collisions)
        self.physics_hz = float(physics_hz)
        self.substeps = max(1, int(round(config.tau * self.physics_hz)))
        self.dt = config.tau / self.substeps
        self.gui = bool(gui)
        self.robot_radius = float(robot_radius)
        self.robot_visual_radius = float(robot_visual_radius)
        self.task_visual_size = float(task_visual_size)
        self.image_size = int(image_size)
        self._z_robot = self.robot_visual_radius
        # task cubes float just above the robot spheres so that a crowd never hides them
        self._z_task = 2.0 * self.robot_visual_radius + 1.0 + self.task_visual_size / 2
        self._client: int | None = None
        self._robot_ids: list[int] = []
        self._task_ids: list[int] = []
        self._disc_ids: list[int] = []
        self._cmd_vel = np.zeros((self.n_robots, 2))
        self._kinematic = np.zeros(self.n_robots, dtype=bool)  # bound robots: mass 0
        self._robot_color_key = np.full(self.n_robots, -2, dtype=np.int64)
        self._task_full_shown = np.zeros(self.n_tasks, dtype=bool)
        self._camera: tuple[list[float], list[float]] | None = None
        self._colors = task_colors(self.n_tasks)
        self._connect()

    # ------------------------------------------------------------------ client and bodies
    def _connect(self) -> None:
        p = self._p
        self._client = p.connect(p.GUI if self.gui else p.DIRECT)
        if self._client < 0:
            raise RuntimeError("could not connect to PyBullet")
        cid = self._client
        p.setGravity(0, 0, 0, physicsClientId=cid)
        p.setTimeStep(self.dt, physicsClientId=cid)
        p.setPhysicsEngineParameter(fixedTimeStep=self.dt, numSubSteps=0,
                                    deterministicOverlappingPairs=1, physicsClientId=cid)
        if self.gui:
            size = self.config.field_size
            p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=cid)
            p.resetDebugVisualizerCamera(cameraDistance=1.3 * size, cameraYaw=0, cameraPitch=-89.9,
                                         cameraTargetPosition=[size / 2, size / 2, 0],
                                         physicsClientId=cid)

    @property
    def physics_client(self) -> int | None:
        """The PyBullet client id of this world (``None`` once closed)."""
        return self._client

    def _require_client(self) -> int:
        if self._client is None:
            raise RuntimeError("this PyBulletSwarmWorld is closed")
        return self._client

    def _build(self) -> None:
        """Create every body once: floor, task cubes, binding discs, robot spheres."""
        p, cid, cfg = self._p, self._require_client(), self.config
        size = cfg.field_size
        # the field's border (a full floor would cost TinyRenderer ~30 ms a frame; the
        # background is white)
        width = 0.004 * size
        for center, half_extents in (
                ([size / 2, -width / 2], [size / 2 + width, width / 2]),
                ([size / 2, size + width / 2], [size / 2 + width, width / 2]),
                ([-width / 2, size / 2], [width / 2, size / 2 + width]),
                ([size + width / 2, size / 2], [width / 2, size / 2 + width])):
            edge = p.createVisualShape(p.GEOM_BOX, halfExtents=[*half_extents, 0.5],
                                       rgbaColor=list(_BORDER_COLOR), physicsClientId=cid)
            p.createMultiBody(0, -1, edge, basePosition=[*center, -0.5], physicsClientId=cid)
        half = self.task_visual_size / 2
        vertices, indices, normals = disc_mesh(cfg.d_bind)
        for j in range(self.n_tasks):
            color = self._colors[j].astype(np.int64)
            halo = (color + 3 * 255) // 4  # pre-blended: TinyRenderer ignores alpha
            disc = p.createVisualShape(p.GEOM_MESH, vertices=vertices, indices=indices, normals=normals,
                                       rgbaColor=_rgba(halo), physicsClientId=cid)
            self._disc_ids.append(p.createMultiBody(0, -1, disc, basePosition=[0, 0, 0.05],
                                                    physicsClientId=cid))
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[half] * 3, physicsClientId=cid)
            vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[half] * 3, rgbaColor=_rgba(color),
                                      physicsClientId=cid)
            body = p.createMultiBody(0, col, vis, basePosition=[0, 0, self._z_task], physicsClientId=cid)
            p.setCollisionFilterGroupMask(body, -1, 0, 0, physicsClientId=cid)
            self._task_ids.append(body)
        col = p.createCollisionShape(p.GEOM_SPHERE, radius=self.robot_radius, physicsClientId=cid)
        vis = p.createVisualShape(p.GEOM_SPHERE, radius=self.robot_visual_radius,
                                  rgbaColor=_rgba(FREE_COLOR), physicsClientId=cid)
        group = ROBOT_GROUP if self.collisions else 0
        for _ in range(self.n_robots):
            body = p.createMultiBody(1.0, col, vis, basePosition=[0, 0, self._z_robot], physicsClientId=cid)
            p.changeDynamics(body, -1, linearDamping=0.0, angularDamping=0.0, lateralFriction=0.0,
                             spinningFriction=0.0, rollingFriction=0.0, restitution=0.0,
                             activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=cid)
            p.setCollisionFilterGroupMask(body, -1, group, group, physicsClientId=cid)
            self._robot_ids.append(body)
        self._robot_color_key[:] = -1  # every sphere starts in FREE_COLOR
        self._task_full_shown = np.zeros(self.n_tasks, dtype=bool)
        self._kinematic = np.zeros(self.n_robots, dtype=bool)
        self._camera = None

    def _place_tasks(self, task_pos: np.ndarray) -> None:
        p, cid = self._p, self._client
        z = self._z_task
        for j, (x, y) in enumerate(task_pos.tolist()):
            p.resetBasePositionAndOrientation(self._task_ids[j], [x, y, z], _QUAT, physicsClientId=cid)
            p.resetBasePositionAndOrientation(self._disc_ids[j], [x, y, 0.05], _QUAT, physicsClientId=cid)

    def _place_robots(self, indices: np.ndarray, pos: np.ndarray) -> None:
        p, cid, z, ids = self._p, self._client, self._z_robot, self._robot_ids
        for i, (x, y) in zip(indices.tolist(), pos.tolist()):
            p.resetBasePositionAndOrientation(ids[i], [x, y, z], _QUAT, physicsClientId=cid)

    def _set_velocities(self, indices: np.ndarray, vel: np.ndarray) -> None:
        p, cid, ids = self._p, self._client, self._robot_ids
        for i, (vx, vy) in zip(indices.tolist(), vel.tolist()):
            p.resetBaseVelocity(ids[i], [vx, vy, 0.0], [0.0, 0.0, 0.0], physicsClientId=cid)

    def _set_kinematic(self, indices: np.ndarray, kinematic: bool) -> None:
        p, cid, ids = self._p, self._client, self._robot_ids
        for i in indices.tolist():
            p.changeDynamics(ids[i], -1, mass=0.0 if kinematic else 1.0, physicsClientId=cid)
        self._kinematic[indices] = kinematic

    def _read_positions(self, indices: np.ndarray) -> np.ndarray:
        p, cid, ids = self._p, self._client, self._robot_ids
        get = p.getBasePositionAndOrientation
        if indices.size == 0:
            return np.empty((0, 2))
        return np.array([get(ids[i], physicsClientId=cid)[0] for i in indices.tolist()])[:, :2]

    def _read_velocities(self, indices: np.ndarray) -> np.ndarray:
        p, cid, ids = self._p, self._client, self._robot_ids
        get = p.getBaseVelocity
        if indices.size == 0:
            return np.empty((0, 2))
        return np.array([get(ids[i], physicsClientId=cid)[0] for i in indices.tolist()])[:, :2]

    # ------------------------------------------------------------------ scenario
    def reset(self, seed: int | None = None) -> None:
        """Draw the scenario of ``seed`` (exactly the numpy world's) and place the bodies."""
        super().reset(seed)
        if self._client is None:  # closed: a reset reconnects
            self._connect()
        if not self._robot_ids:
            self._build()
        everyone = np.arange(self.n_robots)
        if self._kinematic.any():
            self._set_kinematic(np.flatnonzero(self._kinematic), False)
        self._place_robots(everyone, self.robot_pos)
        self._cmd_vel = np.zeros((self.n_robots, 2))
        self._set_velocities(everyone, self._cmd_vel)
        self._place_tasks(self.task_pos)

    # ------------------------------------------------------------------ dynamics
    def _advance_robots(self, target: np.ndarray, free: np.ndarray, old_task_pos: np.ndarray,
                        task_pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Step (3) in PyBullet: ``substeps`` physics steps of the velocity controller."""
        self._require_client()
        p, cid = self._p, self._client
        n, dt, steps = self.n_robots, self.dt, self.substeps
        start = self.robot_pos.copy()
        free_idx = np.flatnonzero(free)
        bound_idx = np.flatnonzero(~free)
        # bound robots stand still in PyBullet and are moved kinematically (mass 0: pushing
        # robots cannot move them)
        stale = bound_idx[np.any(self._cmd_vel[bound_idx] != 0.0, axis=1)]
        if stale.size:
            self._cmd_vel[stale] = 0.0
            self._set_velocities(stale, self._cmd_vel[stale])
        if self.collisions:
            newly = bound_idx[~self._kinematic[bound_idx]]
            if newly.size:
                self._set_kinematic(newly, True)
        goal = task_pos[target[free_idx]]
        speed = self.robot_speed[free_idx]
        pos = start[free_idx].copy()
        vel = self._cmd_vel[free_idx].copy()
        moved = np.zeros(free_idx.size)
        task_step = task_pos - old_task_pos
        bound_shift = task_step[target[bound_idx]]
        accel = self.accel_limit
        for s in range(1, steps + 1):
            frac = s / steps
            self._place_tasks(old_task_pos + frac * task_step if s < steps else task_pos)
            if bound_idx.size and (self.collisions or s == steps):
                shift = bound_shift * frac if s < steps else bound_shift
                self._place_robots(bound_idx, start[bound_idx] + shift)
            if free_idx.size:
                delta = goal - pos
                dist = np.sqrt(np.einsum("nk,nk->n", delta, delta))
                unit = delta / np.maximum(dist, 1e-12)[:, None]
                want = np.minimum(speed, dist / dt)  # no overshoot: stop on the target
                if accel is None:
                    new_vel = unit * want[:, None]
                else:
                    want = np.minimum(want, np.sqrt(2.0 * accel * dist))  # brake in time
                    change = unit * want[:, None] - vel
                    norm = np.sqrt(np.einsum("nk,nk->n", change, change))
                    change *= np.minimum(1.0, accel * dt / np.maximum(norm, 1e-12))[:, None]
                    new_vel = vel + change
                    new_norm = np.sqrt(np.einsum("nk,nk->n", new_vel, new_vel))
                    cap = np.minimum(speed, dist / dt)
                    new_vel *= np.minimum(1.0, cap / np.maximum(new_norm, 1e-12))[:, None]
                if self.collisions:
                    changed = np.arange(free_idx.size)  # contacts alter velocities: set all
                else:  # without contacts PyBullet keeps a velocity: set only real changes
                    keep = np.all(np.abs(new_vel - vel) <= _VEL_TOLERANCE, axis=1)
                    new_vel[keep] = vel[keep]
                    changed = np.flatnonzero(~keep)
                if changed.size:
                    self._set_velocities(free_idx[changed], new_vel[changed])
                vel = new_vel
            p.stepSimulation(physicsClientId=cid)
            if free_idx.size:
                new_pos = self._read_positions(free_idx)
                step_vec = new_pos - pos
                moved += np.sqrt(np.einsum("nk,nk->n", step_vec, step_vec))
                pos = new_pos
                if self.collisions:
                    vel = self._read_velocities(free_idx)
        robot_pos = start.copy()
        robot_pos[bound_idx] = start[bound_idx] + bound_shift
        robot_pos[free_idx] = pos
        self._cmd_vel[free_idx] = vel
        displacement = robot_pos - start
        self.robot_pos = robot_pos
        self.robot_vel = displacement / self.config.tau
        move = np.zeros(n)
        move[free_idx] = moved
        moving = move > 0
        self.robot_heading = np.where(moving, np.arctan2(displacement[:, 1], displacement[:, 0]),
                                      self.robot_heading)
        remaining = np.sqrt(np.einsum("nk,nk->n", task_pos[target] - robot_pos,
                                      task_pos[target] - robot_pos))
        return move, remaining

    # ------------------------------------------------------------------ rendering
    def _sync_colors(self) -> None:
        """Recolour only the robots whose target or bound state changed (the slow call)."""
        p, cid = self._p, self._client
        key = np.where(self.robot_target >= 0, 2 * self.robot_target + self.robot_bound, -1)
        changed = np.flatnonzero(key != self._robot_color_key)
        if changed.size:
            colors = self._colors.astype(np.int64)
            for i in changed.tolist():
                k = int(key[i])
                if k < 0:
                    rgb = FREE_COLOR.astype(np.int64)
                else:
                    rgb = colors[k // 2]
                    if k % 2:  # bound: a darker shade of its task's colour
                        rgb = rgb * 3 // 5
                p.changeVisualShape(self._robot_ids[i], -1, rgbaColor=_rgba(rgb), physicsClientId=cid)
            self._robot_color_key[changed] = key[changed]
        full = self.task_bound >= self.capacity
        for j in np.flatnonzero(full != self._task_full_shown).tolist():
            rgba = list(_FULL_TASK_COLOR) if full[j] else _rgba(self._colors[j])
            p.changeVisualShape(self._task_ids[j], -1, rgbaColor=rgba, physicsClientId=cid)
        self._task_full_shown = full

    def robot_colors(self) -> np.ndarray:
        """(N, 3) uint8 colour each robot sphere is drawn with now (after a render)."""
        colors = self._colors.astype(np.int64)
        key = self._robot_color_key
        rgb = np.where((key >= 0)[:, None], colors[np.maximum(key, 0) // 2], FREE_COLOR.astype(np.int64))
        rgb = np.where(((key >= 0) & (key % 2 == 1))[:, None], rgb * 3 // 5, rgb)
        return rgb.astype(np.uint8)

    def _camera_matrices(self) -> tuple[list[float], list[float]]:
        if self._camera is None:
            p, size = self._p, self.config.field_size
            height = 3.0 * size  # far away and narrow: nearly orthographic
            # the field plus a task's binding disc and marker at its edge: nothing is clipped
            half = 0.5 * size + self.config.d_bind + self.task_visual_size
            fov = 2.0 * math.degrees(math.atan(half / height))
            view = p.computeViewMatrix([size / 2, size / 2, height], [size / 2, size / 2, 0.0], [0, 1, 0],
                                       physicsClientId=self._client)
            top = self._z_task + self.task_visual_size
            proj = p.computeProjectionMatrixFOV(fov, 1.0, height - top - 10.0, height + 2.0,
                                                physicsClientId=self._client)
            self._camera = (view, proj)
        return self._camera

    def world_to_pixel(self, points: np.ndarray, z: float | None = None) -> np.ndarray:
        """(K, 2) int (column, row) pixels of :meth:`render_rgb` where field points (K, 2) m
        appear, at height ``z`` (default: the robots' centres)."""
        view, proj = self._camera_matrices()
        points = np.atleast_2d(np.asarray(points, dtype=float))
        height = self._z_robot if z is None else float(z)
        homog = np.column_stack([points, np.full(len(points), height), np.ones(len(points))])
        clip = homog @ np.asarray(view).reshape(4, 4) @ np.asarray(proj).reshape(4, 4)  # column-major
        ndc = clip[:, :2] / clip[:, 3:4]
        size = self.image_size
        cols = (ndc[:, 0] + 1.0) * 0.5 * size
        rows = (1.0 - ndc[:, 1]) * 0.5 * size
        return np.column_stack([cols, rows]).astype(np.int64)

    def render_rgb(self) -> np.ndarray:
        """(image_size, image_size, 3) uint8 top-down picture from PyBullet's TinyRenderer.

        Tasks are cubes (grey once full) over their binding disc, robots are spheres in
        the colour of their target (grey before the first choice, darker once bound).
        """
        self._require_reset()
        p, cid = self._p, self._require_client()
        self._sync_colors()
        view, proj = self._camera_matrices()
        size = self.image_size
        _, _, rgba, _, _ = p.getCameraImage(size, size, view, proj, renderer=p.ER_TINY_RENDERER,
                                            shadow=0, lightDirection=[0.3, 0.3, 1.0],
                                            lightAmbientCoeff=0.6, lightDiffuseCoeff=0.45,
                                            lightSpecularCoeff=0.0, physicsClientId=cid)
        return np.asarray(rgba, dtype=np.uint8).reshape(size, size, 4)[:, :, :3].copy()

    # ------------------------------------------------------------------ lifetime
    def close(self) -> None:
        """Disconnect the physics client (a later :meth:`reset` connects a new one)."""
        client, self._client = getattr(self, "_client", None), None
        if client is not None:
            try:
                if self._p.isConnected(physicsClientId=client):
                    self._p.disconnect(physicsClientId=client)
            except Exception:  # pragma: no cover - interpreter shutdown
                pass
        self._robot_ids, self._task_ids, self._disc_ids = [], [], []

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # pragma: no cover - interpreter shutdown
            pass

    def __enter__(self) -> PyBulletSwarmWorld:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def __getstate__(self) -> dict:
        raise TypeError("a PyBulletSwarmWorld holds a physics client and cannot be pickled; "
                        "build a new one from its config")

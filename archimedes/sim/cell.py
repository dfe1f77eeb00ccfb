"""The simulated workcell: pybullet, headless, with gravity and real contacts.

What is physical and what is modelled:

* **Physical.** Every part is a dynamic rigid body with its mass (from the modeler) and
  its material's friction, colliding through exact convex pieces (:mod:`.shapes`). A
  gripped part is carried by a force-limited constraint to the tool, so it is pushed
  back by what it meets; a guarded move stops when the contact force on the carried
  part passes the program's threshold. Released parts settle under gravity; whether
  they stay is decided by the physics, as is every stop along a fit's axis.
* **Modelled.** Bullet cannot resolve the designed fits (0.01 mm radial clearance is
  below its contact resolution), so a fit is a joint, not a contact: when a peg meets
  its hole within the capture radius (the entry chamfer and the RCC's lateral float,
  ``compliance.capture_mm``), the pair stops colliding and a prismatic joint along the
  fit's axis takes over, which lets the peg slide but not tilt or shift. That lateral
  correction is the only kinematic part of an insertion and is logged (its size, every
  time). A peg that arrives farther off is stopped by the hole's rim and jams.
* **Kinematic.** The robot follows its joint trajectory exactly (it is position
  controlled); the flipper turns a partial assembly over as a rigid motion.

Units inside pybullet are centimetres and grams, for its solver's sake; everything
outside this module is mm, as everywhere else.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..compiler.robots import tool_matrix
from ..modeler.press import press_of
from ..modeler.seat import seat
from ..optional import pybullet, quiet_stdout
from ..resources import data_dir
from ..transforms import apply
from ..viz.colors import part_color
from ..model.grasping import top_point
from .shapes import MAX_PIECES, FitHole, convex_pieces

S = 0.1                    # cm per mm
G = 9810.0 * S             # gravity, cm/s^2
NEWTON = 1e5               # g cm / s^2 per newton
DT = 1.0 / 400.0           # physics step, s
SOLVER_ITERATIONS = 60     # 30 let 00768's socket creep in the tray, out of the gripper's reach
MAX_JOINT_STEP_DEG = 5.0   # a six-axis joint turning more than this in one step: a singularity
FIT_FRICTION = 0.3         # friction coefficient along a fit whose axis lies within 60 deg of level
INERTIA_FLOOR = 2.0        # g mm^2, see Cell._inertia_floor
ENGAGE_ABOVE_MM = 0.5      # a peg this close above its hole's mouth engages (a decomposed hull
                           # may stand proud of the mesh by a tenth of a mm and touch first)
PASSING = 0.05             # of the smaller piece: less in common is a seat touching, not a pass
STILL_MM_S, STILL_DEG_S = 1.0, 0.5   # a part slower than both is at rest (Cell._rest_still)
GRIP_FORCE_N = 40.0        # what the tool's hold can exert before the part lags behind


def _boxes_meet(box_a: np.ndarray, box_b: np.ndarray, shift: np.ndarray) -> bool:
    """Whether box ``b`` (``[lo, hi]``) moved by ``shift`` overlaps box ``a``."""
    return bool(np.all(box_a[0] <= box_b[1] + shift) and np.all(box_b[0] + shift <= box_a[1]))


def _quat(r: np.ndarray) -> list[float]:
    """(x, y, z, w) of a rotation matrix."""
    m = r
    w = math.sqrt(max(0.0, 1 + m[0, 0] + m[1, 1] + m[2, 2])) / 2
    x = math.sqrt(max(0.0, 1 + m[0, 0] - m[1, 1] - m[2, 2])) / 2
    y = math.sqrt(max(0.0, 1 - m[0, 0] + m[1, 1] - m[2, 2])) / 2
    z = math.sqrt(max(0.0, 1 - m[0, 0] - m[1, 1] + m[2, 2])) / 2
    x = math.copysign(x, m[2, 1] - m[1, 2])
    y = math.copysign(y, m[0, 2] - m[2, 0])
    z = math.copysign(z, m[1, 0] - m[0, 1])
    return [x, y, z, w]


def _matrix(q) -> np.ndarray:
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def rz(deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


@dataclass
class Fit:
    """A designed fit between a peg and a hole part (design frame)."""

    peg: str
    hole: str
    point: np.ndarray
    axis: np.ndarray
    clearance: float
    hole_radius: float | None          # None: a fit of any profile (from the modeler's fit query)
    peg_span: tuple[float, float]      # each part's extent along the axis, design frame
    hole_span: tuple[float, float]
    press_n: float | None = None       # a press fit: the force to push it fully in (modeler.press)

    def overlap(self, shift: float) -> float:
        """How far the two parts' extents along the axis overlap with the peg ``shift``
        mm along it from its design place."""
        return (min(self.peg_span[1] + shift, self.hole_span[1])
                - max(self.peg_span[0] + shift, self.hole_span[0]))


@dataclass
class SimPart:
    name: str
    body: int
    com: np.ndarray                  # centre of mass, design frame, mm
    mass_g: float
    pieces: str                      # how its collision shape was made
    tray: np.ndarray                 # 4x4 cell pose of the design frame, in the tray
    spin_axis: np.ndarray | None = None   # design axis of revolution, if it is a round part
    hulls: tuple = ()                # its convex pieces (body frame, mm): link -1, 0, 1, ...


class Cell:
    """The workcell scene and the robot's primitive actions."""

    def __init__(self, comp, work_dir: Path):
        p = self.p = pybullet()
        with quiet_stdout():
            self.cid = p.connect(p.DIRECT)
            # the pictures are drawn in a world of their own: any call on the physics
            # world (even moving a body that collides with nothing) changes what its
            # solver does next, and a simulation must not depend on being watched
            self.dc = p.connect(p.DIRECT)
        self.twins: dict[int, int] = {}          # physics body -> its drawing
        self.comp = comp
        self.asm = comp.asm
        self.cell = comp.cell
        self.robot = comp.robot
        self.work_dir = Path(work_dir)
        self.time = 0.0
        self._grip_points: dict[str, np.ndarray] = {}
        self.tool: str | None = None
        self.held: tuple[str, int, np.ndarray] | None = None     # part, constraint, tcp_from_body
        self.engaged: dict[tuple[str, str], int] = {}
        self.stiction: dict[tuple[str, str], int] = {}     # fit -> its static friction's joint (level fits)
        self._fit_of: dict[tuple[str, str], object] = {}
        self.pressing = 0.0               # N of press-fit friction on the carried part now
        self.welded: dict[str, int] = {}
        self.lateral_corrections: list[dict] = []
        self.tcp_pose = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)      # x, y, z, yaw, tilt, azimuth (robots.py)
        self.table_z = 0.0                # the table's top: a tool centre swung below it has hit it
        self.up_now = comp.plan.steps[0].orientation.up if comp.plan.steps else (0.0, 0.0, 1.0)
        self.joints = tuple(self.robot.home)
        self.observers = []
        self._frames: dict[str, tuple] = {}     # each part's body matrix and design frame, until the world changes
        p.resetSimulation(physicsClientId=self.cid)
        p.setGravity(0, 0, -G, physicsClientId=self.cid)
        # pyramid friction, not cones: the cones' rows took a fifth of the time
        p.setPhysicsEngineParameter(fixedTimeStep=DT, numSolverIterations=SOLVER_ITERATIONS, enableConeFriction=0,
                                    physicsClientId=self.cid)
        self._build_static()
        self._build_parts()
        self._build_robot()
        self.set_tcp(self.robot.forward(self.robot.home, 0.0))

    # --- scene --------------------------------------------------------------------
    def _call(self, fn, *args, **kw):
        if fn is not self.p.getBasePositionAndOrientation:
            self._frames.clear()         # any other call may move a body (a step, a reset, a joint)
        return fn(*args, physicsClientId=self.cid, **kw)

    def _draw(self, fn, *args, **kw):
        return fn(*args, physicsClientId=self.dc, **kw)

    def _drawing(self, visual: int, body: int | None = None, pos=(0, 0, 0), orn=(0, 0, 0, 1)) -> int:
        """A body in the drawing world; with ``body``, the physics body it shows."""
        drawn = self._draw(self.p.createMultiBody, 0, -1, visual, basePosition=list(pos), baseOrientation=list(orn))
        if body is not None:
            self.twins[body] = drawn
        return drawn

    def _static_solid(self, vertices, faces, color, exact_holes: bool = False) -> list[int]:
        """A fixed solid (fixture, kit) from a closed mesh, cell frame: convex pieces with
        every hole kept (Bullet collides those far faster than a triangle soup), opened
        out to rectangles unless ``exact_holes`` (a cradle: its walls locate the part;
        see :func:`~.shapes.convex_pieces`), on as many fixed bodies as their number
        needs. The bodies, the first drawn."""
        import trimesh

        from ..model.csg import arrays_to_manifold

        p = self.p
        v, f = np.asarray(vertices, float), np.asarray(faces, np.int64)
        centre = trimesh.Trimesh(v, f, process=False).bounds.mean(axis=0)
        pieces = convex_pieces(v, f, centre, arrays_to_manifold(v, f), self.work_dir, others=None,
                               exact_holes=exact_holes)
        bodies = []
        for k in range(0, len(pieces.hulls), MAX_PIECES):
            part = replace(pieces, hulls=pieces.hulls[k:k + MAX_PIECES])
            bodies.append(self._rigid_body(part, 0.0, (centre * S).tolist(), [0, 0, 0, 1]))
            self._call(p.changeDynamics, bodies[-1], -1, lateralFriction=0.5)
        self._drawing(self._visual(v - centre, f, color), bodies[0], (centre * S).tolist())
        return bodies

    def _visual(self, vertices, faces, color):
        from ..viz.render import mesh_visual

        return mesh_visual(self.dc, np.asarray(vertices, float) * S, faces, color, specular=0.2)

    def _box(self, lo, hi, color, collide=True, lift=0.0):
        """A fixed box; ``lift`` raises only its drawing (mm), against z-fighting."""
        p = self.p
        lo, hi = np.asarray(lo, float) * S, np.asarray(hi, float) * S
        half = ((hi - lo) / 2).tolist()
        centre = ((lo + hi) / 2).tolist()
        vis = self._draw(p.createVisualShape, p.GEOM_BOX, halfExtents=half, rgbaColor=[*color, 1],
                         visualFramePosition=[0, 0, lift * S])
        self._drawing(vis, pos=centre)
        if not collide:
            return None
        body = self._call(p.createMultiBody, 0, self._call(p.createCollisionShape, p.GEOM_BOX, halfExtents=half),
                          -1, basePosition=centre)
        self._call(p.changeDynamics, body, -1, lateralFriction=0.5)
        return body

    def _build_static(self):
        import manifold3d as mf

        from ..model.csg import manifold_to_arrays

        comp = self.comp
        self._box((-200, -600, -40), (900, 700, 0), (0.55, 0.50, 0.45))
        tray = self.cell.data["tray"]
        c = np.array(tray["corner"], float)
        self._box((c[0], c[1], -0.5), (c[0] + tray["size"][0], c[1] + tray["size"][1], 0.0),
                                   (0.32, 0.40, 0.50), lift=0.3)
        # kit holes: a collar round each part the grasp planner put in a hole, 0.2 mm
        # clear of its silhouette and a quarter of its height tall (2 to 15 mm): it keeps
        # a tall, narrow part standing, where it is meant to be; a part on no foot of
        # its own (a plug on one thin leg under an offset body) rests on a seat too
        collars, seats = [], []
        for name, g in comp.grasps.items():
            if not g.kit_hole:
                continue
            solid = _at(self.asm.parts[name], self._tray_pose(name))
            sil = solid.project()
            ring = sil.offset(2.2, mf.JoinType.Round) - sil.offset(0.2, mf.JoinType.Round)
            lo, hi = solid.bounding_box()[2], solid.bounding_box()[5]
            height = min(max(0.25 * (hi - lo), 2.0), 15.0)
            collars.append(mf.Manifold.extrude(ring, height))
            seats.append(seat(solid, 0.0, height))
        for kit in (collars, [s for s in seats if not s.is_empty()]):
            if kit:                  # the seats apart: the collars stay a stack of prisms
                v, f = manifold_to_arrays(mf.Manifold.batch_boolean(kit, mf.OpType.Add))
                self._static_solid(v, f, (0.20, 0.26, 0.33))
        self._pedestal()
        self.fixtures = {}
        for fx in comp.plan.fixtures:
            if fx.vertices is None:
                raise SimError(f"the plan's fixture {fx.name} has no solid (its STL file was not read)")
            frame = comp.frame(fx.up)
            self.fixtures[fx.name] = self._static_solid(apply(frame, fx.vertices), fx.faces, (0.35, 0.55, 0.40),
                                                        exact_holes=fx.kind == "cradle")
        self._fixture_at = {b: self._call(self.p.getBasePositionAndOrientation, b)
                      for bodies in self.fixtures.values() for b in bodies}
        self._set_fixtures(self.up_now)
        # the tool rack: a rail with a post under each tool
        rack = np.array(self.cell.data["tool_changer"]["rack"], float)
        spacing = self.cell.data["tool_changer"]["spacing"]
        n = len(self.cell.tools)
        self._box(rack + [-30, -25, -rack[2]], rack + [(n - 1) * spacing + 30, 25, 0], (0.3, 0.3, 0.32), collide=False)

    def _pedestal(self):
        """A station above the table (a six-axis arm's, raised so that its wrist clears
        the table in a side insertion) stands on a riser: the assembly's footprint (in
        every orientation it takes) and 10 mm round it."""
        station = self.comp.station
        if station[2] <= 0.0:
            return
        ups = dict.fromkeys(s.orientation.up for s in self.comp.plan.steps) or {self.up_now: None}
        boxes = [apply(self.comp.frame(up), np.concatenate([self.asm.parts[p].design_vertices for p in self.asm.names]))
                 for up in ups]
        lo = np.min([b.min(axis=0) for b in boxes], axis=0)
        hi = np.max([b.max(axis=0) for b in boxes], axis=0)
        self._box((lo[0] - 10.0, lo[1] - 10.0, 0.0), (hi[0] + 10.0, hi[1] + 10.0, station[2]), (0.42, 0.40, 0.38))

    def _tray_pose(self, name) -> np.ndarray:
        """4x4 cell pose of the part's design frame in its tray slot (before any jitter)."""
        return self.comp.tray_frame(name)

    def _fits(self) -> list[Fit]:
        """The designed fits: for each fitted step of the plan, the sliding fits (any
        profile) of its moving parts in its base; then the round fits among the other
        pairs' contacts (a pair placed, not inserted, may still pass a pin through)."""
        fits, paired = [], set()
        for s in self.comp.plan.steps:
            if s.engagement_mm is None or not s.direction:
                continue
            way_out = tuple(0.0 - float(x) for x in s.direction)
            for p in s.moving:
                for q in s.base:
                    if frozenset((p, q)) in paired:
                        continue
                    c = self.comp.modeler.fit(p, q, way_out)
                    if c is not None:
                        fit = self._fit(*((p, q) if c.role == "peg" else (q, p)), c, None)
                        fits.append(replace(fit, press_n=press_of(self.asm, p, c)))
                        paired.add(frozenset((p, q)))
        names = self.asm.names
        for i, a in enumerate(names):
            for b in names[i + 1:]:
                if frozenset((a, b)) in paired:
                    continue
                for c in self.comp.modeler.contacts(a, b):
                    if c.kind == "cylindrical":
                        peg, hole = (a, b) if c.role == "peg" else (b, a)
                        radius = float(c.radius) + (float(c.clearance) if c.role == "peg" else 0.0)
                        fits.append(self._fit(peg, hole, c, radius))
        return fits

    def _fit(self, peg: str, hole: str, c, radius: float | None) -> Fit:
        axis = np.array(c.axis)
        span = {n: (float(h.min()), float(h.max()))
                for n in (peg, hole) for h in [self.asm.parts[n].design_vertices @ axis]}
        return Fit(peg, hole, np.array(c.point), axis, float(c.clearance or 0.0), radius,
                   span[peg], span[hole])

    def _build_parts(self):
        p = self.p
        comp = self.comp
        self.fits = self._fits()
        materials = comp.params.get("materials", {})
        self.parts: dict[str, SimPart] = {}
        self.design_com = {}
        for name in self.asm.names:
            part = self.asm.parts[name]
            props = comp.modeler.properties(name)
            com = np.array(props.center_of_mass, float)
            holes = tuple(FitHole(tuple(f.point), tuple(f.axis), f.hole_radius,
                                  None if f.hole_radius is not None else self.asm.parts[f.peg].solid)
                          for f in self.fits if f.hole == name)
            lo, hi = part.bounds
            others = tuple(q.solid for q in self.asm.parts.values()
                           if q.name != name and np.all(q.bounds[0] <= hi) and np.all(q.bounds[1] >= lo))
            pieces = convex_pieces(part.design_vertices, part.faces, com, part.solid, self.work_dir, holes, others)
            tray = self._tray_pose(name)
            pos, orn = self._body_pose(self._jitter(name, tray), com)
            body = self._rigid_body(pieces, props.mass, pos, orn)
            self._drawing(self._visual(part.design_vertices - com, part.faces, part_color(part)), body, pos, orn)
            mu = float(materials.get(part.material, {}).get("friction", 0.5))
            self._call(p.changeDynamics, body, -1, lateralFriction=mu, spinningFriction=0.001,
                       rollingFriction=0.0001, linearDamping=0.05, angularDamping=0.05, frictionAnchor=1,
                       activationState=p.ACTIVATION_STATE_ENABLE_SLEEPING)
            self._inertia_floor(body)
            self.parts[name] = SimPart(name, body, com, props.mass, pieces.method, tray,
                                       revolution_axis(part.design_vertices, com), pieces.hulls)
        # parts touching in the tray at the start are a layout error, not physics
        self.settle(0.3)

    def _rigid_body(self, pieces, mass_g: float, pos, orn) -> int:
        """One rigid body with a link per convex piece (fixed joints), so that a fit can
        stop the collision of just the pieces that pass through each other (a shank and
        its bore) and keep the rest (the shoulder the part rests on)."""
        from scipy.spatial import ConvexHull

        p = self.p
        if not pieces.hulls:
            raise SimError("a body has no convex piece with volume (the mesh is flat or degenerate)")
        if len(pieces.hulls) > MAX_PIECES:
            raise SimError(f"a body needs {len(pieces.hulls)} convex pieces, more than the {MAX_PIECES} "
                           "that a pybullet body can have (it drops the rest without a word)")
        shapes = [self._call(p.createCollisionShape, p.GEOM_MESH, vertices=(h * S).tolist()) for h in pieces.hulls]
        vol = np.array([ConvexHull(h).volume for h in pieces.hulls])
        mass = mass_g * vol / vol.sum()           # mass 0: a fixed body
        n = len(shapes) - 1
        return self._call(p.createMultiBody, float(mass[0]), shapes[0], -1, basePosition=pos, baseOrientation=orn,
                          linkMasses=mass[1:].tolist(), linkCollisionShapeIndices=shapes[1:],
                          linkVisualShapeIndices=[-1] * n, linkPositions=[[0, 0, 0]] * n,
                          linkOrientations=[[0, 0, 0, 1]] * n, linkInertialFramePositions=[[0, 0, 0]] * n,
                          linkInertialFrameOrientations=[[0, 0, 0, 1]] * n, linkParentIndices=[0] * n,
                          linkJointTypes=[p.JOINT_FIXED] * n, linkJointAxis=[[0, 0, 1]] * n)

    def _inertia_floor(self, body: int):
        """No link's moments of inertia below ``INERTIA_FLOOR``: a 1.5 mm pin has
        0.1 g mm^2, which lets the solver's residuals spin or tip it. A floor slows
        how fast a tiny part turns, never where it comes to rest."""
        p = self.p
        for link in range(-1, self._call(p.getNumJoints, body)):
            info = self._call(p.getDynamicsInfo, body, link)
            if info[0] > 0:
                inertia = [max(float(x), INERTIA_FLOOR * S * S) for x in info[2]]
                self._call(p.changeDynamics, body, link, localInertiaDiagonal=inertia)

    def _jitter(self, name, tray) -> np.ndarray:
        """Parts that vision locates lie loose in the tray (unless a kit hole holds them):
        a deterministic offset of up to 0.8 mm and 2 degrees, which the vision correction
        must take out."""
        if name not in self.comp.fits or self.comp.grasps[name].kit_hole:
            return tray                   # a kit hole holds a part where it is meant to be
        rng = np.random.default_rng(zlib.crc32(name.encode()))
        dx, dy = rng.uniform(-0.8, 0.8, 2)
        dth = rng.uniform(-2.0, 2.0)
        m = tray.copy()
        centre = m[:3, 3] + m[:3, :3] @ self.asm.parts[name].design_vertices.mean(axis=0)
        r = rz(dth)
        m[:3, :3] = r @ m[:3, :3]
        m[:3, 3] = r @ (m[:3, 3] - centre) + centre + [dx, dy, 0]
        return m

    @staticmethod
    def _body_pose(frame: np.ndarray, com: np.ndarray):
        pos = (apply(frame, com[None])[0] * S).tolist()
        return pos, _quat(frame[:3, :3])

    def _build_robot(self):
        p = self.p
        urdf = data_dir("knowledge_base") / self.robot.urdf
        base = np.array(self.robot.base, float) * S
        # the robot and its tools are drawn, not collided: they live in the drawing world
        self.robot_body = self._draw(p.loadURDF, str(urdf), basePosition=base.tolist(), useFixedBase=True,
                                     globalScaling=100.0, flags=p.URDF_IGNORE_COLLISION_SHAPES)
        self.tool_bodies, self.fingers, self.tool_flange = {}, [], {}
        for name in self.cell.tools:
            self.tool_bodies[name] = self._drawing(self._tool_visual(name))
            self._place_tool(name, self._rack_of(name), np.eye(3))
        if "gripper" in self.cell.tools:
            finger = self._draw(p.createVisualShape, p.GEOM_BOX, halfExtents=[1.2 * S, 4 * S, 12 * S],
                                rgbaColor=[0.80, 0.60, 0.22, 1])
            self.fingers = [self._drawing(finger) for _ in range(2)]

    def _tool_visual(self, name):
        """A tool drawn from cylinders, in the flange frame (z up the tool); the
        gripper's fingers are bodies of their own, drawn at the jaw opening."""
        p = self.p
        tcp = self.comp.tcp[name]
        kind = self.cell.tools[name].get("kind", "")
        grey, dark = [0.2, 0.22, 0.25, 1], [0.15, 0.15, 0.15, 1]
        body = 0.55 * tcp if kind != "two_finger" else tcp - 24.0
        parts = [(14.0, body, -body / 2, grey)]                       # radius, length, centre, colour
        if kind == "vacuum":
            parts += [(1.6, tcp - body - 3, -(body + tcp - 3) / 2, [0.6, 0.6, 0.62, 1]), (4.0, 3.0, -tcp + 1.5, dark)]
        elif kind != "two_finger":
            parts += [(5.0, tcp - body - 8, -(body + tcp - 8) / 2, [0.55, 0.2, 0.2, 1]), (2.0, 8.0, -tcp + 4, dark)]
        return self._draw(p.createVisualShapeArray, shapeTypes=[p.GEOM_CYLINDER] * len(parts),
                          radii=[r * S for r, *_ in parts], lengths=[ln * S for _, ln, *_ in parts],
                          visualFramePositions=[[0, 0, c * S] for _, _, c, _ in parts],
                          rgbaColors=[col for *_, col in parts])

    def _place_tool(self, name, flange_xyz, rot: np.ndarray):
        """Draw tool ``name`` with its flange at ``flange_xyz``, its frame ``rot`` (z up the tool)."""
        pos = (np.asarray(flange_xyz, float) * S).tolist()
        self._draw(self.p.resetBasePositionAndOrientation, self.tool_bodies[name], pos, _quat(rot))
        self.tool_flange[name] = (np.asarray(flange_xyz, float), rot)

    def _draw_fingers(self):
        """The gripper's jaws: closed on the part it holds, else open."""
        if not self.fingers:
            return
        flange, r = self.tool_flange["gripper"]
        g = self.comp.grasps.get(self.held[0]) if self.held and self.tool == "gripper" else None
        half = (g.width / 2 if g else 6.0) + 1.2
        tip = flange - r @ [0, 0, self.comp.tcp["gripper"] - 11.0]    # jaws reach 1 mm below the grip
        for side, body in zip((-1, 1), self.fingers):
            pos = (tip + r @ [side * half, 0, 0]) * S
            self._draw(self.p.resetBasePositionAndOrientation, body, pos.tolist(), _quat(r))

    # --- the robot ----------------------------------------------------------------
    def tcp_length(self) -> float:
        return self.comp.tcp[self.tool] if self.tool else 0.0

    def ik(self, pose, continuous: bool = False):
        """Joint values for a tool pose, in the arm configuration closest to now (along a
        straight move, ``continuous``: the nearest, whatever its conditioning)."""
        return self.robot.solve(pose, self.tcp_length(), self.joints, continuous)

    def set_tcp(self, pose, joints=None):
        """Put the tool centre at ``pose`` (x, y, z, yaw[, tilt, azimuth])."""
        pose = tuple(float(c) for c in (tuple(pose) + (0.0, 0.0))[:6])
        self.joints = tuple(joints) if joints is not None else self.ik(pose, continuous=True)
        self.tcp_pose = pose
        if self.held:
            name, cons, tcp_from_body = self.held
            m = self._tcp_matrix() @ tcp_from_body
            pos = (m[:3, 3] * S).tolist()
            self._call(self.p.changeConstraint, cons, jointChildPivot=pos, jointChildFrameOrientation=_quat(m[:3, :3]),
                       maxForce=GRIP_FORCE_N * NEWTON, erp=0.9)

    def _tcp_matrix(self) -> np.ndarray:
        return tool_matrix(self.tcp_pose)

    def pose_drawing(self):
        """Bring the drawing world up to date: every body where the physics has it, the
        robot at its joints, the tool on the flange."""
        p = self.p
        for body, drawn in self.twins.items():
            pos, orn = self._call(p.getBasePositionAndOrientation, body)
            self._draw(p.resetBasePositionAndOrientation, drawn, pos, orn)
        for k, v in enumerate(self.robot.drawn(self.joints, S)):
            self._draw(p.resetJointState, self.robot_body, k, v)
        if self.tool:
            m = self._tcp_matrix()
            self._place_tool(self.tool, m[:3, 3] + self.tcp_length() * m[:3, 2], m[:3, :3])
        self._draw_fingers()

    def step(self, n: int = 1):
        for _ in range(n):
            self._press()
            self._axial_friction()
            self._call(self.p.stepSimulation)
            self.time += DT
            self._check_engagement()
            for obs in self.observers:
                obs(self)

    def settle(self, seconds: float):
        self.step(max(1, int(round(seconds / DT))))

    def move(self, target, speed_mm_s: float, straight: bool = True, guard_n: float | None = None, joints=None):
        """Move the tool centre to ``target`` (a tool pose): straight in Cartesian space
        (MOVES) or interpolated in joints (MOVE; a six-axis arm's transfers are straight,
        as its programs make them). With ``guard_n``, stop as soon as the contact force on
        the carried part passes it. Returns the force that stopped the move, or None when
        it arrived. A straight move that needs a joint to jump (a singularity on the way)
        raises ``ValueError``. A joint move may be given the ``joints`` it ends in (the
        program's, which must put the tool at ``target``)."""
        straight = straight or self.robot.straight_transfers
        start = np.array(self.tcp_pose, float)
        goal = np.array((tuple(target) + (0.0, 0.0))[:6], float)
        if start[4] == 0.0:
            start[5] = goal[5]           # a tool straight down leans off towards where it goes
        elif goal[4] == 0.0:
            goal[5] = start[5]
        # the azimuth (and a six-axis arm's yaw, which its forward kinematics gives in
        # (-180, 180]) turns the short way round: -180 and 180 are one direction
        turns = (3, 5) if self.robot.kind == "six_axis" else (5,)
        for k in turns:
            goal[k] = start[k] + (goal[k] - start[k] + 180.0) % 360.0 - 180.0
        j0 = np.array(self.joints, float)
        if joints is not None:
            j1 = np.array(joints, float)
            there = np.array(self.robot.forward(j1, self.tcp_length())[:3])
            if float(np.linalg.norm(there - goal[:3])) > 0.05:
                raise ValueError(f"the joints the program gives put the tool at ({there[0]:.1f}, {there[1]:.1f}, "
                                 f"{there[2]:.1f}), not at its location")
        else:
            j1 = np.array(self.ik(goal), float)
        dist = float(np.linalg.norm(goal[:3] - start[:3]))
        turn = max(abs(goal[3] - start[3]), abs(goal[4] - start[4]))
        duration = max(dist / speed_mm_s, turn / 180.0, DT)
        n = max(1, int(math.ceil(duration / DT)))
        for k in range(1, n + 1):
            s = k / n
            if straight:
                pose = start + s * (goal - start)
                before = np.array(self.joints, float)
                self.set_tcp(pose)
                jump = float(np.abs(np.array(self.joints, float) - before).max())
                if self.robot.kind == "six_axis" and jump > MAX_JOINT_STEP_DEG:
                    raise ValueError(f"the straight move to ({goal[0]:.1f}, {goal[1]:.1f}, {goal[2]:.1f}) passes a "
                                     f"singularity: a joint would jump {jump:.0f} deg at ({pose[0]:.1f}, "
                                     f"{pose[1]:.1f}, {pose[2]:.1f})")
            else:
                j = j0 + s * (j1 - j0)
                self.set_tcp(self.robot.forward(j, self.tcp_length()), joints=j)
                if self.tcp_pose[2] < self.table_z:
                    raise ValueError(f"the joint move to ({goal[0]:.1f}, {goal[1]:.1f}, {goal[2]:.1f}) swings the tool "
                                     f"centre {self.table_z - self.tcp_pose[2]:.0f} mm into the table on its way")
            self.step()
            if guard_n is not None:
                f = self.contact_force()
                if f > guard_n:
                    return f
        self._fine()
        return None

    def _fine(self, tol_mm: float = 0.005, limit_s: float = 0.25):
        """Wait at the end of a motion until the carried part has caught up with the
        tool (the 'fine' stop of a robot language), or until it is stopped by contact."""
        if not self.held:
            return
        name, _, tcp_from_body = self.held
        want = (self._tcp_matrix() @ tcp_from_body)[:3, 3]
        for _ in range(int(limit_s / DT)):
            if np.linalg.norm(self.body_pose(name)[0] - want) < tol_mm:
                return
            self.step()

    def contact_force(self) -> float:
        """Total force the wrist senses on the carried part, N: the normal contact force,
        and the friction of a press fit it is pushed into."""
        if not self.held:
            return 0.0
        body = self.parts[self.held[0]].body
        pts = self._call(self.p.getContactPoints, bodyA=body)
        return float(sum(c[9] for c in pts)) / NEWTON + self.pressing

    def _press(self):
        """The friction of the engaged press fits of the carried part, pushing it back
        along its way out: the fit's press force times the share of its length engaged so
        far (the walls rub over a growing length). Its mate is not pushed the other way:
        what bears it (the table, a fixture) would push back as much, and forces that
        large on parts of a gram make the solver jitter."""
        self.pressing = 0.0
        if not self.held:
            return
        name = self.held[0]
        for f in self.fits:
            if f.press_n is None or name not in (f.peg, f.hole) or (f.peg, f.hole) not in self.engaged:
                continue
            axis, _, axial, shift, _ = self._fit_offset(f, name)
            full = f.overlap(0.0)
            share = min(1.0, max(0.0, f.overlap(shift) / full)) if full > 0 else 1.0
            push = f.press_n * share
            self.pressing += push
            pos, _ = self.body_pose(name)
            self._call(self.p.applyExternalForce, self.parts[name].body, -1, (push * NEWTON * axis).tolist(),
                       (np.asarray(pos) * S).tolist(), self.p.WORLD_FRAME)

    def _axial_friction(self):
        """Static friction along the engaged fits that lie near level: a fit is a joint
        free along its axis, where the real parts rub with the lighter one's weight on
        the bore (a vertical fit carries no such load, so nothing is added there). While
        neither part is in the tool, a fixed joint between them whose force is capped at
        ``FIT_FRICTION`` times that load holds them, as friction does: a shaft through
        level holes stays where it was put unless something pushes it harder than that."""
        p = self.p
        held = self.held[0] if self.held else None
        for key in list(self.engaged):
            f = self._fit_of.get(key)
            if f is None:
                f = self._fit_of[key] = next((f for f in self.fits if (f.peg, f.hole) == key), None)
            if f is None:
                continue
            axis = self._frames_of(key[1])[1][:3, :3] @ f.axis
            level = math.sqrt(max(0.0, 1.0 - float(axis[2]) ** 2))
            stuck = self.stiction.get(key)
            if level < 0.5 or held in key:
                if stuck is not None:
                    self._call(p.removeConstraint, stuck)
                    del self.stiction[key]
                continue
            if stuck is None:
                a, b = self.parts[key[0]], self.parts[key[1]]
                rel = np.linalg.inv(self._body_matrix(key[1])) @ self._body_matrix(key[0])
                cons = self._call(p.createConstraint, b.body, -1, a.body, -1, p.JOINT_FIXED, [0, 0, 0],
                                  (rel[:3, 3] * S).tolist(), [0, 0, 0], parentFrameOrientation=_quat(rel[:3, :3]))
                load = FIT_FRICTION * min(a.mass_g, b.mass_g) / 1000.0 * (G / S / 1000.0) * level   # N
                self._call(p.changeConstraint, cons, maxForce=load * NEWTON)
                self.stiction[key] = cons

    # --- the tools ----------------------------------------------------------------
    def mount_tool(self, name: str):
        x, y, z, yaw, tilt, _ = self.tcp_pose
        rack = self._rack_of(name)
        if np.linalg.norm(np.array([x, y, z]) - rack) > 1.0 or tilt > 0.1:
            raise SimError(f"the flange is {np.linalg.norm(np.array([x, y, z]) - rack):.1f} mm from the "
                           f"{name}'s rack slot, leant {tilt:.1f} deg, when the changer locks")
        self.tool = name
        self.set_tcp((x, y, z - self.tcp_length(), yaw), joints=self.joints)

    def unmount_tool(self):
        if not self.tool:
            raise SimError("the tool changer opens with no tool on the flange")
        x, y, z, yaw, tilt, _ = self.tcp_pose
        flange = np.array([x, y, z + self.tcp_length()])
        name = self.tool
        if np.linalg.norm(flange - self._rack_of(name)) > 1.0 or tilt > 0.1:
            raise SimError(f"the {name} is released {np.linalg.norm(flange - self._rack_of(name)):.1f} mm from its "
                           f"rack slot, leant {tilt:.1f} deg")
        self._place_tool(name, flange, np.eye(3))
        self.tool = None
        self.set_tcp((*flange, yaw), joints=self.joints)

    def _rack_of(self, name) -> np.ndarray:
        rack = np.array(self.cell.data["tool_changer"]["rack"], float)
        k = list(self.cell.tools).index(name)
        return rack + [k * self.cell.data["tool_changer"]["spacing"], 0, 60.0]

    def grip(self, expect: str | None = None) -> str:
        """Close the gripper or switch the vacuum on: take the part at the tool centre."""
        if self.tool not in ("gripper", "vacuum"):
            raise SimError(f"no gripping tool mounted (the {self.tool or 'flange'} cannot grip)")
        tcp = np.array(self.tcp_pose[:3])
        best = None
        for name in self.parts:
            x, y, top = apply(self.design_frame_of(name), self._grip_point(name)[None])[0]
            g = self.comp.grasps.get(name)
            depth = g.grip_depth if g else 0.0
            d = math.hypot(x - tcp[0], y - tcp[1]) + abs(top - depth - tcp[2])
            if best is None or d < best[0]:
                best = (d, name)
        if best is None or best[0] > 1.0:
            raise SimError(f"the {self.tool} closes on nothing at ({tcp[0]:.1f}, {tcp[1]:.1f}, {tcp[2]:.1f})")
        _, name = best
        m = self._body_matrix(name)
        if expect and name != expect:
            raise SimError(f"the {self.tool} took {name}, not {expect}")
        tcp_from_body = np.linalg.inv(self._tcp_matrix()) @ m
        p = self.p
        body = self.parts[name].body
        self._rest_still(n for n in self.parts if n != name)
        self._call(p.changeDynamics, body, -1, activationState=p.ACTIVATION_STATE_WAKE_UP)
        cons = self._call(p.createConstraint, body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0],
                          (m[:3, 3] * S).tolist(), childFrameOrientation=_quat(m[:3, :3]))
        self.held = (name, cons, tcp_from_body)
        self.set_tcp(self.tcp_pose, joints=self.joints)
        return name

    def _grip_point(self, name) -> np.ndarray:
        """The point of the part (design frame) the program takes it by: the top point
        of it as it lies in the tray (the compiler's), carried with the part as it moves
        or settles, so that a slight tilt does not move it across the top face."""
        if name not in self._grip_points:
            tray = self.parts[name].tray
            top = top_point(apply(tray, self.asm.parts[name].design_vertices))
            self._grip_points[name] = apply(np.linalg.inv(tray), top[None])[0]
        return self._grip_points[name]

    def _rest_still(self, names):
        """Let the parts among ``names`` that are at rest sleep (Bullet's deactivation),
        as the tool takes the next part: an assembly whose fit joints tie it into one
        island otherwise stays awake through a multi-insert, the robot's trips to the
        tray included, since Bullet waits 2 s of stillness first, and is solved at
        every step for nothing. At rest is under ``STILL_MM_S`` and ``STILL_DEG_S``,
        an eighth of Bullet's own thresholds (8 mm/s and 57 deg/s) or less: a part
        still settling or toppling stays awake. A sleeping part wakes when anything
        awake touches it."""
        p = self.p
        for n in names:
            body = self.parts[n].body
            lin, ang = self._call(p.getBaseVelocity, body)
            if math.hypot(*lin) / S < STILL_MM_S and math.degrees(math.hypot(*ang)) < STILL_DEG_S:
                self._call(p.changeDynamics, body, -1, activationState=p.ACTIVATION_STATE_SLEEP)

    def release(self) -> str:
        if not self.held:
            raise SimError(f"the {self.tool} opens holding nothing")
        name, cons, _ = self.held
        self._call(self.p.removeConstraint, cons)
        self.held = None
        return name

    def body_pose(self, name):
        """(position mm, quaternion) of the part's body (its centre of mass)."""
        pos, orn = self._call(self.p.getBasePositionAndOrientation, self.parts[name].body)
        return np.array(pos) / S, orn

    def _body_matrix(self, name) -> np.ndarray:
        """4x4 of the part's body frame (centre of mass, design axes), mm: a new array,
        asked of the physics once until it changes (the fits and the friction ask for
        every part's at every step)."""
        return self._frames_of(name)[0].copy()

    def design_frame_of(self, name) -> np.ndarray:
        """4x4 cell pose of the part's design frame, as the physics has it now (a new array)."""
        return self._frames_of(name)[1].copy()

    def _frames_of(self, name) -> tuple[np.ndarray, np.ndarray]:
        """The part's body matrix and design frame, kept until the world changes."""
        got = self._frames.get(name)
        if got is None:
            pos, orn = self.body_pose(name)
            m = np.eye(4)
            m[:3, :3] = _matrix(orn)
            m[:3, 3] = pos
            design = m.copy()
            design[:3, 3] -= m[:3, :3] @ self.parts[name].com
            m.flags.writeable = design.flags.writeable = False      # shared: read them, copy to change
            got = self._frames[name] = (m, design)
        return got

    # --- fits -----------------------------------------------------------------------
    def _check_engagement(self):
        """Engage the fits of the carried part whose peg has reached its hole."""
        if not self.held:
            return
        name = self.held[0]
        compliance = self.cell.data.get("compliance", {})
        capture = float(compliance.get("capture_mm", 0.25))
        max_tilt = float(compliance.get("angular_deg", 1.5))
        for f in self.fits:
            if name not in (f.peg, f.hole) or (f.peg, f.hole) in self.engaged:
                continue
            other = f.hole if name == f.peg else f.peg
            if not self._at_station(other):
                continue
            axis_o, rel, axial, shift, mm_ = self._fit_offset(f, name)
            lateral = float(np.linalg.norm(rel - axial * axis_o))
            # overlap along the axis of the two parts' extents at their current offset
            if f.overlap(shift) < -ENGAGE_ABOVE_MM:
                continue
            tilt = math.degrees(math.acos(min(1.0, abs(float((mm_[:3, :3] @ f.axis) @ axis_o)))))
            if lateral > capture + f.clearance or tilt > max_tilt:
                continue                  # it will meet the rim: the contacts decide
            self._engage(f, name, other, rel - axial * axis_o, tilt, axial, capture)

    def _fit_offset(self, f: Fit, name: str):
        """Where fit ``f``'s axis is now on its part ``name`` (the carried one) against
        its other part: ``(axis, rel, axial, shift, frame)``, the axis in the cell on
        the other part, the fit point's offset on ``name`` from the other's, its
        component along the axis, the peg's shift along it from its design place, and
        ``name``'s design frame (the one kept until the world changes: read only)."""
        other = f.hole if name == f.peg else f.peg
        mo, mm_ = self._frames_of(other)[1], self._frames_of(name)[1]
        axis = mo[:3, :3] @ f.axis
        rel = apply(mm_, f.point[None])[0] - apply(mo, f.point[None])[0]
        axial = float(rel @ axis)
        return axis, rel, axial, (axial if name == f.peg else -axial), mm_

    def _at_station(self, name) -> bool:
        if self.held and self.held[0] == name:
            return False
        m = self._frames_of(name)[1]
        return bool(np.linalg.norm(m[:3, 3] - self.parts[name].tray[:3, 3]) > 5.0)

    def _engage(self, f: Fit, moving: str, other: str, offset: np.ndarray, tilt: float, axial: float,
                capture: float):
        """Make the fit a joint. The compliance takes up the carried part's ``offset``
        from the axis and its tilt (within the RCC's range, ``capture`` mm across), and
        the tool's hold moves with it, so nothing is dragged. ``axial`` is how far (mm,
        along the fit's axis) the carried part is from its seat: the travel left."""
        from ..transforms import rotation_between

        p = self.p
        a, b = self.parts[other], self.parts[moving]
        lateral = float(np.linalg.norm(offset))
        mo, mm_ = self.design_frame_of(other), self.design_frame_of(moving)
        pivot = apply(mm_, f.point[None])[0]
        turn = np.eye(4)
        turn[:3, :3] = rotation_between(mm_[:3, :3] @ f.axis, mo[:3, :3] @ f.axis)
        turn[:3, 3] = pivot - turn[:3, :3] @ pivot - offset          # about the fit point, then across
        if self.held and self.held[0] == moving:
            # the RCC's angular float: from here the fit sets the part's orientation and
            # the tool only pushes it (a point joint), so it cannot twist the assembly
            name, cons, tcp_from_body = self.held
            tcp = self._tcp_matrix()
            hold = np.linalg.inv(tcp) @ turn @ tcp @ tcp_from_body
            self._call(p.removeConstraint, cons)
            target = ((tcp @ hold)[:3, 3] * S).tolist()
            cons = self._call(p.createConstraint, b.body, -1, -1, -1, p.JOINT_POINT2POINT, [0, 0, 0], [0, 0, 0], target)
            self.held = (name, cons, hold)
            self.set_tcp(self.tcp_pose, joints=self.joints)
        way_out = f.axis if axial >= 0 else -f.axis           # the carried part's, design frame
        level = abs(float((mo[:3, :3] @ f.axis)[2])) < 0.5
        # a level fit: the joint alone relates the two (their convex pieces, pressed
        # together sideways by the tool, would rub with a friction no real bore has);
        # a vertical one keeps the contacts of the pieces that do not pass, its shoulders
        pairs = ([(i, j) for i in range(len(a.hulls)) for j in range(len(b.hulls))] if level else
                 self._passing_pieces(other, moving, way_out, abs(axial), capture + f.clearance))
        for i, j in pairs:
            self._call(p.setCollisionFilterPair, a.body, b.body, i - 1, j - 1, 0)
        # the two bodies as they are once the offset is taken up, free along the axis:
        # a joint made from their present relation (not the design's) agrees with the
        # other joints already holding them, so redundant joints do not fight
        snapped = turn @ self._body_matrix(moving)
        rel = np.linalg.inv(self._body_matrix(other)) @ snapped
        cons = self._call(p.createConstraint, a.body, -1, b.body, -1, p.JOINT_PRISMATIC, f.axis.tolist(),
                          (rel[:3, 3] * S).tolist(), [0, 0, 0], parentFrameOrientation=_quat(rel[:3, :3]))
        self._call(p.changeConstraint, cons, maxForce=1000 * NEWTON, erp=0.2)
        self.engaged[(f.peg, f.hole)] = cons
        self.lateral_corrections.append({"peg": f.peg, "hole": f.hole, "lateral_mm": round(lateral, 4),
                                         "tilt_deg": round(tilt, 3), "t": round(self.time, 3)})

    def _passing_pieces(self, a: str, b: str, way_out: np.ndarray, travel: float,
                        reach: float = 0.0) -> list[tuple[int, int]]:
        """The pairs of convex pieces of ``a`` and of ``b`` (the carried part, ``travel``
        mm out of its seat along ``way_out``) that the fit's travel takes through each
        other: the peg's shank in the hole's (filled) bore. A pair passes when it has
        more than a sliver in common in the design (``PASSING`` of the smaller piece;
        mating faces, and V-HACD hulls, overlap a little there, and a seat must keep
        colliding) or one of them holds more of the other real part than the two real
        parts have in common, or anything in common with ``b`` anywhere up the travel, ``b``
        widened across the axis by ``reach`` (the compliance's capture and the fit's
        clearance: how far off its axis the fit takes the part in): the modeler
        proved the real shapes slide apart along the fit, so what the pieces meet there
        is their approximation, or the rim the compliance guides the part past."""
        import manifold3d as mf

        pa, pb = self.parts[a], self.parts[b]
        pieces_a = [(ha + pa.com) for ha in pa.hulls]
        pieces_b = [(hb + pb.com) for hb in pb.hulls]
        hulls_a = [mf.Manifold.hull_points(h.tolist()) for h in pieces_a]
        hulls_b = [mf.Manifold.hull_points(h.tolist()) for h in pieces_b]
        # up the travel: each of b's pieces swept from just off the seat (the seat itself
        # is left to the design test: its pieces separate at once) to the travel's end,
        # which is convex (a piece's hull at both ends), so no level is missed
        way = np.asarray(way_out, float)
        start = min(0.5, travel / 8)
        across = np.linalg.svd(way[None])[2][1:] * reach          # two directions normal to it
        spread = np.concatenate([across, -across, np.zeros((1, 3))])
        swept = [np.concatenate([h[:, None] + start * way + spread, h[:, None] + travel * way + spread]).reshape(-1, 3)
                 for h in pieces_b]
        hulls_swept = [mf.Manifold.hull_points(h.tolist()) for h in swept]
        box_a = np.array([[h.min(axis=0), h.max(axis=0)] for h in pieces_a])
        box_b = np.array([[h.min(axis=0), h.max(axis=0)] for h in pieces_b])
        box_s = np.array([[h.min(axis=0), h.max(axis=0)] for h in swept])
        # a piece with more of the other real part in it than the two real parts have in
        # common (their tessellation's overlap) stands where the other part is: its error
        solid_a, solid_b = self.asm.parts[a].solid, self.asm.parts[b].solid
        limit = 2 * (solid_a ^ solid_b).volume() + 0.01
        astray_a = [(h ^ solid_b).volume() > limit for h in hulls_a]
        astray_b = [(h ^ solid_a).volume() > limit for h in hulls_b]
        out = []
        for i, sa in enumerate(hulls_a):
            for j, sb in enumerate(hulls_b):
                common = (sa ^ sb).volume() if _boxes_meet(box_a[i], box_b[j], np.zeros(3)) else 0.0
                if common > 1e-6 and (common > PASSING * min(sa.volume(), sb.volume()) or astray_a[i] or astray_b[j]):
                    out.append((i, j))
                elif travel > 0 and _boxes_meet(box_a[i], box_s[j], np.zeros(3)) and (sa ^ hulls_swept[j]).volume() > 1e-6:
                    out.append((i, j))
        return out

    # --- welding --------------------------------------------------------------------
    def fire_weld(self) -> dict:
        """Fire the laser at the tool centre: the beam must land on the seam of a weld
        of the assembly; the welded parts are then joined rigidly."""
        if self.tool != "welder":
            raise SimError(f"the weld signal fires with the {self.tool or 'bare flange'} mounted")
        x, y, z = self.tcp_pose[:3]
        tcp = np.array([x, y, z])
        best = None
        frame = self.comp.frame(self.up_now, self.comp.station)
        for w in self.asm.welds:
            for k, pt in enumerate(w.points):
                d = float(np.linalg.norm(apply(frame, np.array([pt]))[0] - tcp))
                if best is None or d < best[0]:
                    best = (d, w, k)
        if best is None or best[0] > 1.0:
            raise SimError(f"the laser fires at ({x:.1f}, {y:.1f}, {z:.1f}), on no weld seam")
        _, w, k = best
        p = self.p
        src = ((tcp + [0, 0, 40.0]) * S).tolist()
        dst = ((tcp - [0, 0, 0.5]) * S).tolist()
        hit = self._call(p.rayTest, src, dst)[0]
        who = next((n for n, sp in self.parts.items() if sp.body == hit[0]), None)
        if who not in w.parts:
            raise SimError(f"weld {w.name} spot {k + 1}: the beam is stopped by "
                           f"{who or 'the cell'} before it reaches the seam")
        if w.name not in self.welded:
            a, b = (self.parts[n] for n in w.parts[:2])
            # fix the pair as they are now
            rel = np.linalg.inv(self._body_matrix(w.parts[0])) @ self._body_matrix(w.parts[1])
            cons = self._call(p.createConstraint, a.body, -1, b.body, -1, p.JOINT_FIXED, [0, 0, 0],
                              (rel[:3, 3] * S).tolist(), [0, 0, 0], parentFrameOrientation=_quat(rel[:3, :3]))
            self._call(p.changeConstraint, cons, maxForce=1000 * NEWTON)
            self.welded[w.name] = cons
        return {"weld": w.name, "spot": k + 1, "hit": who}

    # --- inversion ------------------------------------------------------------------
    def invert(self, up: tuple, parts: list[str]):
        """The flipper turns the partial assembly (``parts``) over onto ``up``: a rigid
        motion from the present frame to the new one."""
        old = self.comp.frame(self.up_now, self.comp.station)
        new = self.comp.frame(tuple(up), self.comp.station)
        move = new @ np.linalg.inv(old)
        for name in parts:
            m = move @ self.design_frame_of(name)
            pos, orn = self._body_pose(m, self.parts[name].com)
            self._call(self.p.resetBasePositionAndOrientation, self.parts[name].body, pos, orn)
            self._call(self.p.resetBaseVelocity, self.parts[name].body, [0, 0, 0], [0, 0, 0])
        self._set_fixtures(tuple(up))
        self.up_now = tuple(up)

    def _set_fixtures(self, up: tuple):
        """The fixtures of the orientation with ``up`` up at the station, the others
        stowed away below the floor (the fixture change that goes with a turn)."""
        for fx, bodies in self.fixtures.items():
            fdata = next(f for f in self.comp.plan.fixtures if f.name == fx)
            for body in bodies:
                pos, orn = self._fixture_at[body] if np.allclose(fdata.up, up) else ([0, 0, -10.0], [0, 0, 0, 1])
                self._call(self.p.resetBasePositionAndOrientation, body, pos, orn)

    def close(self):
        self._call(self.p.disconnect)
        self._draw(self.p.disconnect)


class SimError(Exception):
    """An action the cell cannot carry out: the step fails with this message."""


def revolution_axis(vertices: np.ndarray, com: np.ndarray) -> np.ndarray | None:
    """The design axis (x, y or z through the centre of mass) about which the part is a
    solid of revolution, as far as its tessellation can show: turning it by one
    circular segment maps its vertices onto themselves. Turning such a part about that
    axis is no error of its pose."""
    import manifold3d as mf
    from scipy.spatial import cKDTree

    v = np.asarray(vertices, float) - com
    tree = cKDTree(v)
    for k in range(3):
        axis = np.eye(3)[k]
        if np.abs(v @ axis).max() < 1e-9 and np.ptp(v @ axis) == 0:
            continue
        for n in sorted({mf.CircularQuality().segments_for(1.0), 48, 96}):
            a = 2 * math.pi / n
            i, j = [x for x in range(3) if x != k]
            r = np.eye(3)
            r[i, i], r[i, j], r[j, i], r[j, j] = math.cos(a), -math.sin(a), math.sin(a), math.cos(a)
            d, _ = tree.query(v @ r.T)
            if d.max() < 1e-4:
                return axis
    return None


def _at(part, frame):
    """The part's solid at ``frame`` (cell)."""
    return part.solid.transform([list(map(float, r)) for r in frame[:3, :4]])

"""Obstacle scenes (SPEC sections 2, 6 and 7): state validity, clearance and first collision
on a path, for robots of one or several parts, among primitives and meshes.

``collision`` says how shapes become python-fcl geometry (planar scenes are checked in 3-D),
``closed_form`` computes distances between primitives in NumPy.  Every query first bounds
each robot part and each obstacle by a circle (sphere) in NumPy, so that states far from all
obstacles never reach FCL: planners ask about thousands of states.  A robot of several parts
(a system's ``frames``) is checked part by part, each at the fibre pose composed with its
frame at the state's base; its parts are not checked against each other.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..system import PROBES, SPEED_MARGIN
from .closed_form import corner_distance
from .collision import Part, bounding, frame_poses, hull, import_fcl, solid
from .shapes import SHAPES, Shape, check_shape, rot2, vector

_BROADPHASE_FROM = 5  # obstacles; below this, fcl.collide against the nearby ones
_POINT_ADVANCE = 0.02  # m a point (or smaller) robot moves between samples in first_collision
_CONTACT_TOL = 1e-4  # s, precision of first_collision's contact time
_GRAZE_TOL = 1e-6  # s, shortest interval first_collision bisects between valid states
_SPLIT = 8  # parts an open interval is cut into per level of first_collision's search
_HEIGHT_MARGIN = 1.0  # m the prisms of a planar scene with meshes reach beyond every mesh
POINT = Shape("point")  # the default robot


class Scene:
    """Bounds on the robot's position, the robot's shape(s) and the obstacles, for one system.

    ``bounds_low``/``bounds_high`` are (dim,) arrays; ``robot`` a ``Shape`` or a list of
    them (the first at the fibre's pose, shape i at pose i of ``frames(base)``, a system's
    ``frames``); ``obstacles`` ``Shape``s.  Queries take a batch of fibre elements (any
    batch shape), and for a robot of several parts the base states (batch..., m; without
    them the parts stand at ``rest_base``, as for a sample or a goal whose base is free),
    and return arrays of that batch shape: an unbatched element gives a 0-d array.  Not
    thread-safe: queries move the FCL robot objects.
    """

    def __init__(self, bounds_low, bounds_high, robot: Shape = POINT, obstacles=(),
                 frames=None, rest_base=None):
        self.bounds_low = vector(bounds_low, "Scene.bounds_low")
        self.bounds_high = vector(bounds_high, "Scene.bounds_high")
        self.dim = len(self.bounds_low)
        if self.dim not in SHAPES or len(self.bounds_high) != self.dim:
            raise InputError("Scene.bounds_high", f"bounds must be two lists of the same "
                             f"length, one of {sorted(SHAPES)}, got {self.bounds_low.tolist()} "
                             f"and {self.bounds_high.tolist()}")
        if np.any(self.bounds_low > self.bounds_high):
            raise InputError("Scene.bounds_low", f"exceeds bounds_high: "
                             f"{self.bounds_low.tolist()} > {self.bounds_high.tolist()}")
        self.robot = robot
        self.parts = tuple(robot) if isinstance(robot, (list, tuple)) else (robot,)
        try:
            self.obstacles = list(obstacles)
        except TypeError:
            raise InputError("Scene.obstacles", f"must be a list of Shapes, got "
                             f"{type(obstacles).__name__}") from None
        several = len(self.parts) > 1
        for name, role, shape in [*((f"Scene.robot[{i}]" if several else "Scene.robot",
                                     "robot", s) for i, s in enumerate(self.parts)),
                                  *((f"Scene.obstacles[{i}]", "obstacle", o)
                                    for i, o in enumerate(self.obstacles))]:
            check_shape(shape, name, role, self.dim)
        if not self.parts:
            raise InputError("Scene.robot", "needs at least one shape")
        if several and frames is None:
            raise InputError("Scene.robot", f"{len(self.parts)} shapes need the poses of "
                             "the further parts: a system with frames")
        self.frames = frames if several else None
        self.rest_base = None if rest_base is None else np.asarray(rest_base, dtype=float)
        self._fcl = fcl = import_fcl()
        self.height = self._prism_height()
        is_mesh = np.array([o.is_mesh for o in self.obstacles], dtype=bool)
        self._meshes = np.flatnonzero(is_mesh)
        primitives = [o for o in self.obstacles if not o.is_mesh]
        self._local = np.cumsum(~is_mesh) - 1  # obstacle -> index among the primitives
        self._parts = [Part(shape, i, self.dim, self.height, primitives)
                       for i, shape in enumerate(self.parts)]
        self._objects = [fcl.CollisionObject(solid(o, self.dim, self.height),
                                             self._transform(o)) for o in self.obstacles]
        self._hulls = [fcl.CollisionObject(hull(o, self.dim, self.height),
                                           self._transform(o)) if self.height is not None
                       else obj for o, obj in zip(self.obstacles, self._objects)]
        # bounding circles (spheres) of the mesh obstacles, for the broad phase
        balls = [bounding(o, self.dim) for o in self.obstacles if o.is_mesh]
        self._mesh_centres = np.array([c for c, _ in balls]).reshape(-1, self.dim)
        self._mesh_radii = np.array([r for _, r in balls])
        self._advance = max(_POINT_ADVANCE, min(p.advance for p in self._parts))
        self._collision_request = fcl.CollisionRequest()
        self._distance_request = fcl.DistanceRequest()
        self._manager = None
        if len(self._objects) >= _BROADPHASE_FROM:
            self._manager = fcl.DynamicAABBTreeCollisionManager()
            self._manager.registerObjects(self._objects)
            self._manager.setup()

    @property
    def has_meshes(self) -> bool:
        return any(s.is_mesh for s in (*self.parts, *self.obstacles))

    def _prism_height(self):
        """Height of the prisms of a planar scene with meshes (None without): through every
        height any mesh, robot or obstacle, reaches, and ``_HEIGHT_MARGIN`` beyond."""
        if self.dim == 3 or not self.has_meshes:
            return None
        reach = max(float(np.abs(s.mesh.placed(*s.local_transform(2))[:, 2]).max())
                    for s in (*self.parts, *self.obstacles) if s.is_mesh)
        return 2 * (reach + _HEIGHT_MARGIN)

    def _transform(self, obstacle: Shape):
        rot = np.eye(3)
        if self.dim == 2 and not obstacle.is_mesh:
            rot[:2, :2] = obstacle.rotation(2)
            return self._fcl.Transform(rot, np.append(obstacle.center, 0.0))
        return self._fcl.Transform(obstacle.rotation(3), obstacle.center)

    def with_margin(self, margin: float) -> Scene:
        """This scene with every primitive robot part grown by ``margin`` on every side (a
        point becomes a square or a sphere of half-size ``margin``): paths valid here keep
        ``margin`` from every obstacle.  Mesh parts are not grown."""
        def grown(part: Shape):
            if part.is_mesh:
                return part
            if part.type == "box":
                return Shape("box", size=part.size + 2 * margin, offset=part.offset)
            if self.dim == 3:
                return Shape("sphere", radius=(part.radius or 0.0) + margin,
                             offset=part.offset)
            return Shape("box", size=np.full(2, 2 * margin), offset=part.offset)

        parts = [grown(p) for p in self.parts]
        return Scene(self.bounds_low, self.bounds_high,
                     parts if isinstance(self.robot, (list, tuple)) else parts[0],
                     self.obstacles, self.frames, self.rest_base)

    # --- states --------------------------------------------------------------------------
    def valid(self, fibre, base=None) -> np.ndarray:
        """True where the robot's position is inside the bounds (inclusive) and no part of
        the robot touches an obstacle."""
        pos, placed, shape = self._placements(fibre, base)
        ok = self._inside(pos)
        for part, (rot, trans, centre) in zip(self._parts, placed):
            near = (self._centre_distances(part, centre) - part.radius <= 0) & ok[:, None]
            for i in np.flatnonzero(near.any(axis=1)):
                ok[i] = not self._collides(part, rot[i], trans[i], near[i])
        return ok.reshape(shape)

    def clearance(self, fibre, base=None) -> np.ndarray:
        """Distance from the robot to the nearest obstacle (inf without obstacles), -1 when
        colliding (FCL's convention; its signed distances are wrong for tiny spheres, i.e.
        point robots).  Bounds do not count."""
        pos, placed, shape = self._placements(fibre, base)
        best = np.full(len(pos), np.inf)
        for part, (rot, trans, centre) in zip(self._parts, placed):
            gaps = self._centre_distances(part, centre) - part.radius
            best = np.array([self._nearest(part, rot[i], trans[i], centre[i], gaps[i],
                                           best[i]) for i in range(len(pos))], dtype=float)
        return best.reshape(shape)

    def distances(self, fibre, base=None) -> np.ndarray:
        """Distance from the robot to each obstacle, shape (batch..., obstacles), <= 0 where
        they touch: the distances ``first_collision`` certifies paths with (closed forms in
        NumPy, all states and obstacles at once, between primitives; FCL's with a mesh)."""
        pos, placed, shape = self._placements(fibre, base)
        out = np.full((len(pos), len(self.obstacles)), np.inf)
        n, m = np.indices(out.shape).reshape(2, -1)
        for part, (rot, trans, centre) in zip(self._parts, placed):
            out = np.minimum(out, self._pairs(part, rot, trans, centre, n, m).reshape(out.shape))
        return out.reshape(*shape, len(self.obstacles))

    def margins(self, fibre, base=None) -> np.ndarray:
        """min(clearance, distance to the bounds) of each state, > 0 exactly where it is
        valid: all states at once in NumPy (or the compiled kernel) between primitives,
        where ``valid`` asks FCL state by state near obstacles."""
        pos = np.real(np.asarray(fibre.translation))
        return self._margins(fibre, base, exact=True).reshape(pos.shape[:-1])

    def segment_free(self, a, b) -> bool:
        """True when the straight segment between positions ``a`` and ``b`` lies inside the
        bounds and touches no obstacle: one FCL query of a thin box along it (a planar
        scene's at z = 0), where a row of points would take one query each."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        if not bool(np.all(self._inside(np.stack([a, b])))):
            return False  # the bounds are a box: the segment is inside when its ends are
        if not self.obstacles:
            return True
        fcl = self._fcl
        a3, b3 = (np.append(p, 0.0) if self.dim == 2 else p for p in (a, b))
        length = float(np.linalg.norm(b3 - a3))
        axis = (b3 - a3) / length if length > 0 else np.array([1.0, 0.0, 0.0])
        side = np.cross(axis, [0.0, 0.0, 1.0] if abs(axis[2]) < 0.9 else [1.0, 0.0, 0.0])
        side /= np.linalg.norm(side)
        rotation = np.stack([axis, side, np.cross(axis, side)], axis=1)
        thin = 1e-6
        segment = fcl.CollisionObject(fcl.Box(max(length, thin), thin, thin),
                                      fcl.Transform(rotation, 0.5 * (a3 + b3)))
        if self._manager is not None:
            data = fcl.CollisionData(request=self._collision_request)
            self._manager.collide(segment, data, fcl.defaultCollisionCallback)
            return not data.result.is_collision
        return not any(fcl.collide(segment, obstacle, self._collision_request,
                                   fcl.CollisionResult()) for obstacle in self._objects)

    # --- trajectories --------------------------------------------------------------------
    def first_collision(self, trajectory, resolution=None, free_until=0.0):
        """Earliest time (s) at which the state is invalid, or None if it never is;
        ``free_until`` s from the start are already known valid (a tree's verified path, the
        unchanged start of a correction) and only the pieces after them are checked.

        Sampling alone can step over a grazing contact, so each interval between samples is
        certified instead.  The margin m (clearance, or distance to the bounds, whichever
        is smaller; m <= 0 when invalid) changes no faster than the fastest robot point,
        V = max |linear velocity| + max |angular velocity| * r per piece (r the reach of the
        robot's points from the body origin; no rotation term for a round robot centred on
        it: ``SymmetricSystem.speed_bound``), plus, for a robot of several parts, how fast
        its parts move in the body frame; so an interval of length dt with end margins m0,
        m1 > 0 is clear when m0 + m1 > V dt.  Samples are ``resolution`` s apart (default:
        the robot moves at most its smallest half-size, or 2 cm for a point, per sample).
        Bounding-circle margins certify most intervals, exact distances the rest near
        obstacles; intervals still open are bisected, which also locates the contact time
        (to 1e-4 s), down to 1e-6 s between valid states.  A contact can only be missed if
        it penetrates less than about V 1e-6 s plus FCL's distance error (~1e-5 m).
        """
        return self._check(trajectory, resolution, earliest=True,
                           first=int(trajectory.locate(free_until)[0]))

    def trajectory_valid(self, trajectory) -> bool:
        """True when ``first_collision`` would find none (stops at the first invalid
        sample instead of locating the contact)."""
        return self._check(trajectory, None, earliest=False) is None

    def _check(self, trajectory, resolution, earliest, first=0):
        """The search of ``first_collision`` on the samples from the knot before piece
        ``first`` on (the samples of the whole path, so that the answer is the whole
        search's when the pieces before are free)."""
        if trajectory.n_pieces == 0:
            return None if self.valid(trajectory.start_fibre, trajectory.start_base) else 0.0
        speed = self._speeds(trajectory)
        step = resolution if resolution is not None else self._advance / max(speed.max(), 1e-9)
        samples = trajectory.sample(step)
        start = int(np.searchsorted(samples.piece[1:], first))  # the sample at that knot
        times, fibre, base = samples.times[start:], samples.fibre[start:], samples.base[start:]
        speed = speed[samples.piece[start + 1:]]
        margin = self._margins(fibre, base, exact=False)
        open_ = ~_certified(margin[:-1], margin[1:], speed * np.diff(times))
        need = np.zeros(len(times), dtype=bool)
        need[:-1] |= open_
        need[1:] |= open_
        margin[need] = self._margins(fibre[need], base[need], exact=True)
        if margin[0] <= 0:
            return float(times[0])
        invalid = margin <= 0
        if not np.any(invalid):
            hit = np.inf
        elif not earliest:
            return float(times[np.argmax(invalid)])  # a collision, not the first
        else:  # the first invalid sample: no interval after it can hold the first contact
            hit = float(times[np.argmax(invalid)])
        before = times[:-1] < hit
        return self._bisect(trajectory, times[:-1][before], margin[:-1][before],
                            times[1:][before], margin[1:][before], speed[before], hit)

    def _speeds(self, trajectory):
        """Per piece, a bound on the speed of every point of the robot."""
        base0 = trajectory.base_knots[:-1]
        if self.frames is None:
            reach = max(p.reach for p in self._parts)
            return trajectory.system.speed_bound(base0, trajectory.controls,
                                                 trajectory.durations, reach)
        reach, moving = self._frame_motion(trajectory)
        return trajectory.system.speed_bound(base0, trajectory.controls, trajectory.durations,
                                             reach) + moving

    def _frame_motion(self, trajectory):
        """For a robot of several parts: how far its points reach from the body origin (the
        largest over ``PROBES`` states a piece), and per piece a bound on how fast they move
        in the body frame as the base changes (finite differences between the probes, with
        the margins of ``speed_bound``)."""
        n = trajectory.n_pieces
        times = trajectory.knot_times[:-1, None] + trajectory.durations[:, None] * \
            np.linspace(0.0, 1.0, PROBES)
        _, base = trajectory.states_at(times.ravel())
        rot, trans = frame_poses(self.frames, base, self.dim)
        rot, trans = rot.reshape(n, PROBES, *rot.shape[1:]), trans.reshape(n, PROBES, -1, 3)
        first, rest = self._parts[0], self._parts[1:]
        size = np.array([np.linalg.norm(p.centre) + p.radius for p in rest])  # (p,)
        reach = max(first.reach, float((np.linalg.norm(trans, axis=-1) + size).max()))
        dt = np.maximum(trajectory.durations / (PROBES - 1), 1e-300)[:, None, None]
        linear = np.linalg.norm(np.diff(trans, axis=1), axis=-1)  # (n, PROBES - 1, p)
        trace = np.einsum("nkpij,nkpij->nkp", rot[:, 1:], rot[:, :-1])  # of R1 R0^T
        angle = np.arccos(np.clip((trace - 1) / 2, -1.0, 1.0))  # turned between probes
        speed = ((linear + angle * size) / dt).max(axis=-1)  # (n, PROBES - 1)
        peak = speed.max(axis=-1)
        return reach, SPEED_MARGIN * peak + (peak - speed.min(axis=-1))

    # --- internals -----------------------------------------------------------------------
    def _poses(self, fibre):
        """Positions (N, dim), FCL rotations (N, 3, 3) and translations (N, 3), batch shape."""
        pos = np.real(np.asarray(fibre.translation)).astype(float)
        shape = pos.shape[:-1]
        pos = pos.reshape(-1, self.dim)
        turn = np.real(np.asarray(fibre.orientation_matrix())).reshape(-1, self.dim, self.dim)
        if self.dim == 3:
            return pos, turn, pos, shape
        rot = np.zeros((len(pos), 3, 3))
        rot[:, :2, :2] = turn
        rot[:, 2, 2] = 1.0
        return pos, rot, np.concatenate([pos, np.zeros((len(pos), 1))], 1), shape

    def _placements(self, fibre, base):
        """The fibre's positions (N, dim), per part its shape's pose and bounding-ball centre
        (``Part.posed``), and the batch shape."""
        pos, rot, trans, shape = self._poses(fibre)
        if self.frames is None:
            return pos, [part.posed(rot, trans) for part in self._parts], shape
        if base is None and self.rest_base is None:
            raise InputError("base", "a robot of several parts needs the base states too")
        if base is None:  # a state without a base (a sample, a free goal): parts at rest
            base = np.broadcast_to(self.rest_base, (len(pos),) + self.rest_base.shape)
        base = np.asarray(base, dtype=float)
        base = base.reshape(len(pos), base.shape[-1] if base.ndim else 1)
        frame_rot, frame_trans = frame_poses(self.frames, base, self.dim)
        if frame_rot.shape[1] != len(self._parts) - 1:
            raise InputError("Scene.robot", f"has {len(self._parts)} shapes; the system's "
                             f"frames give {frame_rot.shape[1]} further parts")
        placed = [self._parts[0].posed(rot, trans)]
        for part in self._parts[1:]:
            k = part.frame - 1
            placed.append(part.posed(rot @ frame_rot[:, k],
                                     trans + np.einsum("nij,nj->ni", rot, frame_trans[:, k])))
        return pos, placed, shape

    def _inside(self, pos):
        return np.all((pos >= self.bounds_low) & (pos <= self.bounds_high), axis=1)

    def _bounds_margin(self, pos):
        return np.minimum(pos - self.bounds_low, self.bounds_high - pos).min(axis=1)

    def _centre_distances(self, part, centre):
        """(N, M) distances from the part's ball centres to the obstacles: to a primitive
        exact (the point-box distance for boxes), to a mesh's bounding ball; less the part's
        radius, lower bounds of the part's distances."""
        if not self._meshes.size:
            return part.closed.centre_distances(centre)
        out = np.empty((len(centre), len(self.obstacles)))
        primitive = np.ones(len(self.obstacles), dtype=bool)
        primitive[self._meshes] = False
        out[:, primitive] = part.closed.centre_distances(centre)
        out[:, self._meshes] = np.linalg.norm(centre[:, None] - self._mesh_centres[None],
                                              axis=-1) - self._mesh_radii
        return out

    def _upper(self, part, centre_distances):
        """Upper bounds (N, M) of the part's distances, from its centre distances: exact for
        a primitive part and obstacle (the part holds its centre); a mesh need not."""
        if not (part.shape.is_mesh or self._meshes.size):
            return centre_distances
        extra = np.zeros(len(self.obstacles))
        extra[self._meshes] = 2 * self._mesh_radii
        return np.maximum(centre_distances, 0.0) + part.slack + extra

    def _collides(self, part, rot, trans, candidates):
        part.place(rot, trans)
        fcl = self._fcl
        if self._manager is not None:
            data = fcl.CollisionData(request=self._collision_request)
            self._manager.collide(part.object, data, fcl.defaultCollisionCallback)
            return data.result.is_collision
        return any(fcl.collide(part.object, self._objects[j], self._collision_request,
                               fcl.CollisionResult()) for j in np.flatnonzero(candidates))

    def _nearest(self, part, rot, trans, centre, gaps, best):
        """min(best, the part's clearance), asking only about obstacles that could be
        nearer."""
        part.place(rot, trans)
        for j in np.argsort(gaps):
            if gaps[j] >= best:
                break
            best = min(best, self._distance(part, j, rot, trans, centre))
        return best

    def _distance(self, part, j, rot, trans, centre):
        """Distance from the placed part to obstacle j, -1 when they overlap."""
        fcl = self._fcl
        obstacle = self.obstacles[j]
        if part.shape.is_mesh or obstacle.is_mesh:
            return self._mesh_distance(part, j)
        if self.height is not None:  # prisms: FCL's cylinder distances are wrong
            return float(part.closed.pairs(centre[None], rot[None],
                                           self._local[j:j + 1])[0])
        if not (self.dim == 2 and part.shape.type == "box" == obstacle.type):
            return fcl.distance(part.object, self._objects[j], self._distance_request,
                                fcl.DistanceResult())
        if fcl.collide(part.object, self._objects[j], self._collision_request,
                       fcl.CollisionResult()):
            return -1.0
        half = part.shape.size / 2
        return min(corner_distance(trans[:2], rot[:2, :2], half, obstacle.center,
                                   rot2(obstacle.yaw), obstacle.size / 2),
                   corner_distance(obstacle.center, rot2(obstacle.yaw), obstacle.size / 2,
                                   trans[:2], rot[:2, :2], half))

    def _mesh_distance(self, part, j):
        """Distance from the placed part to obstacle j (a pair with a mesh), -1 when the
        solids collide; else FCL's distance between their hulls (``collision``)."""
        fcl = self._fcl
        if fcl.collide(part.object, self._objects[j], self._collision_request,
                       fcl.CollisionResult()):
            return -1.0
        return fcl.distance(part.hull, self._hulls[j], self._distance_request,
                            fcl.DistanceResult())

    def _pairs(self, part, rot, trans, centre, n, m):
        """Distances of the part placed at states ``n`` to obstacles ``m`` (pairs): closed
        forms between primitives, all at once; FCL for pairs with a mesh."""
        out = np.empty(len(n))
        is_mesh = np.zeros(len(self.obstacles), dtype=bool)
        is_mesh[self._meshes] = True
        fcl_pairs = np.ones(len(n), dtype=bool) if part.shape.is_mesh else is_mesh[m]
        closed = ~fcl_pairs
        if np.any(closed):
            out[closed] = part.closed.pairs(centre[n[closed]], rot[n[closed]],
                                            self._local[m[closed]])
        for k in np.flatnonzero(fcl_pairs):
            part.place(rot[n[k]], trans[n[k]])
            out[k] = self._mesh_distance(part, m[k])
        return out

    def _margins(self, fibre, base, exact):
        """Margins min(clearance, distance to the bounds), > 0 iff valid; with ``exact``
        False only lower bounds from the bounding circles.  Exact margins come from
        ``_pairs``, for the pairs that can be the nearest."""
        pos, placed, _ = self._placements(fibre, base)
        margin = self._bounds_margin(pos)
        for part, (rot, trans, centre) in zip(self._parts, placed):
            compiled = None if part.shape.is_mesh or self._meshes.size else \
                part.closed.margins(centre, rot, part.radius, exact)
            if compiled is not None:
                margin = np.minimum(margin, compiled)
                continue
            distances = self._centre_distances(part, centre)
            lower = distances - part.radius
            if not exact:
                margin = np.minimum(margin, lower.min(axis=1, initial=np.inf))
                continue
            upper = self._upper(part, distances).min(axis=1, initial=np.inf)
            n, m = np.nonzero(lower <= upper[:, None])
            nearest = np.full(lower.shape, np.inf)
            nearest[n, m] = self._pairs(part, rot, trans, centre, n, m)
            margin = np.minimum(margin, nearest.min(axis=1, initial=np.inf))
        return margin

    def _bisect(self, trajectory, t0, m0, t1, m1, speed, hit=np.inf):
        """Earliest invalid time in the intervals (t0, t1] with margins m0 > 0 and m1, or None;
        ``hit`` an invalid time already known (intervals after it are not searched).

        All open intervals are cut together into ``_SPLIT`` parts, level by level, until
        certified, short enough, or later than an invalid time already found (eight parts a
        level need a third of the levels of halving, and a level's cost is mostly fixed).
        Among mesh obstacles an interval still open at ``_GRAZE_TOL`` is a contact too: a
        mesh is a surface, so a point robot's margins stay positive on both of its sides
        and a crossing of the surface would pass for a graze.
        """
        fractions = np.arange(1, _SPLIT) / _SPLIT
        surfaces = bool(self._meshes.size)
        while True:
            keep = ~_certified(m0, m1, speed * (t1 - t0)) & (t0 < hit)
            short = t1 - t0 <= np.where(m1 <= 0, _CONTACT_TOL, _GRAZE_TOL)
            hit = np.min(t1[keep & short & ((m1 <= 0) | surfaces)], initial=hit)
            t0, m0, t1, m1, speed = (a[keep & ~short] for a in (t0, m0, t1, m1, speed))
            if not t0.size:
                return None if hit == np.inf else float(hit)
            inner = t0[:, None] + (t1 - t0)[:, None] * fractions  # (open, _SPLIT - 1)
            mi = self._margins(*trajectory.states_at(inner.ravel()), exact=True)
            mi = mi.reshape(inner.shape)
            hit = np.min(inner[mi <= 0], initial=hit)
            times = np.concatenate([t0[:, None], inner, t1[:, None]], axis=1)
            margins = np.concatenate([m0[:, None], mi, m1[:, None]], axis=1)
            t0, t1 = times[:, :-1].ravel(), times[:, 1:].ravel()
            m0, m1 = margins[:, :-1].ravel(), margins[:, 1:].ravel()
            speed = np.repeat(speed, _SPLIT)


def _certified(m0, m1, travel):
    """Intervals whose end margins prove them valid throughout (the margin is Lipschitz)."""
    return (m0 > 0) & (m1 > 0) & (m0 + m1 > travel)

"""A system with a Lie group symmetry (paper section 3), defined once by its body twist.

The state is x = (g, z): g in a Lie group G (the fibre), z in R^m (the base).  The dynamics
are invariant under G, so g' = g xi(z) with a body twist xi that depends on the base alone,
and the base is actuated directly: z' = u, u piecewise constant.  ``SymmetricSystem`` holds
exactly that (the group, the names of the base variables and of their rates, their limits
and the twist); everything else (integration, stretching, goals, scenes, planning, OMPL)
works from it.  The built-in robots are definitions of this kind (``robots``).

    SymmetricSystem(name="attitude", group="SO3", base=["wx", "wy", "wz"],
                    controls=["ax", "ay", "az"], limits={...}, twist=lambda z: z)

``twist`` is vectorised: an array (..., m) of base states in, (..., dim G) body twists out,
ordered as the group's twists (SE2 (vx, vy, omega); SE3 (vx, vy, vz, wx, wy, wz); SO3
(wx, wy, wz); R2, R3 (v1, v2[, v3])).  It must be smooth in z.

The general form (SPEC section 6) drops z' = u: g' = g twist(z, u), z' = rate(z, u), with k
controls for m base variables (m may be 0: a first-order robot such as the kinematic car).
Nothing depends on g, so the symmetry, and with it SPC, carries over; what changes is how a
piece is integrated (``general.GeneralPieces``: base and fibre together) and how it may be
changed without moving the rest of the path (a base-preserving deformation instead of the
stretch).  ``frames(z)`` gives the poses of further rigid parts (a trailer) in the body frame.
"""

from __future__ import annotations

import copy

import numpy as np

from . import checks
from .errors import InputError
from .general import GeneralPieces
from .lie import GROUPS
from .magnus import MagnusPieces
from .pieces import PROBES
from .planar import PlanarPieces

OWN_INTEGRATORS = {"SE2": PlanarPieces}  # groups with an integrator of their own (else Magnus)
_FRACTIONS = np.linspace(0.0, 1.0, PROBES)
SPEED_MARGIN = 1.1  # factor on the sampled speed: a bound between the samples too


class Limits:
    """Closed intervals [low, high] of every base variable and every control, by name."""

    def __init__(self, base, controls, intervals):
        self.base_names = tuple(base)
        self.control_names = tuple(controls)
        self.intervals = {name: (float(low), float(high)) for name, (low, high)
                          in intervals.items()}
        self._base = _bounds(self.intervals, base)
        self._controls = _bounds(self.intervals, controls)
        low, high = self._controls  # divisors for min_stretch (infinite: that side never binds)
        self._low_divisor = np.where(low < 0, low, -np.inf)
        self._high_divisor = np.where(high > 0, high, np.inf)
        self._zero_high = bool(np.any(high == 0))

    def __getitem__(self, name):
        return self.intervals[name]

    def base_bounds(self):
        """(low, high) arrays of shape (m,) for the base state."""
        return self._base[0].copy(), self._base[1].copy()

    def control_bounds(self):
        """(low, high) arrays of shape (k,) for the controls."""
        return self._controls[0].copy(), self._controls[1].copy()

    def rest(self):
        """The base state nearest standing still: 0, or the limit nearest it."""
        low, high = self._base
        return np.clip(0.0, low, high).reshape(len(self.base_names))

    def min_stretch(self, controls):
        """Smallest admissible stretch factor per piece: controls / c must stay in limits."""
        controls = np.asarray(controls, dtype=float)
        need = np.maximum(controls / self._high_divisor, controls / self._low_divisor)
        if self._zero_high:  # a positive control over a zero limit: no stretch brings it back
            need = np.where((controls > 0) & (self._controls[1] == 0), np.inf, need)
        return np.max(need, axis=-1, initial=0.0)


class SymmetricSystem:
    """g' = g twist(z), z' = u, or the general g' = g twist(z, u), z' = rate(z, u): a robot
    with a Lie group symmetry (see the module).

    ``group`` is one of "SE2", "SE3", "SO3", "R2", "R3"; ``base`` and ``controls`` name the
    m base variables and the k controls; ``limits`` maps every name to [low, high].  With
    ``rate=None`` and k = m it is the paper's form (the controls are the base's rates, their
    limits contain 0, since a stretch divides them); otherwise the general form, where
    ``rate`` may be left out only for an empty base (first order).  ``frames(z)`` (SE2, SE3)
    gives the poses of further rigid parts in the body frame, (..., p, 3) or (..., p, 7).
    ``model`` names parameters of the twist that a real robot may get wrong (wheel slip,
    tissue stiffness), with their nominal values: ``twist(z, **model)`` (``twist(z, u,
    **model)``) is then called with them; without it the model is a scale of the whole twist
    (``twist_scale``, 1).  ``with_model`` gives the same system with other values (the
    simulated truth of tracking).  ``disturbance`` holds this system's defaults of the
    simulated disturbances (``simulation.Disturbance``).  ``params`` are what a problem file
    gave the system's factory and ``source`` the name it used for the system (both are
    written back into results).  ``integrator`` picks the piece integration of the paper's
    form: None for the group's own (a closed-form quadrature on SE2, the compiled Magnus
    kernel on SE3 and SO3 when numba is there), "magnus" for the generic Magnus integrator
    whatever the group.  Invalid definitions raise ``InputError`` naming the argument.
    Systems compare by identity (problem files that name the same system with the same
    params share one object).
    """

    def __init__(self, name, group, base, controls, limits, twist, rate=None, frames=None, *,
                 model=None, disturbance=None, params=None, source=None, integrator=None):
        if not isinstance(name, str) or not name:
            raise InputError("name", f"must be a non-empty string, got {name!r}")
        self.name = name
        self.group = _group(group)
        self.base = _names(base, "base", empty=True)
        self.controls = _names(controls, "controls")
        self.general = rate is not None or not self.base or len(self.controls) != len(self.base)
        if self.general and rate is None and self.base:
            raise InputError("rate", f"missing: {len(self.controls)} controls for "
                             f"{len(self.base)} base variables is the general form, which "
                             "needs rate(z, u) (or one control per base variable, z' = u)")
        if not self.base and rate is not None:
            raise InputError("rate", "given for a system without a base (first order: "
                             "leave it out)")
        taken = {field for field, _ in self.group.FIELDS}
        for name_ in (*self.base, *self.controls):
            if name_ in taken:
                raise InputError("base" if name_ in self.base else "controls",
                                 f"{name_!r} is a coordinate of {self.group.name}; choose "
                                 "another name")
        if set(self.base) & set(self.controls):
            raise InputError("controls", f"{sorted(set(self.base) & set(self.controls))} "
                             "name base variables too")
        self.limits = Limits(self.base, self.controls, _limits(limits, self.base,
                                                                self.controls, self.general))
        if not callable(twist):
            raise InputError("twist", f"must be a function of the base, got {twist!r}")
        if rate is not None and not callable(rate):
            raise InputError("rate", f"must be a function rate(z, u), got {rate!r}")
        if frames is not None and not callable(frames):
            raise InputError("frames", f"must be a function frames(z), got {frames!r}")
        if frames is not None and self.group.name not in ("SE2", "SE3"):
            raise InputError("frames", f"only SE2 and SE3 systems have parts, not "
                             f"{self.group.name}")
        self._twist = twist
        self._rate = rate
        self._window = None  # pieces changed together, when wider than needed (with_window)
        self.frames = frames
        self._scaled = model is None  # the default model: a scale of the whole twist
        self.model = _model({"twist_scale": 1.0} if model is None else model, "model")
        self._check_callables()
        self.disturbance = dict(disturbance or {})
        if integrator not in (None, "magnus"):
            raise InputError("integrator", f"must be None or 'magnus', got {integrator!r}")
        self.integrator = integrator
        if self.general:
            self.integrator_class = GeneralPieces
        else:
            self.integrator_class = MagnusPieces if integrator == "magnus" else \
                OWN_INTEGRATORS.get(self.group.name, MagnusPieces)
        self.params = dict(params) if params is not None else {}
        self.source = source if source is not None else name

    def __repr__(self):
        return (f"SymmetricSystem({self.name!r}, {self.group.name}, base={list(self.base)}, "
                f"controls={list(self.controls)})")

    @property
    def m(self) -> int:
        """Number of base variables."""
        return len(self.base)

    @property
    def k(self) -> int:
        """Number of controls (m in the paper's form)."""
        return len(self.controls)

    @property
    def window(self) -> int:
        """Pieces changed together so that their end base stays (SYSTEMS_NOTES "The general
        form"): the fewest w with w (k + 1) > m parameters for m end-base equations (1 in
        the paper's form, where the stretch keeps the base)."""
        if not self.general:
            return 1
        return self._window or max(1, -(-(self.m + 1) // (self.k + 1)))

    def with_window(self, window: int) -> SymmetricSystem:
        """This system changing ``window`` pieces together (at least its own window): a
        base kept only at every second knot, say, frees moves one-piece windows lack (the
        trailer's heading when its hitch is straight at the knots)."""
        checks.integer(window, "window", low=self.window)
        out = copy.copy(self)
        out._window = window
        return out

    @property
    def parts(self) -> int:
        """Rigid parts of the robot: 1, and one more per frame."""
        if self.frames is None:
            return 1
        return 1 + self.part_frames(self.limits.rest()).shape[-2]

    @property
    def position_dim(self) -> int:
        return self.group.position_dim

    def twist(self, base, controls=None):
        """Body twists (..., dim G) of base states (..., m) (and controls (..., k) in the
        general form)."""
        z = np.asarray(base, dtype=float)
        if not self.general:
            return np.asarray(self._evaluate(z), dtype=float)
        if controls is None:
            raise TypeError(f"{self.name} is of the general form: its twist needs controls")
        u = np.asarray(controls, dtype=float)
        shape = np.broadcast_shapes(z.shape[:-1], u.shape[:-1])
        z = np.broadcast_to(z, shape + (self.m,))
        u = np.broadcast_to(u, shape + (self.k,))
        return np.asarray(self._evaluate(z, u), dtype=float)

    def rate(self, base, controls):
        """z' (..., m) of base states (..., m) under controls (..., k)."""
        z, u = np.asarray(base, dtype=float), np.asarray(controls, dtype=float)
        if not self.general:
            return np.broadcast_to(u, np.broadcast_shapes(z.shape, u.shape)).copy()
        shape = np.broadcast_shapes(z.shape[:-1], u.shape[:-1])
        if not self.m:
            return np.zeros(shape + (0,))
        z = np.broadcast_to(z, shape + (self.m,))
        u = np.broadcast_to(u, shape + (self.k,))
        return np.asarray(self._rate(z, u), dtype=float)

    def raw_twist(self, base, controls):
        """The general form's twist of matching rows, unchecked and uncast (complex steps
        pass through): the integrator's inner call."""
        if self._scaled:
            return self.model["twist_scale"] * np.asarray(self._twist(base, controls))
        return np.asarray(self._twist(base, controls, **self.model))

    def flow_rates(self, base, controls):
        """(twist, z') of matching rows (..., m) and (..., k) of the general form, unchecked:
        the integrator's inner call."""
        return self.raw_twist(base, controls), self._rate(base, controls)

    def base_rate(self, base, controls):
        """z' of matching rows, unchecked (the base integrator's inner call)."""
        return self._rate(base, controls)

    def part_frames(self, base):
        """Poses of the further parts in the body frame, (..., p, 3 or 7)."""
        return np.asarray(self.frames(np.asarray(base, dtype=float)), dtype=float)

    def _evaluate(self, z, u=None):
        args = (z,) if u is None else (z, u)
        if self._scaled:
            return self.model["twist_scale"] * np.asarray(self._twist(*args), dtype=float)
        return self._twist(*args, **self.model)

    def with_model(self, **values) -> SymmetricSystem:
        """This system with model parameters set to ``values`` (the rest as they are)."""
        checks.reject_unknown(values, self.model, "model")
        out = copy.copy(self)
        out.model = _model({**self.model, **values}, "model")
        return out

    def _check_callables(self):
        """Each callable evaluated on probes within the limits: shapes and finiteness."""
        rng = np.random.default_rng(0)

        def probe(low, high):
            low, high = np.maximum(low, -1e3), np.minimum(high, 1e3)
            return np.concatenate([np.stack([low, high, 0.5 * (low + high)]),
                                   rng.uniform(low, high, (3, low.shape[0]))]
                                  ).reshape(2, 3, low.shape[0])

        z = probe(*self.limits.base_bounds())
        u = probe(*self.limits.control_bounds())
        args = (z, u) if self.general else (z,)
        names = "(z, u)" if self.general else "(z)"
        calls = [("twist", lambda: self._evaluate(*args), self.group.dim)]
        if self._rate is not None:
            calls.append(("rate", lambda: self._rate(z, u), self.m))
        if self.frames is not None:
            calls.append(("frames", lambda: self.frames(z), None))
        for field, call, width in calls:
            try:
                out = np.asarray(call(), dtype=float)
            except Exception as err:  # the user's function: any failure is a definition error
                called = "(z)" if field == "frames" else names
                raise InputError(field, f"fails when called as {field}{called} on arrays "
                                 f"of shape {z.shape} and {u.shape}: {type(err).__name__}: "
                                 f"{err}") from None
            if field == "frames":
                width = 3 if self.group.name == "SE2" else 7
                if out.ndim != 4 or out.shape[:2] != (2, 3) or out.shape[-1] != width:
                    pose = "(x, y, theta)" if width == 3 else "(x, y, z, qw, qx, qy, qz)"
                    raise InputError("frames", f"returns shape {out.shape} for base states "
                                     f"of shape {z.shape}; expected (2, 3, p, {width}): p "
                                     f"part poses {pose}")
            elif out.shape != (2, 3, width):
                raise InputError(field, f"returns shape {out.shape} for arguments of shape "
                                 f"{z.shape}{' and ' + str(u.shape) if self.general else ''};"
                                 f" expected {(2, 3, width)} (vectorised over leading axes)")
            if not np.all(np.isfinite(out)):
                raise InputError(field, "is not finite within the limits")
        self.twist_follows_base = bool(self.general and self.m and not np.array_equal(
            *np.asarray(self._evaluate(z, u[:1].repeat(2, 0)), dtype=float)))
        self.complex_twist = self.general and _complex_safe(lambda: self.raw_twist(z, u + 1e-30j))

    # --- pieces: one constant control from a base state ---------------------------------------
    def probes(self, base0, controls, durations):
        """Twists at ``PROBES`` evenly spaced times of each piece, shape (n, PROBES, dim),
        and the times' spacing per piece."""
        base0, controls, durations = (np.asarray(a, dtype=float) for a in
                                      (base0, controls, durations))
        if self.general:
            return self.integrator_class.probes(self, base0, controls, durations)
        times = durations[..., None] * _FRACTIONS  # (n, P)
        z = base0[..., None, :] + controls[..., None, :] * times[..., None]
        return self.twist(z), durations / (PROBES - 1)

    def speed_bound(self, base0, controls, durations, radius):
        """Per piece, a bound on the speed of every point within ``radius`` of the body
        origin: |linear velocity| + |angular velocity| * radius, sampled along the piece
        with a margin (exact bounds need the twist's form; see ``SPEED_MARGIN``)."""
        xi, _ = self.probes(base0, controls, durations)
        group = self.group
        speed = np.linalg.norm(xi[..., group.linear], axis=-1)
        if group.rotation_dim:
            speed = speed + radius * np.linalg.norm(xi[..., group.angular], axis=-1)
        peak = speed.max(axis=-1)
        return SPEED_MARGIN * peak + (peak - speed.min(axis=-1))

    def substeps(self, base0, controls, durations):
        """Integration sub-steps per piece, fixed by the unstretched piece (paper section 8:
        the end pose stays smooth in the stretch factors)."""
        return self.integrator_class.substeps(self, base0, controls, durations)

    def base_knots(self, start, controls, durations, substeps=None):
        """Base states at the piece boundaries (n+1, m) and the pieces' sub-steps: along
        straight lines in the paper's form, integrated piece after piece in the general."""
        start = np.asarray(start, dtype=float).reshape(self.m)
        controls = np.asarray(controls, dtype=float).reshape(-1, self.k)
        durations = np.asarray(durations, dtype=float).reshape(-1)
        if self.general:
            return self.integrator_class.base_knots(self, start, controls, durations, substeps)
        knots = start + np.concatenate([np.zeros((1, self.m)),
                                        np.cumsum(controls * durations[:, None], 0)])
        if substeps is None:
            substeps = self.substeps(knots[:-1], controls, durations)
        return knots, substeps

    def end_base(self, base0, controls, durations, substeps=None):
        """Base states (n, m) at the end of pieces from ``base0``."""
        base0 = np.asarray(base0, dtype=float)
        controls, durations = np.asarray(controls, dtype=float), np.asarray(durations, float)
        if not self.general:
            return base0 + controls * durations[..., None]
        return self.integrator_class.end_base(self, base0, controls, durations, substeps)

    def prepare(self, base0, controls, durations, substeps):
        """Pieces ready to be evaluated at any stretch factors (``transforms``, ``take``)."""
        return self.integrator_class(self, base0, controls, durations, substeps)

    def warm_up(self):
        """Compile what this system's integration compiles (once per process), so that a
        correction's work is not spent on it."""
        self.integrator_class.warm_up(self)

    def flow(self, base0, control, duration):
        """One piece at c = 1 from the identity: (end transform, end base), with its
        sub-steps (what ``pieces`` gives for one piece, without the cost of a batch)."""
        base0 = np.asarray(base0, dtype=float)
        control = np.asarray(control, dtype=float)
        moved = self.integrator_class.flow(self, base0, control, float(duration))
        if self.general:
            return moved
        return moved, base0 + control * float(duration)

    def pieces(self, base0, controls, durations, substeps, stretch=None, derivative=False):
        """End transforms (from the identity) of pieces, and optionally d/dc as body twists."""
        return self.prepare(base0, controls, durations, substeps).transforms(stretch, derivative)


def _complex_safe(call) -> bool:
    """Whether a user function carries a complex step through (a complex result whose
    imaginary part is finite), so that its derivatives can be taken by the complex step."""
    try:
        with np.errstate(all="ignore"):
            out = call()
    except Exception:  # the user's function: any failure means no complex steps
        return False
    return np.iscomplexobj(out) and bool(np.all(np.isfinite(out)))


def _bounds(intervals, names):
    """(low, high) arrays of the intervals of ``names``."""
    pairs = np.array([intervals[n] for n in names], dtype=float).reshape(len(names), 2)
    return pairs[:, 0].copy(), pairs[:, 1].copy()


def _group(group):
    if isinstance(group, str) and group in GROUPS:
        return GROUPS[group]
    if isinstance(group, type) and group in GROUPS.values():
        return group
    raise InputError("group", f"must be one of {', '.join(GROUPS)}, got {group!r}")


def _names(names, where, empty=False):
    if isinstance(names, str) or not isinstance(names, (list, tuple)) or not (names or empty):
        kind = "a list" if empty else "a non-empty list"
        raise InputError(where, f"must be {kind} of names, got {names!r}")
    for i, name in enumerate(names):
        if not isinstance(name, str) or not name:
            raise InputError(f"{where}[{i}]", f"must be a non-empty string, got {name!r}")
    if len(set(names)) < len(names):
        raise InputError(where, f"names a variable twice: {list(names)}")
    return tuple(names)


def _model(values, where):
    if not isinstance(values, dict):
        raise InputError(where, f"must map parameter names to values, got {values!r}")
    return {str(k): checks.finite(v, f"{where}.{k}") for k, v in values.items()}


def _limits(limits, base, controls, general):
    """Every name's [low, high], checked (finite, low <= high; control limits contain 0 in
    the paper's form)."""
    if not isinstance(limits, dict):
        raise InputError("limits", f"must map each base and control name to [low, high], "
                         f"got {limits!r}")
    names = (*base, *controls)
    checks.reject_unknown(limits, names, "limits")
    out = {}
    for name in names:
        if name not in limits:
            raise InputError(f"limits.{name}", "missing: every base variable and control needs "
                             "[low, high]")
        low, high = checks.vector(limits, name, 2, "limits")
        if not low <= high:
            raise InputError(f"limits.{name}", f"low {low} exceeds high {high}")
        if name in controls and not general and not low <= 0 <= high:
            raise InputError(f"limits.{name}", "control limits must contain 0 (a stretch "
                             "divides the controls); the general form (rate=...) need not")
        out[name] = (low, high)
    return out

"""States and goals: the fibre's coordinates (the group's ``FIELDS``: SE2 ``x``, ``y``,
``theta``; SE3 ``position``, ``orientation``; SO3 ``orientation``; R2, R3 ``position``) and
one value per base variable, by its name."""

from __future__ import annotations

import numpy as np

from ..core import checks
from ..core.errors import InputError
from ..core.goal import Goal, GoalErrors
from ..core.system import SymmetricSystem

LIMIT_SLACK = 1e-9  # controls and base may sit this far outside their limits (JSON rounding)
QUATERNION = "orientation"  # the field holding a unit quaternion, normalised on reading


def parse_fibre(system: SymmetricSystem, obj, where: str, orientation_required=True):
    """(fibre element, has orientation) of a state object; the orientation may be left out
    only where ``orientation_required`` is False (point goals)."""
    group = system.group
    checks.require_object(obj, where)
    checks.reject_unknown(obj, [name for name, _ in group.FIELDS] + list(system.base), where)
    values = {}
    for name, size in group.FIELDS:
        if name == group.ORIENTATION_FIELD and name not in obj and not orientation_required:
            continue
        values[name] = (checks.number(obj, name, where) if size is None
                        else checks.vector(obj, name, size, where))
    if QUATERNION in values:
        quaternion = np.array(values[QUATERNION])
        norm = np.linalg.norm(quaternion)
        if not norm > 1e-9:
            raise InputError(f"{where}.{QUATERNION}", "quaternion must be non-zero")
        values[QUATERNION] = quaternion / norm
    return group.from_fields(values), group.ORIENTATION_FIELD in values


def parse_base(system: SymmetricSystem, obj: dict, where: str, required=True):
    """One value per base variable; where ``required`` is False a value left out is NaN
    (free)."""
    default = {} if required else {"default": np.nan}
    return np.array([checks.number(obj, name, where, **default) for name in system.base])


def parse_state(system: SymmetricSystem, obj, where: str):
    """(fibre element, base array) of a full state."""
    fibre, _ = parse_fibre(system, obj, where)
    return fibre, parse_base(system, obj, where)


def parse_goal(system: SymmetricSystem, obj, where: str = "goal") -> Goal:
    """A goal: a full state, or with the orientation and/or base values left out (free)."""
    fibre, oriented = parse_fibre(system, obj, where,
                                  orientation_required=not system.group.position_dim)
    return Goal(fibre, parse_base(system, obj, where, required=False), oriented)


def state_json(system: SymmetricSystem, fibre, base) -> dict:
    return {**fibre.to_fields(),
            **{name: float(b) for name, b in zip(system.base, np.reshape(base, system.m))}}


def errors_json(system: SymmetricSystem, errors: GoalErrors) -> dict:
    base = errors.base or (None,) * system.m
    return {"position": errors.position, "orientation": errors.orientation,
            **dict(zip(system.base, base))}


def check_state(system: SymmetricSystem, scene, fibre, base, where):
    """Base inside its limits and position inside the scene bounds."""
    low, high = system.limits.base_bounds()
    for k, name in enumerate(system.base):
        if (base is not None and not np.isnan(base[k])
                and not low[k] - LIMIT_SLACK <= base[k] <= high[k] + LIMIT_SLACK):
            raise InputError(f"{where}.{name}", f"{base[k]} outside the limits "
                             f"[{low[k]}, {high[k]}]")
    if scene is None:
        return
    position = np.real(np.reshape(fibre.translation, -1))
    inside = (position >= scene.bounds_low - LIMIT_SLACK) & \
        (position <= scene.bounds_high + LIMIT_SLACK)
    if not np.all(inside):
        group = system.group
        coordinates = [name for name, _ in group.FIELDS if name != group.ORIENTATION_FIELD]
        field = coordinates[int(np.argmin(inside))] if len(coordinates) == len(position) \
            else coordinates[0]  # x, y; or one position vector
        raise InputError(f"{where}.{field}", f"position {position.tolist()} outside the "
                         f"scene bounds")


def check_free(scene, fibre, where, oriented=True, base=None):
    """The robot at ``fibre`` (and ``base``, for a robot of several parts) touches no
    obstacle, or ``InputError`` naming the first it touches.  A goal that leaves the
    orientation free fixes only a position: a round robot (point, circle, sphere) is checked
    there, any other (a box, a mesh, several parts) as a point at its centre (inside an
    obstacle it collides at every orientation; otherwise some orientation may be free)."""
    from ..core.geometry import Scene, Shape

    if scene is None or not scene.obstacles:
        return
    if base is not None and np.any(np.isnan(base)):  # a free base: the parts are unknown
        base = None
    first = scene.parts[0]
    robot = "robot" if first.type == "point" or len(scene.parts) > 1 else f"{first.type} robot"
    if (not oriented and (len(scene.parts) > 1 or first.type in ("box", "mesh"))) or \
            (len(scene.parts) > 1 and base is None):
        robot = f"{robot}'s centre"
        scene = Scene(scene.bounds_low, scene.bounds_high, Shape("point"), scene.obstacles)
    if bool(scene.valid(fibre, base)):
        return
    position = [round(float(p), 6) for p in np.real(np.reshape(fibre.translation, -1))]
    for i, obstacle in enumerate(scene.obstacles):
        if not bool(Scene(scene.bounds_low, scene.bounds_high, scene.robot, [obstacle],
                          scene.frames, scene.rest_base).valid(fibre, base)):
            raise InputError(where, f"in collision: the {robot} at {position} touches "
                             f"scene.obstacles[{i}]")
    raise InputError(where, f"position {position} outside the scene bounds")

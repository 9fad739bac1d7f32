"""Converts three dynobench problems (second-order unicycle) into ompl-spc planning problems,
and writes seeded variants of each kind.

    python examples/suites/dynobench/make_suite.py --source DIR [--seed N]

``--source`` is the folder with dynobench's ``parallelpark_0.yaml``, ``kink_0.yaml`` and
``bugtrap_0.yaml`` (``envs/unicycle2_v0/`` of github.com/quimortiz/dynobench at commit
4ddf7520, MIT licence).  Writes
``examples/suites/dynobench/{parallelpark_0,kink_0,bugtrap_0}.json`` and
``examples/suites/dynobench-variants/{parallelpark,kink,bugtrap}_v{1..8}.json``.

The conversion (see README.md beside this file):
- dynobench's ``unicycle2_v0`` is ompl-spc's ``segway`` (SE(2) fibre, base (v, omega),
  controls (a, rho); x' = v cos theta, y' = v sin theta, theta' = omega), with dynobench's
  limits |v|, |omega| <= 0.5 and |a|, |rho| <= 0.25;
- ``environment.min/max`` are the scene bounds (of the reference point, as in dynobench);
- the robot is a box [0.5, 0.25] (length along the heading), centred on (x, y);
- obstacles are axis-aligned boxes; dynobench's ``size`` is the full edge lengths, as ours;
- start and goal (x, y, yaw, v, w) become states with v = omega = 0 as given;
- tolerance 0.01: a path within 0.01 in every coordinate has dynobench's weighted goal
  distance sum(w_i e_i), w = [1, 0.5, 0.25, 0.25], at most 0.02 < 0.03.

The one-off converter reads the yaml files with a tiny parser for exactly their flat format
(mappings by indentation, ``- `` list items, inline ``[a, b]`` lists, ``#`` comments), so it
needs no PyYAML; the suite ships as JSON.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
VARIANTS = HERE.parent / "dynobench-variants"
NAMES = ("parallelpark_0", "kink_0", "bugtrap_0")
ROBOT = [0.5, 0.25]
LIMITS = {"v": [-0.5, 0.5], "omega": [-0.5, 0.5], "a": [-0.25, 0.25], "rho": [-0.25, 0.25]}
TOLERANCE = 0.01
PER_KIND = 8
HALF_DIAGONAL = 0.5 * math.hypot(*ROBOT)  # the robot's reach from its centre, any heading


# --- a tiny yaml reader for dynobench's problem files ----------------------------------------
def _scalar(text: str):
    text = text.strip()
    if text.startswith("[") and text.endswith("]"):
        inner = text[1:-1].strip()
        return [_scalar(t) for t in inner.split(",")] if inner else []
    if len(text) >= 2 and text[0] == text[-1] and text[0] in "\"'":
        return text[1:-1]
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _strip_comment(line: str) -> str:
    quote = None
    for i, ch in enumerate(line):
        if ch in "\"'":
            quote = None if quote == ch else (quote or ch)
        elif ch == "#" and quote is None:
            return line[:i]
    return line


def parse_yaml(text: str):
    """The mapping of a yaml text in dynobench's flat format (see the module's docstring)."""
    lines = []
    for raw in text.splitlines():
        line = _strip_comment(raw).rstrip()
        if line.strip():
            lines.append((len(line) - len(line.lstrip(" ")), line.strip()))

    def block(i, indent):
        """(value, next line) of the block whose lines start at column ``indent``."""
        if lines[i][1].startswith("- "):
            items = []
            while i < len(lines) and lines[i][0] == indent and lines[i][1].startswith("- "):
                # a list item: its first key on the dash line, the rest indented past the dash
                inner = indent + 2
                lines[i] = (inner, lines[i][1][2:].strip())
                value, i = block(i, inner)
                items.append(value)
            return items, i
        out = {}
        while i < len(lines) and lines[i][0] == indent:
            key, colon, rest = lines[i][1].partition(":")
            if not colon:
                raise ValueError(f"not 'key: value': {lines[i][1]!r}")
            i += 1
            if rest.strip():
                out[key.strip()] = _scalar(rest)
            elif i < len(lines) and lines[i][0] > indent:
                out[key.strip()], i = block(i, lines[i][0])
            elif i < len(lines) and lines[i][0] == indent and lines[i][1].startswith("- "):
                out[key.strip()], i = block(i, indent)  # a list at the key's own indent
            else:
                out[key.strip()] = None
        return out, i

    value, end = block(0, lines[0][0]) if lines else ({}, 0)
    if end != len(lines):
        raise ValueError(f"unparsed line {lines[end][1]!r}")
    return value


# --- problems -----------------------------------------------------------------------------
def state(x, y, theta):
    return {"x": float(x), "y": float(y), "theta": float(theta), "v": 0.0, "omega": 0.0}


def box(center, size):
    return {"type": "box", "center": [float(c) for c in center],
            "size": [float(s) for s in size]}


def problem(low, high, obstacles, start, goal):
    return {"system": "segway", "params": {"limits": LIMITS},
            "scene": {"bounds": {"low": [float(v) for v in low],
                                 "high": [float(v) for v in high]},
                      "robot": {"type": "box", "size": ROBOT},
                      "obstacles": obstacles},
            "start": start, "goal": goal, "tolerance": TOLERANCE}


def convert(doc: dict) -> dict:
    env = doc["environment"]
    (robot,) = doc["robots"]
    if robot["type"] != "unicycle2_v0":
        raise ValueError(f"robot {robot['type']!r} is not unicycle2_v0")
    obstacles = []
    for ob in env.get("obstacles") or []:
        if ob["type"] != "box":
            raise ValueError(f"obstacle {ob['type']!r} is not a box")
        obstacles.append(box(ob["center"], ob["size"]))
    ends = []
    for name in ("start", "goal"):
        x, y, yaw, v, w = robot[name]
        if v or w:
            raise ValueError(f"{name} is not at rest: v = {v}, w = {w}")
        ends.append(state(x, y, yaw))
    return problem(env["min"], env["max"], obstacles, *ends)


# --- generated variants -------------------------------------------------------------------
def parallel_park(rng):
    """Three parked cars in a row, the goal in the gap between the second and the third (as
    parallelpark_0: gap 1.1 m, cars 0.5 x 0.25, 0.3 m apart); other gap widths, car sizes,
    spacings, row heights and starts."""
    length, width = rng.uniform(0.45, 0.6), rng.uniform(0.22, 0.3)
    row = rng.uniform(0.0, 0.4)
    left, spacing, gap, right = (rng.uniform(0.03, 0.1), rng.uniform(0.2, 0.5),
                                 rng.uniform(0.85, 1.4), rng.uniform(0.03, 0.1))
    a = left + length / 2
    b = a + length + spacing
    c = b + length + gap
    high_x = c + length / 2 + right
    obstacles = [box([x, row], [length, width]) for x in (a, b, c)]
    start = state(rng.uniform(0.4, b + length / 2), row + rng.uniform(0.45, 0.7),
                  rng.uniform(-0.3, 0.3))
    goal_x = (b + c) / 2 + rng.uniform(-0.05, 0.05) * (gap - 0.85)
    goal = state(goal_x, row, 0.0)
    return problem([0.0, row - 0.7], [high_x, row + 1.3], obstacles, start, goal)


def kink(rng):
    """A block crossed by a corridor with one step (kink_0: corridor 0.6 m high from y 4.1
    on the left to 3.3 on the right, vertical link 0.6 m wide at x 2.7, block x 1.5-4.5,
    y 1-6); other corridor heights, levels, step directions and link places and widths."""
    height = rng.uniform(0.55, 0.8)
    link = rng.uniform(0.6, 1.0)
    x0, x1 = rng.uniform(1.2, 1.8), rng.uniform(4.2, 4.8)
    xb = rng.uniform(x0 + 0.6, x1 - 0.6 - link)
    step = rng.uniform(0.6, 1.4) * rng.choice([-1.0, 1.0])
    top = 6.0
    bottom = rng.uniform(0.7, 1.2)  # the free strip under the block, as kink_0's 1 m
    low_level = rng.uniform(bottom + height / 2 + 0.8, top - height / 2 - 0.8 - abs(step))
    yl, yr = (low_level + abs(step), low_level) if step < 0 else (low_level, low_level + step)
    ymin, ymax = min(yl, yr) - height / 2, max(yl, yr) + height / 2
    xr = xb + link

    def span(xa, xz, ya, yz):
        return box([(xa + xz) / 2, (ya + yz) / 2], [xz - xa, yz - ya])

    obstacles = [span(x0, x1, ymax, top), span(x0, x1, bottom, ymin)]
    if yl > yr:  # down the step: under the left channel, over the right one
        obstacles += [span(x0, xb, ymin, yl - height / 2), span(xr, x1, yr + height / 2, ymax)]
    else:
        obstacles += [span(x0, xb, yl + height / 2, ymax), span(xr, x1, ymin, yr - height / 2)]
    heading = lambda: math.pi / 2 + rng.uniform(-0.4, 0.4)  # noqa: E731 (kink_0's 1.55)
    start = state(rng.uniform(0.4, 0.7), yl + rng.uniform(-0.4, 0.4), heading())
    goal = state(rng.uniform(5.3, 5.6), yr + rng.uniform(-0.4, 0.4), heading())
    return problem([0.0, 0.0], [6.0, top], obstacles, start, goal)


def bug_trap(rng):
    """A box-shaped trap open on its left side, the start inside facing the closed right
    wall, the goal outside beyond it (bugtrap_0: inner 2.8 x 2.8 m, walls 0.2 m, opening
    1 m); other trap sizes, openings, margins and starts."""
    half_w, half_h = rng.uniform(1.0, 1.8), rng.uniform(1.0, 1.8)
    wall = 0.2
    opening = rng.uniform(0.6, 1.2)
    margins = rng.uniform(1.0, 1.6, size=4)  # left, right, bottom, top, outside the walls
    cx = margins[0] + wall + half_w
    cy = margins[2] + wall + half_h
    high = [cx + half_w + wall + margins[1], cy + half_h + wall + margins[3]]
    free = half_h - 0.3 - opening / 2  # the opening's centre stays 0.3 m from the corners
    centre = cy + rng.uniform(-free, free)
    xl, xr = cx - half_w - wall / 2, cx + half_w + wall / 2  # wall centre lines
    yb, yt = cy - half_h - wall / 2, cy + half_h + wall / 2
    lo, hi = centre - opening / 2, centre + opening / 2
    obstacles = [box([xr, cy], [wall, yt - yb + wall]),
                 box([cx, yb], [xr - xl + wall, wall]),
                 box([cx, yt], [xr - xl + wall, wall]),
                 box([xl, (hi + yt + wall / 2) / 2], [wall, yt + wall / 2 - hi]),
                 box([xl, (yb - wall / 2 + lo) / 2], [wall, lo - yb + wall / 2])]
    inner_right = xr - wall / 2
    start = state(inner_right - rng.uniform(0.5, 1.0),
                  cy + rng.uniform(-1, 1) * (half_h - 0.5), rng.uniform(-0.3, 0.3))
    goal = state(xr + wall / 2 + rng.uniform(0.5, 0.9),
                 cy + rng.uniform(-1, 1) * (half_h - 0.3), rng.uniform(-0.5, 0.5))
    return problem([0.0, 0.0], high, obstacles, start, goal)


KINDS = {"parallelpark": parallel_park, "kink": kink, "bugtrap": bug_trap}


# --- checks ---------------------------------------------------------------------------------
def check(record, name):
    """Raises unless start and goal are inside the bounds and free (``load_problem`` refuses a
    start in collision; the goal is checked on the scene here)."""
    import ompl_spc

    loaded = ompl_spc.load_problem(record)
    if not bool(loaded.scene.valid(loaded.goal.fibre)):
        raise ValueError(f"{name}: the goal is in collision or outside the bounds")
    for end in ("start", "goal"):
        s = record[end]
        low, high = record["scene"]["bounds"]["low"], record["scene"]["bounds"]["high"]
        if not (low[0] <= s["x"] <= high[0] and low[1] <= s["y"] <= high[1]):
            raise ValueError(f"{name}: the {end} is outside the bounds")
    return loaded


def write(path: Path, record):
    path.write_text(json.dumps(record, indent=1) + "\n")
    print(f"wrote {path.relative_to(HERE.parent.parent.parent)}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--source", type=Path, required=True,
                        help="folder with dynobench's yaml files")
    parser.add_argument("--seed", type=int, default=24, help="seed of the variants")
    parser.add_argument("--no-check", action="store_true",
                        help="skip loading every problem with ompl_spc")
    args = parser.parse_args()
    for name in NAMES:
        record = convert(parse_yaml((args.source / f"{name}.yaml").read_text()))
        if not args.no_check:
            check(record, name)
        write(HERE / f"{name}.json", record)
    VARIANTS.mkdir(exist_ok=True)
    for offset, (kind, make) in enumerate(KINDS.items()):
        rng = np.random.default_rng([args.seed, offset])
        for i in range(1, PER_KIND + 1):
            record = make(rng)
            if not args.no_check:
                check(record, f"{kind}_v{i}")
            write(VARIANTS / f"{kind}_v{i}.json", record)


if __name__ == "__main__":
    main()

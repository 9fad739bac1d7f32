"""``ompl-spc examples [--copy DIR]``: the shipped example problems and benchmark suites,
one line each, and a copy of them for a user of the wheel, whose copy sits deep in
``site-packages`` (``shipped.folder``).

Each line is read from the file itself (its command from the name, its systems and
obstacles from the records, a script's first docstring line), so it cannot go stale.
"""

from __future__ import annotations

import ast
import json
import re
import shutil
from pathlib import Path

from ..core.errors import InputError
from . import shipped
from .files import check_output_folder

EXAMPLES = shipped.folder("examples")
COMMANDS = ("simulate", "correct", "plan", "simplify", "track")
MESHES = {".dae", ".stl", ".obj", ".ply", ".off", ".glb", ".gltf"}
IGNORED = shutil.ignore_patterns("__pycache__", "*.py[cod]")


def listing(folder: Path = EXAMPLES) -> str:
    """The examples (every file outside ``suites/``) and the suites, one line each."""
    if not folder.is_dir():
        raise InputError("examples", f"no examples in {folder} (a broken installation: "
                         "reinstall ompl-spc)")
    files = sorted(p for p in folder.rglob("*") if p.is_file() and "suites" not in
                   p.relative_to(folder).parts[:1] and not IGNORED(str(p.parent), [p.name]))
    names = [str(p.relative_to(folder)) for p in files]
    width = max(len(n) for n in names) + 2
    lines = [f"examples in {folder} (ompl-spc examples --copy DIR copies them):"]
    lines += [f"  {name:<{width}}{describe(path)}" for name, path in zip(names, files)]
    suites = sorted(p for p in (folder / "suites").iterdir() if p.is_dir())
    width = max(len(p.name) for p in suites) + 2
    lines.append("benchmark suites (ompl-spc benchmark NAME), in suites/:")
    lines += [f"  {p.name:<{width}}{describe_suite(p)}" for p in suites]
    return "\n".join(lines) + "\n"


def describe(path: Path) -> str:
    """One line on an example file."""
    suffix = path.suffix.lower()
    if suffix in (".json", ".jsonl"):
        command = next((c for c in COMMANDS if path.name.startswith(c)), "plan")
        return f"{command}: {_records_line(_records(path))}"
    if suffix == ".cfg":
        fields = dict(line.split("=", 1) for line in path.read_text().splitlines()
                      if "=" in line and not line.lstrip().startswith("#"))
        return (f"OMPL.app problem (plan, benchmark, convert): {fields.get('control', '?')} "
                f"in {fields.get('world', '?')}")
    if suffix == ".py":
        doc = " ".join((ast.get_docstring(ast.parse(path.read_text())) or "").split())
        return f"script: {re.split(r'[.:] ', doc + ' ')[0]}"
    if suffix in MESHES:
        return f"mesh ({suffix.lstrip('.').upper()})"
    if suffix == ".md":
        return path.read_text().splitlines()[0].lstrip("# ")
    return path.name.lower()


def describe_suite(folder: Path) -> str:
    """One line on a suite: its problems, systems and obstacles."""
    records = [record for p in sorted(folder.glob("*.json")) for record in _records(p)]
    return _records_line(records)


def _records(path: Path) -> list[dict]:
    text = path.read_text()
    if path.suffix == ".jsonl":
        return [json.loads(line) for line in text.splitlines() if line.strip()]
    return [json.loads(text)]


def _records_line(records: list[dict]) -> str:
    """"car, 3 obstacles" for one record; "6 problems: car, needle, 0-8 obstacles" for
    several."""
    systems = sorted({_system(r) for r in records})
    scenes = [(r.get("scene") or {}).get("obstacles", ()) for r in records]
    counts = sorted({len(obstacles) for obstacles in scenes})
    low, high = counts[0], counts[-1]
    obstacles = ("no obstacles" if high == 0 else
                 f"{low} obstacle{'s' * (low != 1)}" if low == high else
                 f"{low}-{high} obstacles")
    if any(o.get("type") == "mesh" for obstacles in scenes for o in obstacles):
        obstacles += " (meshes)"
    head = f"{len(records)} problems: " if len(records) > 1 else ""
    return f"{head}{', '.join(systems)}, {obstacles}"


def _system(record: dict) -> str:
    for holder in (record, record.get("trajectory") or {}, record.get("plan") or {}):
        if isinstance(holder.get("system"), str):
            return holder["system"]
    return "?"


def copy(target, force=False, folder: Path = EXAMPLES) -> Path:
    """The whole examples folder (suites included) copied into ``target``, a new or empty
    folder (``force``: one that holds files, those of the same names replaced).  Problem
    files name their meshes and modules relative to themselves, so the copy runs as it is."""
    target = check_output_folder(target, force, "--copy")
    try:
        shutil.copytree(folder, target, ignore=IGNORED, dirs_exist_ok=True)
    except (OSError, shutil.Error) as err:
        raise InputError("--copy", f"cannot copy the examples into {target}: {err}") from None
    return target

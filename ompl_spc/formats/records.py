"""Problem files in: one JSON record, or JSON Lines (one record a line)."""

from __future__ import annotations

import json
import os
from pathlib import Path

from ..core import checks
from ..core.errors import InputError


def read_json_records(path):
    """Problems from a JSON file, one per line from a ``.jsonl`` file, or the planning problem
    of an OMPL.app ``.cfg`` (``cfg``): (records, is_lines).

    In JSON Lines a line that is not JSON becomes an ``InputError`` in its place, so the
    other lines still get their results in order; blank lines are skipped.  Mesh files
    named relative to the problem file are made relative to the current folder
    (``resolve_files``).
    """
    path = Path(path)
    if path.suffix == ".cfg":  # an OMPL.app problem configuration
        from .cfg import cfg_problem

        return [cfg_problem(path)], False
    try:
        text = path.read_text()
    except IsADirectoryError:
        raise InputError("", f"{path} is a folder, not a problem file") from None
    except (OSError, UnicodeDecodeError) as err:
        reason = getattr(err, "strerror", None) or "not a text file"
        raise InputError("", f"cannot read {path}: {reason}") from None
    if path.suffix == ".jsonl":
        records = []
        for line in text.splitlines():
            if line.strip():
                try:
                    records.append(resolve_files(_loads(line), path.parent))
                except InputError as err:
                    records.append(err)
        if not records:
            raise InputError("", f"{path} holds no problems (an empty JSON Lines file)")
        return records, True
    return [resolve_files(_loads(text), path.parent)], False


def _loads(text):
    try:
        return json.loads(text)
    except json.JSONDecodeError as err:
        raise InputError("", f"invalid JSON ({err.msg} at line {err.lineno} column "
                         f"{err.colno})") from None
    except RecursionError:
        raise InputError("", "invalid JSON (nested too deeply)") from None


def one_record(source) -> dict:
    """A problem given as a dict, or the one problem of a JSON (or JSON Lines) file named by
    a path; anything else is refused naming what it is."""
    if isinstance(source, (str, os.PathLike)):
        records, _ = read_json_records(source)
        if len(records) != 1:
            raise InputError("", f"{source}: expected one problem, found {len(records)}")
        source = records[0]
        if isinstance(source, InputError):
            raise source
    return checks.require_object(source, "")


def resolve_files(record, folder):
    """``record`` (a problem's JSON) with the relative mesh ``file``s of its scene made
    relative to ``folder`` (the problem file's): what a problem file means by them."""
    scene = record.get("scene") if isinstance(record, dict) else None
    if not isinstance(scene, dict):
        return record
    robot = scene.get("robot")
    shapes = [*(robot if isinstance(robot, list) else [robot]),
              *(scene.get("obstacles") if isinstance(scene.get("obstacles"), list) else [])]
    if not any(_relative_mesh(s) for s in shapes):
        return record

    def resolved(shape):
        if not _relative_mesh(shape):
            return shape
        return {**shape, "file": os.path.normpath(Path(folder) / shape["file"])}

    scene = dict(scene)
    if "robot" in scene:
        scene["robot"] = [resolved(s) for s in robot] if isinstance(robot, list) \
            else resolved(robot)
    if isinstance(scene.get("obstacles"), list):
        scene["obstacles"] = [resolved(s) for s in scene["obstacles"]]
    return {**record, "scene": scene}


def _relative_mesh(shape) -> bool:
    return isinstance(shape, dict) and shape.get("type") == "mesh" and \
        isinstance(shape.get("file"), str) and not Path(shape["file"]).is_absolute()

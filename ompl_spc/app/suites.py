"""Built-in benchmark suites: a few seeded problem files each, shipped in
``examples/suites/NAME/`` (``python examples/make_examples.py`` writes them; ``ompl-spc
examples`` describes each from its files)."""

from __future__ import annotations

import json
from pathlib import Path

from ..core.errors import InputError
from . import shipped

SUITES = shipped.folder("examples") / "suites"


def names() -> list[str]:
    return sorted(p.name for p in SUITES.iterdir() if p.is_dir()) if SUITES.is_dir() else []


def problems(source: str, option="problem") -> list[tuple[str, dict]]:
    """(name, problem JSON) pairs of a suite name, a problem file or a JSON Lines file."""
    from ..formats.records import read_json_records, resolve_files

    folder = SUITES / source
    if folder.is_dir() and not Path(source).exists():
        return [(p.stem, resolve_files(json.loads(p.read_text()), folder))
                for p in sorted(folder.glob("*.json"))]
    path = Path(source)
    if not path.exists():
        raise InputError(option, f"{source!r} is neither a problem file nor a suite ("
                         f"{', '.join(names())})")
    records, is_lines = read_json_records(path)
    out = []
    for i, record in enumerate(records, 1):
        if isinstance(record, InputError):
            raise InputError(option, f"{path}: line {i}: {record}")
        out.append((f"{path.stem}-{i}" if is_lines else path.stem, record))
    return out

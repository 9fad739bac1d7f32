"""OMPL's benchmark log format: runs recorded one by one, merged into one experiment per
problem, and the SQLite database that OMPL's own ``readBenchmarkLog`` makes of the logs.

A log is a header (version, experiment, its properties, the setup, the time and memory
limits, "N runs per planner", the enums, "P planners") and one block per planner: its
name, its common properties, its run property names ("name TYPE"), "R runs", one line of
"; "-separated values a run, optional progress data and a ".".  Runs recorded in separate
processes (each in its own one-run ``Benchmark``) are joined here per planner, by
property name: a property one run lacks is left empty.  Progress data is "K progress
properties for each run", their names, "R runs" and a line per run of samples, each
"v1,...,vK," and ended by ";" (what ``readBenchmarkLog`` reads into the ``progress``
table); a Python planner cannot register progress properties with OMPL's ``Benchmark``,
so ours are written in (``with_progress``), and kept per run when logs are merged (a run
without them gets an empty series).
"""

from __future__ import annotations

import contextlib
import io
import json
import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from .files import atomic_path


@dataclass
class PlannerBlock:
    name: str
    common: list[str]
    properties: list[str]  # "name TYPE"
    runs: list[dict]  # property -> value text
    progress: list[str] = field(default_factory=list)  # the progress section, verbatim

    def text(self) -> str:
        lines = [self.name, f"{len(self.common)} common properties", *self.common,
                 f"{len(self.properties)} properties for each run", *self.properties,
                 f"{len(self.runs)} runs"]
        lines += ["".join(f"{run.get(p, '')}; " for p in self.properties) for run in self.runs]
        return "\n".join(lines + self.progress + ["."]) + "\n"


@dataclass
class Log:
    header: list[str]  # up to, not including, "P planners"
    planners: list[PlannerBlock]

    def text(self) -> str:
        return "\n".join([*self.header, f"{len(self.planners)} planners"]) + "\n" + \
            "".join(p.text() for p in self.planners)


def with_progress(text: str, names, rows) -> str:
    """A one-run log with progress data for its planner: property ``names`` ("time REAL",
    "best cost REAL") and ``rows`` of values (inf written as OMPL writes it)."""
    log = parse(text)
    series = "".join("".join(f"{_value(v)}," for v in row) + ";" for row in rows)
    for block in log.planners:
        block.progress = [f"{len(names)} progress properties for each run", *names,
                          f"{len(block.runs)} runs", *[series] * len(block.runs)]
    return log.text()


def _value(value) -> str:
    return "inf" if value == float("inf") else repr(float(value))


def _progress(lines):
    """(property names, one series line a run) of a block's progress section."""
    if not lines:
        return [], []
    count = int(lines[0].split()[0])
    return lines[1:1 + count], lines[2 + count:]


def parse(text: str) -> Log:
    lines = text.split("\n")
    at = next(i for i, line in enumerate(lines)
              if re.fullmatch(r"\d+ planners", line) and _outside_blocks(lines, i))
    header, rest = lines[:at], lines[at:]
    count = int(rest[0].split()[0])
    pos, planners = 1, []
    for _ in range(count):
        name = rest[pos]
        pos += 1
        common, pos = _counted(rest, pos)
        properties, pos = _counted(rest, pos)
        runs_count = int(rest[pos].split()[0])
        runs = []
        for line in rest[pos + 1:pos + 1 + runs_count]:
            values = line.split("; ")[:-1]
            runs.append(dict(zip(properties, values)))
        pos += 1 + runs_count
        progress = []
        while rest[pos].strip() != ".":
            progress.append(rest[pos])
            pos += 1
        pos += 1
        planners.append(PlannerBlock(name, common, properties, runs, progress))
    return Log(header, planners)


def _outside_blocks(lines, index):
    """True if line ``index`` is not inside a <<<| ... |>>> block."""
    depth = 0
    for line in lines[:index]:
        if line.startswith("<<<|"):
            depth += 1
        elif line.startswith("|>>>"):
            depth -= 1
    return depth == 0


def _counted(lines, pos):
    count = int(lines[pos].split()[0])
    return lines[pos + 1:pos + 1 + count], pos + 1 + count


def merge(texts: list[str]) -> str:
    """One experiment from the logs of runs of one problem: planners in the order they first
    appear, their runs in the order given, "runs per planner" and the total time updated."""
    out = io.StringIO()
    _merge(texts, out.write)
    return out.getvalue()


def merge_file(spool, path) -> Path:
    """``merge`` of the logs in ``spool`` (one JSON string a line), written atomically to
    ``path`` without holding more than one log in memory."""
    def texts():
        with open(spool) as lines:
            for line in lines:
                yield json.loads(line)

    with atomic_path(path) as temporary, open(temporary, "w") as out:
        _merge(texts(), out.write)
    return Path(path)


def _merge(texts, write):
    """One pass over ``texts``: the header and the planners' names, common and run property
    names are collected, each run parked in its planner's temporary file; then the log is
    written, each run with every property any run of its planner has."""
    header, total, blocks, parked = None, 0.0, {}, {}
    with contextlib.ExitStack() as stack:
        for text in texts:
            log = parse(text)
            header = log.header if header is None else header
            for line in log.header:
                if line.endswith("seconds spent to collect the data"):
                    total += float(line.split()[0])
            for block in log.planners:
                if block.name not in blocks:
                    blocks[block.name] = PlannerBlock(block.name, block.common, [], [], [])
                    parked[block.name] = stack.enter_context(tempfile.TemporaryFile("w+"))
                merged = blocks[block.name]
                merged.properties = sorted(set(merged.properties) | set(block.properties))
                names, series = _progress(block.progress)
                merged.progress = merged.progress or names  # the names, once known
                for k, run in enumerate(block.runs):
                    line = series[k] if k < len(series) else ""
                    parked[block.name].write(json.dumps([run, line]) + "\n")
                    merged.runs.append(None)  # counted only
        runs = max((len(b.runs) for b in blocks.values()), default=0)
        for line in header or []:
            if line.endswith("runs per planner"):
                line = f"{runs} runs per planner"
            elif line.endswith("seconds spent to collect the data"):
                line = f"{total:g} seconds spent to collect the data"
            write(line + "\n")
        write(f"{len(blocks)} planners\n")
        for name, block in blocks.items():
            write("\n".join([name, f"{len(block.common)} common properties", *block.common,
                             f"{len(block.properties)} properties for each run",
                             *block.properties, f"{len(block.runs)} runs"]) + "\n")
            runs_file = parked[name]
            runs_file.seek(0)
            for line in runs_file:
                run, _ = json.loads(line)
                write("".join(f"{run.get(p, '')}; " for p in block.properties) + "\n")
            if block.progress:
                write("\n".join([f"{len(block.progress)} progress properties for each run",
                                 *block.progress, f"{len(block.runs)} runs"]) + "\n")
                runs_file.seek(0)
                for line in runs_file:
                    _, series = json.loads(line)
                    write(series + "\n")
            write(".\n")


def write_database(db_path, log_paths):
    """OMPL's ``readBenchmarkLog`` (and ``computeViews``, for Planner Arena) on the logs, into
    a new database that replaces ``db_path`` whole."""
    from ompl import tools as ot

    db_path = Path(db_path)
    with atomic_path(db_path) as temporary:
        Path(temporary).unlink()  # readBenchmarkLog appends to an existing file
        with contextlib.redirect_stdout(io.StringIO()):  # it prints a line per log
            ot.readBenchmarkLog(temporary, [str(p) for p in log_paths], False)
            ot.computeViews(temporary, False)
    return db_path

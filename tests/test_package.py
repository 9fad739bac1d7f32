"""The built package carries what ``ompl-spc demo``, the built-in benchmark suites and the
examples need: the sdist and the wheel made from it (``python -m build``) hold demos/ and
examples/, and the wheel installed into a fresh venv outside the repository runs a demo,
copies its examples (``ompl-spc examples --copy``) and runs one, and a one-run suite
benchmark, from an empty folder, reading nothing from the checkout."""

import json
import os
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest
from conftest import ROOT

SHIPPED = ("demos", "examples")

pytestmark = pytest.mark.slow


def shipped_files():
    """demos/ and examples/ of the checkout, as paths relative to its top."""
    return sorted(str(p.relative_to(ROOT)) for name in SHIPPED for p in (ROOT / name).rglob("*")
                  if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc")


def run(command, **kwargs):
    proc = subprocess.run([str(c) for c in command], capture_output=True, text=True,
                          timeout=900, **kwargs)
    assert proc.returncode == 0, f"{command}: exit {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    return proc


@pytest.fixture(scope="module")
def dist(tmp_path_factory):
    """The sdist, and the wheel built from it (what a package index would serve)."""
    out = tmp_path_factory.mktemp("dist")
    run([sys.executable, "-m", "build", "--outdir", out, ROOT])
    (sdist,), (wheel,) = out.glob("*.tar.gz"), out.glob("*.whl")
    return sdist, wheel


def test_sdist_and_wheel_carry_the_demos_and_examples(dist):
    sdist, wheel = dist
    expected = shipped_files()
    assert any(p.startswith("examples/suites/fig10/") for p in expected)
    with tarfile.open(sdist) as tar:
        in_sdist = {name.split("/", 1)[1] for name in tar.getnames() if "/" in name}
    assert set(expected) <= in_sdist
    with zipfile.ZipFile(wheel) as archive:
        in_wheel = set(archive.namelist())
    assert {f"ompl_spc/_data/{p}" for p in expected} <= in_wheel


def test_installed_wheel_runs_a_demo_and_a_suite_benchmark(dist, tmp_path):
    _, wheel = dist
    venv = tmp_path / "venv"
    run([sys.executable, "-m", "venv", venv])
    bin_dir = venv / "bin"
    run([bin_dir / "python", "-m", "pip", "install", "-q", wheel])
    empty = tmp_path / "empty"
    empty.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["MPLBACKEND"] = "Agg"

    where = run([bin_dir / "python", "-c", "from ompl_spc.app import demos, suites; "
                 "print(demos.DEMOS); print(suites.SUITES)"], cwd=empty, env=env)
    for folder in where.stdout.split():
        assert Path(folder).is_dir() and Path(folder).is_relative_to(venv.resolve()), folder

    demo = run([bin_dir / "ompl-spc", "demo", "car-correction"], cwd=empty, env=env)
    assert "Traceback" not in demo.stderr
    figure = empty / "figures" / "car-correction.png"
    assert figure.stat().st_size > 10_000 and str(figure.relative_to(empty)) in demo.stdout

    listed = run([bin_dir / "ompl-spc", "examples"], cwd=empty, env=env)
    assert str(venv.resolve()) in listed.stdout.splitlines()[0]  # the wheel's own copy
    run([bin_dir / "ompl-spc", "examples", "--copy", "mine"], cwd=empty, env=env)
    run([bin_dir / "ompl-spc", "correct", "mine/correct_car.json", "-o", "fixed.json"],
        cwd=empty, env=env)
    assert json.loads((empty / "fixed.json").read_text())["success"]

    out = tmp_path / "bench"
    run([bin_dir / "ompl-spc", "benchmark", "fig10", "--runs", "1", "--time", "2", "--out", out],
        cwd=empty, env=env)
    problems = sorted(p.stem for p in (ROOT / "examples" / "suites" / "fig10").glob("*.json"))
    assert sorted(p.stem for p in out.glob("*.log")) == problems
    records = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]
    assert sorted({r["problem_name"] for r in records}) == problems
    for name in ("benchmark.db", "summary.md", "planners.png"):
        assert (out / name).stat().st_size > 0, name

"""Every script in demos/ runs from an empty folder, prints what it found and saves its
figures there; ``ompl-spc demo`` runs the same scripts."""

import re
from pathlib import Path

import pytest
from conftest import ROOT, python

from ompl_spc.app.cli import main
from ompl_spc.app.demos import DEMOS, names

SCRIPTS = sorted(DEMOS.glob("*.py"))


def test_every_demo_is_a_command():
    assert names() == sorted(p.stem.replace("_", "-") for p in SCRIPTS)
    assert len(SCRIPTS) >= 6


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_demo_script_runs_from_an_empty_folder(tmp_path, script):
    proc = python(script, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    figures = sorted(p for p in tmp_path.iterdir() if p.suffix in (".png", ".gif"))
    assert figures and all(p.stat().st_size > 10_000 for p in figures)
    assert f"figure saved to {figures[0].name}" in proc.stdout or "figures saved" in proc.stdout
    assert len(proc.stdout.splitlines()) >= 2  # what it does, what it found


def test_demo_command_writes_the_named_file(tmp_path, capsys):
    out = tmp_path / "sub" / "fig.svg"
    assert main(["demo", "car-correction", "-o", str(out)]) == 0
    assert out.stat().st_size > 10_000 and out.read_text().startswith("<?xml")
    printed = capsys.readouterr().out
    assert printed.count("reached, error") == 1  # the result once, not again by the command
    assert printed.count(f"figure saved to {out}") == 1


def test_an_attitude_reports_its_angle_not_a_position(tmp_path, capsys):
    assert main(["demo", "spacecraft-attitude", "-o", str(tmp_path / "a.png")]) == 0
    found = [line for line in capsys.readouterr().out.splitlines() if "reached" in line]
    assert len(found) == 1 and re.search(r"error [-+.e\d]+ rad, ", found[0]), found


def test_a_correction_the_free_stage_solved_says_so(tmp_path, capsys):
    assert main(["demo", "car-obstacles", "-o", str(tmp_path / "c.png")]) == 0
    printed = capsys.readouterr().out
    assert "(free stage)" in printed and "Algorithm 2 was not needed" in printed


def test_demo_command_refuses_an_unknown_format(tmp_path, capsys):
    assert main(["demo", "car-correction", "-o", str(tmp_path / "out.xyz")]) == 2
    err = capsys.readouterr().err
    assert "'xyz'" in err and "png" in err and err.count("\n") == 1
    assert not list(tmp_path.iterdir())


def test_paths_in_demos_are_relative():
    for script in SCRIPTS:
        text = script.read_text()
        assert str(ROOT.parent) not in text and "../shared" not in text
    assert Path(DEMOS).name == "demos"

"""The README's set-up commands are the ones CI runs, its Python examples (and the user
guide's) run as they are, its commands write only where git ignores, it stays a short read
that links what it leaves out, and it names no file outside the repository."""

import re

import pytest
from conftest import ROOT, python

README = ROOT.joinpath("README.md").read_text()
GUIDE = ROOT.joinpath("docs", "guide.md").read_text()
PYTHON_BLOCKS = [b.split("```")[0] for text in (README, GUIDE)
                 for b in text.split("```python\n")[1:]]
BASH_LINES = [line.split("#")[0].strip() for b in README.split("```bash\n")[3:]
              for line in b.split("```")[0].splitlines()]


def block(containing: str) -> str:
    """The README's (or the user guide's) Python example that contains ``containing``."""
    found = [b for b in PYTHON_BLOCKS if containing in b]
    assert len(found) == 1, f"{len(found)} README examples contain {containing!r}"
    return found[0]


def test_ci_runs_the_readme_test_command():
    ci = ROOT.joinpath(".ci", "run").read_text()
    blocks = [b.split("```")[0].strip() for b in README.split("```bash\n")[1:3]]
    demo, tests = blocks
    assert "ompl-spc demo" in demo
    assert tests in ci.splitlines()


@pytest.mark.parametrize("seed", [3, pytest.param(7, marks=pytest.mark.slow)])  # planner runs
def test_ompl_example_runs_without_a_traceback(seed):
    code = block("RRT-Correct:").replace("ou.RNG.setSeed(1)", f"ou.RNG.setSeed({seed})")
    assert code != block("RRT-Correct:")
    proc = python("-c", code, cwd=ROOT)
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    assert "RRT-Correct: exact" in proc.stdout
    assert "final goal error" in proc.stdout


def test_correction_example_runs():
    proc = python("-c", block("load_correction_problem"), cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("True 0 reached the goal")


def test_docs_name_only_files_of_the_repository():
    for path in [ROOT / "README.md", *ROOT.joinpath("docs").glob("*.md")]:
        text = path.read_text()
        assert "../shared" not in text and "SPEC.md" not in text
        assert not re.search(r"/(work|root|tmp)/", text), path
        for name in re.findall(r"`((?:examples|demos|docs|benchmarks)/[\w./-]+)`", text):
            assert (ROOT / name).exists(), f"{path.name} names {name}, which is missing"


def test_examples_for_every_command():
    examples = {p.name for p in ROOT.joinpath("examples").iterdir()}
    assert len([n for n in examples if n.endswith((".json", ".jsonl"))]) >= 4
    for command in ("simulate", "correct", "plan", "track"):
        assert any(n.startswith(command) for n in examples), command


def test_tracking_example_runs():
    proc = python("-c", block("Tracker(problem"), cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    error = float(proc.stdout.split("position error")[1])
    assert error < 0.1 and "corrections 0" not in proc.stdout


def test_adding_a_system_example_runs():
    proc = python("-c", block("register_system"), cwd=ROOT)
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    assert "boat: exact" in proc.stdout and "leaked" not in proc.stderr


def test_readme_commands_use_the_venv_and_write_where_git_ignores():
    ignored = [line.strip("/") for line in ROOT.joinpath(".gitignore").read_text().split()
               if line.endswith("/")]
    commands = [line for line in BASH_LINES if line]
    assert len(commands) >= 8 and "source .venv/bin/activate" in commands
    for line in commands:
        assert line.startswith(("ompl-spc ", "source .venv/bin/activate")), line
        words = line.split()
        for option in ("-o", "--copy"):
            if option in words:
                target = words[words.index(option) + 1]
                assert target.split("/")[0] in ignored, line


def test_readme_is_short_and_links_pages_that_exist():
    assert len(README.splitlines()) <= 250
    links = re.findall(r"\]\((docs/[\w./-]+)(?:#[\w-]+)?\)", README)
    pages = {link for link in links if link.endswith(".md")}
    assert {"docs/guide.md", "docs/formats.md", "docs/systems.md", "docs/benchmarks.md",
            "docs/design.md"} <= pages
    for link in links:
        assert (ROOT / link).exists(), link

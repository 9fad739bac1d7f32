"""The demos solve their problems and save their figures."""

import pytest

from ompl_spc.cli import main


@pytest.mark.parametrize("name", ["car-correction", "needle-correction", "car-obstacles",
                                  "needle-obstacles"])
def test_demo_saves_a_figure(tmp_path, name, capsys):
    out = tmp_path / f"{name}.png"
    assert main(["demo", name, "-o", str(out)]) == 0
    assert out.stat().st_size > 10_000
    assert "figure saved" in capsys.readouterr().out

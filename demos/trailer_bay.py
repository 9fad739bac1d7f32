"""A car with a trailer (``examples/custom_system/vehicles.py``, SPEC section 6) backs its
trailer into a bay: the plan it follows would leave it 0.17 m and 3 degrees off the bay's
pose, and SPC moves the end of the plan exactly there, both rigid parts (the car's box and
the trailer's, placed by the hitch angle) collision checked along the whole path.

The hitch angle beta is a base variable with its own dynamics (beta' = v tan(steer) / L -
v sin(beta) / D): the general form, where a piece is changed along a direction of its
controls and duration that keeps its end hitch angle, so the rest of the path follows by
one group product.  The plan backs up at 0.1 m/s with a steering law that holds the hitch
angle (backing a trailer is unstable).

    python demos/trailer_bay.py         # saves trailer_bay.png in the current folder
"""

import json
import sys
from pathlib import Path

import ompl_spc
from ompl_spc.app import figures

CUSTOM = Path(__file__).resolve().parents[1] / "examples" / "custom_system"
SAFETY = 600.0  # s: the correction's work budget decides, this is only a safety net
EXAMPLE = CUSTOM / "correct_trailer_bay.json"


def main(output="trailer_bay.png"):
    sys.path.insert(0, str(CUSTOM))  # "system": "vehicles:car_trailer"
    problem = ompl_spc.load_correction_problem(EXAMPLE)
    shapes = json.loads(EXAMPLE.read_text())["scene"]["robot"]
    start_error = problem.goal.errors(problem.trajectory.final_fibre, None)
    print(f"car and trailer: a {problem.trajectory.duration:.0f} s plan backing into a bay "
          f"ends {start_error.position:.2f} m off the bay's pose; correcting ...")
    result = ompl_spc.correct(problem.trajectory, problem.goal, problem.tolerance,
                              scene=problem.scene, time_limit=SAFETY)
    print(f"car and trailer: {figures.summary(result)}")
    fig = figures.correction_figure(problem, result, name="car and trailer")
    if result.success:
        figures.draw_robot_along(fig.axes[0], result.trajectory, shapes, count=6,
                                 label="car and trailer")
    saved = figures.save(fig, output)
    print(f"figure saved to {saved}")
    return {"success": result.success, "message": figures.summary(result), "figures": [saved]}


if __name__ == "__main__":
    sys.exit(0 if main()["success"] else 1)

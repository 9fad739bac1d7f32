"""A car with a trailer (SPEC section 6; ``examples/custom_system/vehicles.py``) backs its
trailer into a bay among boxes: RRT-Correct plans in OMPL's ``SimpleSetup``, both rigid
parts (the car's box and the trailer's, placed by the hitch angle) collision checked.

The hitch angle beta is a base variable with its own dynamics (beta' = v tan(steer) / L -
v sin(beta) / D), limited to 45 degrees: a state constraint along the whole path.  The
figure shows the search (paths of all nodes), the solution and the robot's two boxes along
it.

    python demos/trailer_bay.py         # saves trailer_bay.png in the current folder
"""

import json
import sys
from pathlib import Path

from ompl import util as ou

import ompl_spc
from ompl_spc.app import figures

CUSTOM = Path(__file__).resolve().parents[1] / "examples" / "custom_system"
EXAMPLE = CUSTOM / "plan_trailer.json"
SEED = 1
ITERATIONS, TIME = 60, 600.0  # the work bound; the time is only a safety net


def load():
    """(problem, the robot's shapes as the file gives them, a note): the file's robot is
    the list [car box, trailer box]; a scene that does not yet take a list of shapes
    (SPEC section 6) gets the car's box alone, and the note says so."""
    data = json.loads(EXAMPLE.read_text())
    shapes = data["scene"]["robot"]
    try:
        return ompl_spc.load_problem(data), shapes, ""
    except ompl_spc.InputError as err:
        if "scene.robot" not in str(err):
            raise
    data["scene"]["robot"] = {key: value for key, value in shapes[0].items()
                              if key != "offset"}
    return (ompl_spc.load_problem(data), shapes,
            " (this ompl-spc refuses a robot of several shapes: only the car's box, centred "
            "on its rear axle, was collision checked)")


def main(output="trailer_bay.png"):
    sys.path.insert(0, str(CUSTOM))  # "system": "vehicles:car_trailer"
    ou.RNG.setSeed(SEED)  # before any planner exists: the run is repeatable
    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    problem, shapes, note = load()
    ss = problem.simple_setup()
    planner = ompl_spc.RRTCorrect(ss.getSpaceInformation(), max_iterations=ITERATIONS)
    ss.setPlanner(planner)
    print(f"RRT-Correct: a car and its trailer ({problem.system.parts} parts) backing into "
          f"a bay among {len(problem.scene.obstacles)} boxes, up to {ITERATIONS} "
          "iterations ...")
    ss.solve(TIME)
    path = ompl_spc.path_to_trajectory(problem.system, ss.getSolutionPath())
    check = problem.check(path)  # re-integrated and collision-checked, not OMPL's word
    message = (f"{'exact' if check.exact else 'approximate'} solution, goal error "
               f"{check.errors.worst:.1e}, {len(planner.nodes)} nodes in "
               f"{planner.iterations} iterations, {path.n_pieces} pieces, "
               f"{path.duration:.1f} s")
    print(f"RRT-Correct: {message}{note}")
    fig = figures.tree_figure(problem, planner.nodes, planner.parents, path,
                              title="RRT-Correct: a car backs its trailer into a bay",
                              details=[message])
    figures.draw_robot_along(fig.axes[0], path, shapes, count=10, label="car and trailer")
    saved = figures.save(fig, output, dpi=110)
    print(f"figure saved to {saved}")
    return {"success": check.exact, "message": message, "figures": [saved]}


if __name__ == "__main__":
    sys.exit(0 if main()["success"] else 1)

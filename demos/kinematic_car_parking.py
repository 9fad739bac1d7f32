"""OMPL.app's kinematic car (SPEC section 6: first order, controls speed and steering
angle, no base) parallel parks between two parked cars by a curb: RRT-Correct plans in
OMPL's ``SimpleSetup`` and SPC reaches the parking pose exactly.

Its speed and steering enter the twist directly, so a piece is changed by a
base-preserving deformation of its controls and duration rather than by a stretch.

    python demos/kinematic_car_parking.py   # saves kinematic_car_parking.png here
"""

import sys
from pathlib import Path

from ompl import util as ou

import ompl_spc
from ompl_spc.app import figures

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "custom_system" / \
    "plan_parking.json"
SEED = 1
ITERATIONS, TIME = 300, 600.0  # the work bound; the time is only a safety net


def main(output="kinematic_car_parking.png"):
    ou.RNG.setSeed(SEED)  # before any planner exists: the run is repeatable
    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    problem = ompl_spc.load_problem(EXAMPLE)
    ss = problem.simple_setup()
    planner = ompl_spc.RRTCorrect(ss.getSpaceInformation(), max_iterations=ITERATIONS)
    ss.setPlanner(planner)
    print(f"RRT-Correct: a kinematic car parallel parking among "
          f"{len(problem.scene.obstacles)} boxes, up to {ITERATIONS} iterations ...")
    ss.solve(TIME)
    path = ompl_spc.path_to_trajectory(problem.system, ss.getSolutionPath())
    check = problem.check(path)  # re-integrated and collision-checked, not OMPL's word
    message = (f"{'exact' if check.exact else 'approximate'} solution, goal error "
               f"{check.errors.worst:.1e}, {len(planner.nodes)} nodes in "
               f"{planner.iterations} iterations, {path.n_pieces} pieces")
    print(f"RRT-Correct: {message}")
    fig = figures.tree_figure(problem, planner.nodes, planner.parents, path,
                              title="RRT-Correct: a kinematic car parallel parks",
                              details=[message])
    figures.draw_robot_along(fig.axes[0], path, problem.scene.robot, count=8, label="car")
    saved = figures.save(fig, output, dpi=110)
    print(f"figure saved to {saved}")
    return {"success": check.exact, "message": message, "figures": [saved]}


if __name__ == "__main__":
    sys.exit(0 if main()["success"] else 1)

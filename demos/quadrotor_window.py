"""A planar quadrotor (``examples/custom_system/vehicles.py``: fibre R2, its position in
the x-z plane; base pitch, velocity and pitch rate; controls the two thrusts, gravity a
drift) flies through a window in a wall: RRT-Correct plans in OMPL's ``SimpleSetup`` and
SPC reaches the goal point exactly.

    python demos/quadrotor_window.py        # saves quadrotor_window.png here
"""

import sys
from pathlib import Path

from ompl import util as ou

import ompl_spc
from ompl_spc.app import figures

CUSTOM = Path(__file__).resolve().parents[1] / "examples" / "custom_system"
EXAMPLE = CUSTOM / "plan_quadrotor.json"
SEED = 1
ITERATIONS, TIME = 300, 600.0  # the work bound; the time is only a safety net


def main(output="quadrotor_window.png"):
    sys.path.insert(0, str(CUSTOM))  # "system": "vehicles:planar_quadrotor"
    ou.RNG.setSeed(SEED)  # before any planner exists: the run is repeatable
    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    problem = ompl_spc.load_problem(EXAMPLE)
    ss = problem.simple_setup()
    planner = ompl_spc.RRTCorrect(ss.getSpaceInformation(), max_iterations=ITERATIONS)
    ss.setPlanner(planner)
    print(f"RRT-Correct: a planar quadrotor through a window, up to {ITERATIONS} "
          "iterations ...")
    ss.solve(TIME)
    path = ompl_spc.path_to_trajectory(problem.system, ss.getSolutionPath())
    check = problem.check(path)  # re-integrated and collision-checked, not OMPL's word
    message = (f"{'exact' if check.exact else 'approximate'} solution, goal error "
               f"{check.errors.worst:.1e}, {len(planner.nodes)} nodes in "
               f"{planner.iterations} iterations, {path.n_pieces} pieces")
    print(f"RRT-Correct: {message}")
    fig = figures.tree_figure(problem, planner.nodes, planner.parents, path,
                              title="RRT-Correct: a planar quadrotor through a window",
                              details=[message])
    for ax in fig.axes:
        ax.set_ylabel("z [m]")
    figures.draw_bodies(fig.axes[0], path, half_length=0.2, label="quadrotor (pitch)")
    saved = figures.save(fig, output, dpi=110)
    print(f"figure saved to {saved}")
    return {"success": check.exact, "message": message, "figures": [saved]}


if __name__ == "__main__":
    sys.exit(0 if main()["success"] else 1)

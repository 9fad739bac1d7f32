"""A world from meshes: OMPL.app's dynamic car out of a bug trap, planned with RRT-Correct.

The problem is an OMPL.app configuration (``examples/meshes/bugtrap_dynamic_car.cfg``):
the world and the robot are COLLADA meshes (written by ``examples/meshes/make_meshes.py``),
read as OMPL.app reads them (Z_UP turned to Y_UP, the robot centred on the mean of its
vertices).  The car (speed and steering angle as its base, their rates as controls) starts
at rest inside the trap and must stop, exactly, outside it.  The figure shows the mesh
world from above, RRT-Correct's tree and the exact path.

    python demos/bugtrap_mesh.py        # saves bugtrap_mesh.png in the current folder
"""

import sys
from pathlib import Path

from ompl import util as ou

import ompl_spc
from ompl_spc.app import figures

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "meshes" / \
    "bugtrap_dynamic_car.cfg"
SEED = 1
ITERATIONS, TIME = 300, 600.0  # the work bound (seed 1 needs 39); the time is a safety net


def main(output="bugtrap_mesh.png"):
    ou.RNG.setSeed(SEED)  # before any planner exists: the run is repeatable
    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    problem = ompl_spc.load_problem(EXAMPLE)
    ss = problem.simple_setup()
    planner = ompl_spc.RRTCorrect(ss.getSpaceInformation(), max_iterations=ITERATIONS)
    ss.setPlanner(planner)
    print(f"RRT-Correct: a dynamic car out of a bug trap (meshes), up to {ITERATIONS} "
          "iterations ...")
    ss.solve(TIME)
    path = ompl_spc.path_to_trajectory(problem.system, ss.getSolutionPath())
    check = problem.check(path)  # re-integrated and collision-checked, not OMPL's word
    free = "collision free" if check.collision_free else "collides"
    message = (f"{'exact' if check.exact else 'not exact'}: goal error "
               f"{check.errors.worst:.1e}, {free}, {path.duration:.1f} s of driving, "
               f"{len(planner.nodes)} nodes")
    print(f"RRT-Correct: {message}")
    fig = figures.tree_figure(problem, planner.nodes, planner.parents, path,
                              title="RRT-Correct: a dynamic car out of a mesh bug trap",
                              details=[message])
    saved = figures.save(fig, output, dpi=110)
    print(f"figure saved to {saved}")
    return {"success": check.exact, "message": message, "figures": [saved]}


if __name__ == "__main__":
    sys.exit(0 if main()["success"] else 1)

"""An aircraft among spheres: RRT-Correct plans an exact path, a gust pushes the aircraft
off it, and SPC with obstacles corrects the rest of the plan back to the goal exactly.

The aircraft is a system defined outside the package (``examples/custom_system/
mymodels.py``: group SE(3), base = speed, pitch rate and yaw rate).

    python demos/aircraft.py    # saves aircraft.png here
"""

import sys
from pathlib import Path

import numpy as np
from ompl import util as ou

import ompl_spc
from ompl_spc.app import figures
from ompl_spc.formats import CorrectionProblem

HERE = Path(__file__).resolve().parents[1] / "examples" / "custom_system"
sys.path.insert(0, str(HERE))  # where mymodels lives ("system": "mymodels:aircraft")
ITERATIONS, TIME = 300, 600.0  # the work bound (seed 3 needs 30); the time is a safety net
GUST = np.array([0.0, 0.25, -0.15, 0.03, 0.0, 0.06])  # a body twist: 0.3 m off, 4 degrees


def main(output="aircraft.png"):
    ou.RNG.setSeed(3)
    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    problem = ompl_spc.load_problem(HERE / "plan_aircraft.json")
    ss = problem.simple_setup()
    ss.setPlanner(ompl_spc.RRTCorrect(ss.getSpaceInformation(), max_iterations=ITERATIONS))
    print(f"aircraft: planning among {len(problem.scene.obstacles)} spheres with RRT-Correct, "
          f"up to {ITERATIONS} iterations ...")
    ss.solve(TIME)
    plan = ompl_spc.path_to_trajectory(problem.system, ss.getSolutionPath())
    check = problem.check(plan)
    print(f"aircraft: RRT-Correct {'exact' if check.exact else 'not exact'}, goal error "
          f"{check.errors.worst:.1e}, {plan.duration:.1f} s of flight")
    if not check.exact:
        return {"success": False, "message": "no exact plan", "figures": []}
    pushed = plan.with_start(plan.start_fibre.compose(problem.system.group.exp(GUST)))
    goal = ompl_spc.Goal(problem.goal.fibre)
    result = ompl_spc.correct(pushed, goal, 1e-3, scene=problem.scene, original=plan)
    print(f"aircraft, after a gust: {figures.summary(result)}")
    shown = CorrectionProblem(pushed, goal, 1e-3, problem.scene, plan)
    saved = figures.save(figures.correction_figure(shown, result, "aircraft"), output)
    print(f"figure saved to {saved}")
    return {"success": result.success, "message": figures.summary(result), "figures": [saved]}


if __name__ == "__main__":
    sys.exit(0 if main()["success"] else 1)

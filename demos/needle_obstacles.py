"""Paper Fig. 9: SPC with obstacles.  A needle starts off its plan; the plan's controls from
where it is (the projected path) run into an obstacle and miss the goal.  Algorithm 2
corrects the path round the obstacle to the goal, the original plan as its reference.

    python demos/needle_obstacles.py    # saves needle_obstacles.png in the current folder
"""

import sys
from pathlib import Path

import ompl_spc
from ompl_spc.app import figures

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "correct_needle_obstacles.json"


def main(output="needle_obstacles.png"):
    problem = ompl_spc.load_correction_problem(EXAMPLE)
    hit = problem.scene.first_collision(problem.trajectory)
    print(f"needle: the projected path collides at t = {hit:.2f} s; correcting with "
          f"{len(problem.scene.obstacles)} obstacle(s) ...")
    result = ompl_spc.correct(problem.trajectory, problem.goal, problem.tolerance,
                              scene=problem.scene, original=problem.original)
    print(f"needle: {figures.summary(result)}")
    saved = figures.save(figures.correction_figure(problem, result), output)
    print(f"figure saved to {saved}")
    return {"success": result.success, "message": figures.summary(result), "figures": [saved]}


if __name__ == "__main__":
    sys.exit(0 if main()["success"] else 1)

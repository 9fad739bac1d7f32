"""Paper Fig. 1 (right): a car off its plan whose projected path hits an obstacle; the
correction uses the free space round it and still reaches the goal exactly.

    python demos/car_obstacles.py       # saves car_obstacles.png in the current folder
"""

import sys
from pathlib import Path

import ompl_spc
from ompl_spc.app import figures

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "correct_car_obstacles.json"


def main(output="car_obstacles.png"):
    problem = ompl_spc.load_correction_problem(EXAMPLE)
    hit = problem.scene.first_collision(problem.trajectory)
    print(f"car: a {problem.trajectory.duration:.0f} s plan from where the car is hits an "
          f"obstacle at t = {hit:.2f} s; correcting it with the scene ...")
    result = ompl_spc.correct(problem.trajectory, problem.goal, problem.tolerance,
                              scene=problem.scene, original=problem.original)
    print(f"car: {figures.summary(result)}")
    if result.success and result.stage == "free":  # Algorithm 2 runs only when this collides
        print("car: the correction without obstacles (Algorithm 1) already clears the "
              "obstacle, so Algorithm 2 was not needed")
    saved = figures.save(figures.correction_figure(problem, result), output)
    print(f"figure saved to {saved}")
    return {"success": result.success, "message": figures.summary(result), "figures": [saved]}


if __name__ == "__main__":
    sys.exit(0 if main()["success"] else 1)

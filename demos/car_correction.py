"""Paper Fig. 7: a car path that misses its goal, corrected by stretching a few segments.

    python demos/car_correction.py      # saves car_correction.png in the current folder
"""

import sys
from pathlib import Path

import ompl_spc
from ompl_spc.app import figures

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "correct_car.json"


def main(output="car_correction.png"):
    problem = ompl_spc.load_correction_problem(EXAMPLE)
    start_error = problem.goal.errors(problem.trajectory.final_fibre)
    print(f"car: a {problem.trajectory.n_pieces}-piece path ends {start_error.position:.2f} m "
          f"and {start_error.orientation:.2f} rad from its goal; correcting it ...")
    result = ompl_spc.correct(problem.trajectory, problem.goal, problem.tolerance)
    print(f"car: {figures.summary(result)}")
    saved = figures.save(figures.correction_figure(problem, result), output)
    print(f"figure saved to {saved}")
    return {"success": result.success, "message": figures.summary(result), "figures": [saved]}


if __name__ == "__main__":
    sys.exit(0 if main()["success"] else 1)

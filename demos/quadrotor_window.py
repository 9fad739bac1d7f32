"""A planar quadrotor (``examples/custom_system/vehicles.py``: fibre R2, its position in
the x-z plane; base pitch, velocity and pitch rate; controls the two thrusts, gravity a
drift) flies through a window in a wall on a plan of 77 thrust pieces that ends 0.17 m from
its goal; SPC moves the end there exactly, clear of the wall.

No single piece can change here without moving the rest of the path: a piece has three
parameters (two thrusts, a duration) and its end has four base values to keep.  SPC changes
windows of two pieces instead (six parameters, four equations), whose end base stays where it
was, so the rest of the path moves by one group product (SYSTEMS_NOTES "The general form").

    python demos/quadrotor_window.py        # saves quadrotor_window.png here
"""

import sys
from pathlib import Path

import ompl_spc
from ompl_spc.app import figures

CUSTOM = Path(__file__).resolve().parents[1] / "examples" / "custom_system"
SAFETY = 600.0  # s: the correction's work budget decides, this is only a safety net
EXAMPLE = CUSTOM / "correct_quadrotor_window.json"


def main(output="quadrotor_window.png"):
    sys.path.insert(0, str(CUSTOM))  # "system": "vehicles:planar_quadrotor"
    problem = ompl_spc.load_correction_problem(EXAMPLE)
    miss = problem.goal.errors(problem.trajectory.final_fibre, None).position
    print(f"quadrotor: a {problem.trajectory.n_pieces}-piece plan through the window ends "
          f"{miss:.2f} m from the goal; correcting with windows of "
          f"{problem.trajectory.system.window} pieces ...")
    result = ompl_spc.correct(problem.trajectory, problem.goal, problem.tolerance,
                              scene=problem.scene, time_limit=SAFETY)
    print(f"quadrotor: {figures.summary(result)}")
    fig = figures.correction_figure(problem, result, name="planar quadrotor")
    for ax in fig.axes:
        ax.set_ylabel("z [m]")
    if result.success:
        figures.draw_bodies(fig.axes[0], result.trajectory, half_length=0.2,
                            label="quadrotor (pitch)")
    saved = figures.save(fig, output)
    print(f"figure saved to {saved}")
    return {"success": result.success, "message": figures.summary(result), "figures": [saved]}


if __name__ == "__main__":
    sys.exit(0 if main()["success"] else 1)

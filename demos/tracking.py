"""Paper section 7, Figs. 11-13: SPC as a feedback controller for a Segway.

The robot follows its plan's speed and turn rate closed loop and its pose open loop;
every 0.5 s SPC with obstacles corrects the rest of the plan from the measured pose,
the original plan kept as the reference.  The same run open loop (no corrections) shows
what the disturbances (wheel slip, actuation noise and bias, localisation noise) do.

    python demos/tracking.py   # saves tracking.png, tracking-error.png, tracking.gif here
"""

import sys
from pathlib import Path

import ompl_spc
from ompl_spc.app import figures
from ompl_spc.bridge.tracking import TrackingOptions, track

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "track_segway.json"
SEED = 4


def main(output="tracking.png"):
    problem = ompl_spc.load_problem(EXAMPLE)
    print(f"segway: a {problem.plan.duration:.0f} s plan past {len(problem.scene.obstacles)} "
          f"obstacles, disturbed (seed {SEED}); closed loop, then open loop ...")
    closed = track(problem, seed=SEED, disturbance=problem.disturbance)
    opened = track(problem, seed=SEED, disturbance=problem.disturbance,
                   options=TrackingOptions(open_loop=True))
    message = (f"closed loop ends {closed.errors.position:.3f} m from the goal "
               f"({closed.corrections} corrections, median "
               f"{1e3 * sorted(closed.cycle_times)[len(closed.cycle_times) // 2]:.1f} ms a "
               f"cycle), open loop {opened.errors.position:.3f} m; collision free: "
               f"{closed.collision_free}")
    print(f"segway: {message}")
    out = Path(output)
    saved = [figures.save(figures.tracking_figure(problem, closed, opened), out),
             figures.save(figures.miss_figure(closed, opened),
                          out.with_name(f"{out.stem}-error{out.suffix}")),
             figures.tracking_animation(problem, closed, out.with_suffix(".gif"),
                                        TrackingOptions().period)]
    print(f"figures saved to {', '.join(saved)}")
    return {"success": closed.reached and closed.collision_free, "message": message,
            "figures": saved}


if __name__ == "__main__":
    sys.exit(0 if main()["success"] else 1)

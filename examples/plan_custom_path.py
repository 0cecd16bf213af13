"""Plan your own path from Python: a waypoint loop with a slippery stretch, three profiles, a CSV.

Run: ``python examples/plan_custom_path.py [OUT_DIR]`` (under a second; the
CSV of the optimal profile goes to OUT_DIR, default the current directory).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import planmpc

#: The same tables as a problem file (docs/problem-format.md), built in Python.
PROBLEM: dict[str, Any] = {
    "name": "my-loop",
    "description": "A waypoint loop with a wet corner and a 15 kg box picked up on the way",
    "limits": {"v_max": 1.5},
    "path": {
        "waypoints": [[0.0, 0.0], [6.0, 0.0], [6.0, 4.0], [0.0, 4.0]],
        "corner_radius": 1.0,
        "corner_v_max": [1.0, 1.2],
    },
    "surface": {"mu": 0.8, "patches": [{"s": [5.0, 8.0], "mu": 0.1}]},
    "loads": [{"mass": 15.0, "position": [0.15, 0.0, 0.35], "at_s": 2.0}],
}


def main(out_dir: Path) -> None:
    problem = planmpc.problem_from_dict(PROBLEM)
    print(f"{problem.name}: {len(problem.path)} sections, {problem.path.length:.2f} m")
    for profile in ("heuristic", "ruckig", "optimal"):
        plan = planmpc.plan(problem, profile=profile)
        if plan.trajectory is None:
            print(f"{profile:>9}: no profile: {plan.message}")
            continue
        check = planmpc.check(problem, plan.trajectory)
        print(
            f"{profile:>9}: {plan.total_time:6.2f} s, top speed {plan.trajectory.extrema()['v']:.2f} m/s, "
            f"friction use up to {check.friction_use_max:.2f}" + ("  <- the wheels would slip" if check.friction_use_max > 1 + 1e-6 else "")
        )
    optimal = planmpc.plan(problem, profile="optimal")
    if optimal.trajectory is None:
        return
    mid = optimal.trajectory.at_time([optimal.total_time / 2])
    print(
        f"half way (t = {optimal.total_time / 2:.2f} s): s = {mid.s[0]:.2f} m, v = {mid.v[0]:.2f} m/s, "
        f"wheel speeds {mid.omega_r[0]:.2f} / {mid.omega_l[0]:.2f} rad/s"
    )
    csv = optimal.trajectory.to_csv(out_dir / "my-loop-optimal.csv", dt=0.05)
    print(f"wrote {csv}")

    try:  # malformed input is an InputError naming the key: here a misspelt one
        planmpc.problem_from_dict({**PROBLEM, "path": {**PROBLEM["path"], "corner_radus": 1.0}})
    except planmpc.InputError as exc:
        print(f"as expected: {exc}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("."))

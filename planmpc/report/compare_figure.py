"""Figure of a comparison: v(s) of the three profiles over the caps and patches, and their friction use."""

from __future__ import annotations

from pathlib import Path as FilePath
from typing import Any

import numpy as np

from ..planning.comparison import Comparison
from . import style
from .plan_figure import PROFILE_COLORS, draw_caps, draw_patches_s

#: Line styles: the heuristic wide and pale underneath, so that ruckig and the optimum stay visible on it.
_STYLE: dict[str, dict[str, Any]] = {
    "heuristic": {"lw": 3.2, "alpha": 0.45},
    "ruckig": {"lw": 1.3, "ls": "--"},
    "optimal": {"lw": 1.6},
}


def plot_comparison(cmp: Comparison, file: str | FilePath) -> FilePath:
    """Write the comparison figure to ``file``."""
    problem = cmp.problem
    fig, (ax_v, ax_f) = style.figure(2, 1, figsize=(12.5, 8.5), sharex=True, gridspec_kw={"height_ratios": [1.3, 1]})
    draw_patches_s(ax_v, problem)
    draw_caps(ax_v, problem)
    pieces = cmp.constraints[0].pieces
    cap = np.full(len(pieces), np.inf)
    for c in cmp.constraints:
        cap = np.minimum(cap, c.b_cap())
    edges = np.append(pieces.start, pieces.end[-1])
    v_cap = np.sqrt(cap)
    ax_v.step(edges, np.append(v_cap, v_cap[-1]), where="post", color="k", lw=0.9, ls="-.", label="cap with traction (optimal)")
    v_top = problem.limits.v_max
    for name, r in cmp.methods.items():
        traj = r.plan.trajectory
        if traj is None:
            continue
        sample = traj.sample(min(0.01, traj.duration / 3000))
        v_top = max(v_top, float(sample.v.max()))
        ax_v.plot(sample.s, sample.v, color=PROFILE_COLORS[name], label=f"{name}: {traj.duration:.2f} s", **_STYLE[name])
    ax_v.set_ylabel("speed v (m/s)")
    ax_v.set_ylim(0.0, 1.15 * v_top)
    ax_v.set_title(f"{problem.name}: heuristic vs ruckig vs optimal ({problem.path.length:.2f} m; dotted: section boundaries)")
    style.legend_outside(ax_v)

    top = 1.2
    for name, r in cmp.methods.items():
        if r.check is None:
            continue
        use = np.minimum(r.check.friction_use, 10.0)
        top = max(top, float(use.max()) * 1.08)
        ax_f.plot(r.check.s, use, color=PROFILE_COLORS[name], label=f"{name}: max {r.check.friction_use_max:.2f}", **_STYLE[name])
    draw_patches_s(ax_f, problem)
    ax_f.axhline(1.0, color="crimson", lw=1.2, ls="--", label="slip begins (friction use 1)")
    ax_f.set_ylim(0.0, top)
    ax_f.set_xlabel("arc length s (m)")
    ax_f.set_ylabel("friction use (-)")
    ax_f.set_title("traction demand / available (quasi-static model, worse wheel with the best lateral split)")
    style.legend_outside(ax_f)
    return style.save(fig, file)

"""Figure of a velocity plan: speed against arc length and time with caps and boundaries; the path coloured by speed."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path as FilePath
from typing import TYPE_CHECKING, Any

import numpy as np

from ..planning.bounds import problem_bounds
from ..planning.result import VelocityPlan
from ..problem import Problem
from . import style

if TYPE_CHECKING:
    from ..planning.violations import ProfileCheck

PROFILE_COLORS = {"heuristic": "tab:blue", "ruckig": "tab:orange", "optimal": "tab:green"}


def draw_caps(ax: Any, problem: Problem) -> None:
    """The per-section speed caps as a step line over s, and the section boundaries."""
    b = problem.path.boundaries
    caps = problem_bounds(problem).v_cap
    ax.step(b, np.append(caps, caps[-1]), where="post", color="crimson", lw=1.0, ls="--", label="speed cap")
    for s in b[1:-1]:
        ax.axvline(s, color="0.6", lw=0.6, ls=":")


def draw_patches_s(ax: Any, problem: Problem, alpha: float = 0.3) -> None:
    """Shade the friction patches over s, one shade per distinct mu (labelled with it)."""
    shades = style.patch_colors([q.mu for q in problem.surface.patches], problem.surface.mu)
    for q in problem.surface.patches:
        ax.axvspan(q.s_start, q.s_end, color=shades[q.mu], alpha=alpha, lw=0, label=f"patch mu = {q.mu:g}")


def draw_friction_use(ax: Any, problem: Problem, check: ProfileCheck, color: str, label: str) -> None:
    """Friction use along s with the slip line at 1 and each patch shaded and labelled with its mu."""
    draw_patches_s(ax, problem, alpha=0.35)
    use = np.minimum(check.friction_use, 10.0)
    ax.plot(check.s, use, color=color, lw=1.4, label=f"{label}: max {check.friction_use_max:.2f}")
    ax.axhline(1.0, color="crimson", lw=1.2, ls="--", label="slip begins (friction use 1)")
    top = max(1.2, 1.1 * float(use.max()))
    for q in problem.surface.patches:
        ax.annotate(f"mu {q.mu:g}", (0.5 * (q.s_start + q.s_end), top * 0.97), ha="center", va="top", fontsize=7, color="navy")
    ax.set_ylim(0.0, top)
    ax.set_xlim(0.0, problem.path.length)
    ax.set_xlabel("arc length s (m)")
    ax.set_ylabel("friction use (-)")
    ax.set_title(f"friction use along the path (floor mu {problem.surface.mu:g}; quasi-static model, worse wheel)")


def plot_plan(
    problem: Problem,
    plan: VelocityPlan,
    file: str | FilePath,
    others: Sequence[VelocityPlan] = (),
    check: ProfileCheck | None = None,
) -> FilePath:
    """Write the plan figure: v(s), the friction use along s, v(t) and the path coloured by speed.

    ``check`` is the checker's verdict on the plan (computed when not given).
    """
    from matplotlib.collections import LineCollection

    from ..planning.violations import check_profile

    traj = plan.trajectory
    assert traj is not None
    check = check if check is not None else check_profile(problem, traj)
    fig, axes = style.figure(4, 1, figsize=(9.0, 15.5), gridspec_kw={"height_ratios": [1, 0.8, 1, 1.5]})
    ax_s, ax_f, ax_t, ax_p = axes
    sample = traj.sample(min(0.01, traj.duration / 2000))
    color = PROFILE_COLORS.get(plan.profile, "k")
    draw_patches_s(ax_s, problem)
    draw_caps(ax_s, problem)
    for other in others:
        if other.trajectory is not None:
            o = other.trajectory.sample(min(0.01, other.trajectory.duration / 2000))
            ax_s.plot(o.s, o.v, color=PROFILE_COLORS.get(other.profile, "0.5"), lw=1.0, alpha=0.8, label=f"{other.profile} ({o.t[-1]:.2f} s)")
    ax_s.plot(sample.s, sample.v, color=color, lw=1.6, label=f"{plan.profile} ({traj.duration:.2f} s)")
    ax_s.set_xlabel("arc length s (m)")
    ax_s.set_ylabel("speed v (m/s)")
    ax_s.set_title(f"{problem.name}: {plan.profile} profile, {problem.path.length:.2f} m in {traj.duration:.2f} s")
    ax_s.set_ylim(0, max(problem.limits.v_max, float(sample.v.max())) * 1.12)
    style.legend_outside(ax_s, where="below", ncol=5, below=-0.16)

    draw_friction_use(ax_f, problem, check, color, f"{plan.profile} profile")
    style.legend_outside(ax_f, where="below", ncol=4, below=-0.28)

    t_b = traj.time_at_s(problem.path.boundaries)
    for t in t_b[1:-1]:
        ax_t.axvline(t, color="0.6", lw=0.6, ls=":")
    ax_t.plot(sample.t, sample.v, color=color, lw=1.6, label="speed v (m/s)")
    ax_t.plot(sample.t, sample.a, color="0.35", lw=0.9, label="acceleration a (m/s^2)")
    ax_t.plot(sample.t, sample.omega, color="tab:purple", lw=0.9, label="yaw rate omega (rad/s)")
    ax_t.set_xlabel("time t (s)")
    ax_t.set_ylabel("v (m/s), a (m/s^2), omega (rad/s)")
    ax_t.set_title("against time (dotted: section boundaries)")
    ax_t.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3)

    pts = np.column_stack([sample.x, sample.y])
    segs = np.stack([pts[:-1], pts[1:]], axis=1)
    lc = LineCollection(list(segs), cmap="viridis", linewidths=3.0)
    lc.set_array(0.5 * (sample.v[:-1] + sample.v[1:]))
    lc.set_clim(0, problem.limits.v_max)
    ax_p.add_collection(lc)
    b = problem.path.at(problem.path.boundaries)
    ax_p.plot(b.x, b.y, "o", ms=3.5, color="darkorange", label="section boundaries")
    ax_p.plot([problem.path.start.x], [problem.path.start.y], ">", ms=9, color="green", label="start")
    ax_p.plot([problem.path.end.x], [problem.path.end.y], "s", ms=7, color="crimson", label="goal")
    ax_p.autoscale()
    ax_p.set_aspect("equal", adjustable="datalim")
    ax_p.set_xlabel("x (m)")
    ax_p.set_ylabel("y (m)")
    ax_p.set_title("path coloured by speed")
    fig.colorbar(lc, ax=ax_p, label="speed v (m/s)", shrink=0.8)
    style.legend_outside(ax_p, where="below", ncol=3)
    fig.tight_layout()
    return style.save(fig, file)

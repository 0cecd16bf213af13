"""Figure of the clairvoyant bounds: the optimal tracks over the path and patches, and the speed along s."""

from __future__ import annotations

from pathlib import Path as FilePath

import numpy as np

from ..clairvoyant import BoundResult
from ..planning.trajectory import Trajectory
from ..problem import Problem
from . import style
from .path_figure import draw_path
from .plan_figure import draw_patches_s

#: Colours of the two bounds.
BOUND_COLORS = {"robot": "crimson", "pointmass": "teal"}


def _track(problem: Problem, result: BoundResult) -> tuple[np.ndarray, np.ndarray]:
    """World points (m) of a bound's optimal motion: the path at s offset by e along its left normal."""
    pts = problem.path.at(result.s)
    return pts.x - result.e * np.sin(pts.heading), pts.y + result.e * np.cos(pts.heading)


def plot_bounds(
    problem: Problem, robot: BoundResult, pointmass: BoundResult, plan: Trajectory | None, file: str | FilePath
) -> FilePath:
    """Write the figure: top, the path, its patches and each solved bound's track; bottom, their speed
    along s against the nominal plan's, with the patches shaded."""
    fig, (ax_p, ax_v) = style.figure(2, 1, figsize=(11.0, 10.0), gridspec_kw={"height_ratios": [1.6, 1]})
    draw_path(ax_p, problem, label_sections=False)
    for res in (robot, pointmass):
        if res.solved and len(res.s):
            x, y = _track(problem, res)
            ax_p.plot(x, y, color=BOUND_COLORS[res.kind], lw=1.4, label=f"{res.kind} bound track: max |e| {res.value:.3f} m")
            k = int(np.argmax(np.abs(res.e)))
            ax_p.plot([x[k]], [y[k]], "x", ms=9, mew=2, color=BOUND_COLORS[res.kind])
    window = robot if robot.solved else pointmass
    if np.isfinite(window.s_start):
        ends = problem.path.at(np.array([window.s_start, window.s_end]))
        ax_p.plot(ends.x, ends.y, "|", ms=16, mew=2, color="k", label=f"window s {window.s_start:.2f}-{window.s_end:.2f} m")
        # Zoom on the window (true scale), with the tracks in it.
        pts = problem.path.at(np.linspace(window.s_start, window.s_end, 200))
        xs, ys = [pts.x], [pts.y]
        for res in (robot, pointmass):
            if res.solved and len(res.s):
                x, y = _track(problem, res)
                xs.append(x)
                ys.append(y)
        xs_all, ys_all = np.concatenate(xs), np.concatenate(ys)
        margin = 1.0
        ax_p.set_xlim(xs_all.min() - margin, xs_all.max() + margin)
        ax_p.set_ylim(ys_all.min() - margin, ys_all.max() + margin)
        ax_p.set_aspect("equal", adjustable="box")
    ax_p.set_title(f"{problem.name}: clairvoyant bounds over their window (x: largest distance from the path)")
    handles, labels = ax_p.get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    ax_p.legend(unique.values(), unique.keys(), loc="upper left", bbox_to_anchor=(1.01, 1.0))

    draw_patches_s(ax_v, problem)
    top = 0.5
    if plan is not None:
        sample = plan.sample(min(0.01, plan.duration / 3000))
        ax_v.plot(sample.s, sample.v, color="0.4", lw=1.2, ls="--", label="nominal plan (nominal floor)")
        top = max(top, float(sample.v.max()))
    for res in (robot, pointmass):
        if res.solved and len(res.s):
            name = "robot: axle forward speed u" if res.kind == "robot" else "point mass: speed v"
            ax_v.plot(res.s, res.speed, color=BOUND_COLORS[res.kind], lw=1.5, label=name)
            top = max(top, float(np.max(res.speed)))
    if np.isfinite(window.s_start):
        ax_v.set_xlim(max(0.0, window.s_start - 2.0), min(problem.path.length, window.s_end + 1.0))
    else:
        ax_v.set_xlim(0.0, problem.path.length)
        ax_v.text(0.5, 0.5, f"no bound: {window.message}", transform=ax_v.transAxes, ha="center", va="center")
    ax_v.set_ylim(0.0, 1.15 * top)
    ax_v.set_xlabel("arc length s (m)")
    ax_v.set_ylabel("speed (m/s)")
    ax_v.set_title("speed along the path of the bounds' optimal motions (shaded: patches)")
    handles, labels = ax_v.get_legend_handles_labels()
    if handles:
        unique = dict(zip(labels, handles))
        ax_v.legend(unique.values(), unique.keys(), loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return style.save(fig, file)

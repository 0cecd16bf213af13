"""Figure of a problem's path: sections, their boundaries, surface patches, loads."""

from __future__ import annotations

from pathlib import Path as FilePath
from typing import Any

import numpy as np

from ..problem import Problem
from . import style


def draw_path(ax: Any, problem: Problem, *, label_sections: bool = True, patch_width: float = 0.35) -> None:
    """Draw the path of ``problem`` on ``ax`` (m, equal aspect) with its patches and boundaries."""
    path = problem.path
    s = path.sample(0.02)
    pts = path.at(s)
    shades = style.patch_colors([q.mu for q in problem.surface.patches], problem.surface.mu)
    for patch in problem.surface.patches:
        ss = np.linspace(patch.s_start, patch.s_end, max(2, int((patch.s_end - patch.s_start) / 0.02)))
        pp = path.at(ss)
        nx, ny = -np.sin(pp.heading), np.cos(pp.heading)
        poly_x = np.concatenate([pp.x + patch_width * nx, (pp.x - patch_width * nx)[::-1]])
        poly_y = np.concatenate([pp.y + patch_width * ny, (pp.y - patch_width * ny)[::-1]])
        ax.fill(poly_x, poly_y, color=shades[patch.mu], alpha=0.6, lw=0, label=f"patch mu = {patch.mu:g}")
        mid = path.at(0.5 * (patch.s_start + patch.s_end))
        ax.annotate(
            f"mu {patch.mu:g}", (float(mid.x), float(mid.y)), xytext=(8, -12), textcoords="offset points", fontsize=8, color="navy"
        )
    ax.plot(pts.x, pts.y, color="0.2", lw=1.6, label=f"path (floor mu = {problem.surface.mu:g})")
    b = path.at(path.boundaries)
    ax.plot(b.x, b.y, "o", ms=3.5, color="darkorange", label="section boundaries")
    if label_sections:
        for i, sec in enumerate(path.sections):
            m = path.at(path.boundaries[i] + 0.5 * sec.length)
            nx, ny = -np.sin(m.heading), np.cos(m.heading)
            ax.annotate(
                f"{i}", (float(m.x + 0.25 * nx), float(m.y + 0.25 * ny)), ha="center", va="center", fontsize=7, color="darkorange"
            )
    start, end = path.start, path.end
    ax.plot([start.x], [start.y], marker=(3, 0, np.degrees(start.heading) - 90), ms=11, color="green", ls="", label="start")
    ax.plot([end.x], [end.y], "s", ms=7, color="crimson", label="goal")
    for load in problem.loads:
        on = path.at(load.at_s)
        ax.plot([float(on.x)], [float(on.y)], "v", ms=8, color="purple", ls="")
        ax.annotate(f"+{load.mass:g} kg", (float(on.x), float(on.y)), xytext=(5, 5), textcoords="offset points", fontsize=8, color="purple")
        if load.until_s is not None:
            off = path.at(load.until_s)
            ax.plot([float(off.x)], [float(off.y)], "^", ms=8, color="purple", ls="")
            ax.annotate(f"-{load.mass:g} kg", (float(off.x), float(off.y)), xytext=(5, 5), textcoords="offset points", fontsize=8, color="purple")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def plot_problem(problem: Problem, file: str | FilePath) -> FilePath:
    """Write the path figure of ``problem`` to ``file``."""
    fig, ax = style.figure(figsize=(7.5, 6.0))
    draw_path(ax, problem)
    ax.set_title(f"{problem.name}: {len(problem.path)} sections, {problem.path.length:.2f} m")
    style.legend_outside(ax)
    return style.save(fig, file)

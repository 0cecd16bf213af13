"""Figure of a closed-loop run: the track over the path and its patches, wheel speeds, slip, error."""

from __future__ import annotations

from pathlib import Path as FilePath

import numpy as np

from ..problem import Problem
from ..sim.result import SimResult
from . import style
from .path_figure import draw_path

#: Speed (m/s) below which the slip ratio is not drawn.
SLOW = 0.1


def plot_simulation(problem: Problem, result: SimResult, file: str | FilePath) -> FilePath:
    """Write the four-panel figure of ``result`` to ``file``.

    Panels: (a) the reference path over the surface patches and the actual
    track of the reference point (coloured where a wheel slips); (b) wheel
    speeds, reference (what the controller commanded the wheels) and actual, both wheels; (c) the
    true longitudinal slip ratios; (d) the displacement error against time.
    Load events are marked in (b)-(d).
    """
    log = result.log
    t = log["t"]
    fig = style.plt.figure(figsize=(13.0, 8.6), constrained_layout=True)
    grid = fig.add_gridspec(3, 2, width_ratios=(1.05, 1.0))
    ax_path = fig.add_subplot(grid[:, 0])
    ax_w = fig.add_subplot(grid[0, 1])
    ax_s = fig.add_subplot(grid[1, 1], sharex=ax_w)
    ax_e = fig.add_subplot(grid[2, 1], sharex=ax_w)

    draw_path(ax_path, problem, label_sections=False)
    x, y = log["x"], log["y"]
    color = style.CONTROLLER_COLORS.get(result.controller, "tab:blue")
    ax_path.plot(x, y, color=color, lw=1.4, label="actual track (axle midpoint)")
    slipping = log["slipping"] > 0
    if slipping.any():
        ax_path.plot(np.where(slipping, x, np.nan), np.where(slipping, y, np.nan), color="magenta", lw=3.0, alpha=0.6, label="a wheel slips")
    ax_path.plot([x[-1]], [y[-1]], "x", color=color, ms=9, mew=2, label="end")
    style.legend_outside(ax_path, where="below", ncol=3, below=-0.1, fontsize=7)
    verdict = "completed" if result.completed else result.status.value
    ax_path.set_title(f"{result.problem}, {result.controller}: {verdict}, max error {100 * result.error_max:.1f} cm")

    # The reference is what the controller commanded the wheels (the NMPC's, for nmpc and combined),
    # not the original plan, which the high level re-times.
    commanded = "ctrl_ref_r" in log.columns
    ref_r, ref_l = ("ctrl_ref_r", "ctrl_ref_l") if commanded else ("ref_omega_r", "ref_omega_l")
    right, left = style.WHEEL_COLORS["right"], style.WHEEL_COLORS["left"]
    ax_w.plot(t, log[ref_r], color=right, lw=1.0, ls="--", label="right, reference")
    ax_w.plot(t, log["omega_r"], color=right, lw=1.2, label="right, actual")
    ax_w.plot(t, log[ref_l], color=left, lw=1.0, ls="--", label="left, reference")
    ax_w.plot(t, log["omega_l"], color=left, lw=1.2, label="left, actual")
    ax_w.set_ylabel("wheel speed (rad/s)")
    style.legend_outside(ax_w, fontsize=7)
    what = "the controller's commands" if commanded else "the planned trajectory's"
    ax_w.set_title(f"wheel angular velocities (reference: {what})")

    # Below a walking pace the slip ratio's denominator is the speed floor and the ratio says little:
    # shown only where the wheel's rim or the body moves faster than SLOW.
    rim = np.maximum(np.abs(log["omega_r"]), np.abs(log["omega_l"])) * problem.robot.wheel_radius
    moving = np.maximum(rim, np.abs(log["u"])) > SLOW
    slip_r = np.where(moving, log["slip_r"], np.nan)
    slip_l = np.where(moving, log["slip_l"], np.nan)
    ax_s.plot(t, slip_r, color=right, lw=1.0, label="right")
    ax_s.plot(t, slip_l, color=left, lw=1.0, label="left")
    ax_s.axhline(0.0, color="0.5", lw=0.6)
    both = np.concatenate([slip_r[moving], slip_l[moving]]) if moving.any() else np.zeros(1)
    span = max(0.05, min(1.05, 1.1 * float(np.max(np.abs(both)))))
    ax_s.set_ylim(-span, span)
    ax_s.set_ylabel("slip ratio (-)")
    style.legend_outside(ax_s, fontsize=7)
    ax_s.set_title(f"longitudinal slip (above {SLOW:g} m/s); slipping {result.slip_time:.2f} s in {result.slip_events} events")

    ax_e.plot(t, 100 * log["error"], color=color, lw=1.2)
    ax_e.set_ylabel("displacement error (cm)")
    ax_e.set_xlabel("time (s)")
    ax_e.set_title(f"distance to the path: rms {100 * result.error_rms:.1f} cm; final distance to the goal {100 * result.error_final:.1f} cm")

    mass = log["mass"]
    for k in np.flatnonzero(np.diff(mass) != 0) + 1:
        for ax in (ax_w, ax_s, ax_e):
            ax.axvline(t[k], color="purple", lw=0.8, ls=":")
        ax_e.annotate(f"{mass[k]:.0f} kg", (t[k], 0), xytext=(3, 4), textcoords="offset points", fontsize=7, color="purple")
    for ax in (ax_w, ax_s):
        ax.tick_params(labelbottom=False)
    return style.save(fig, file)

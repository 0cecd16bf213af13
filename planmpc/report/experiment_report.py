"""Figures, tables and the short report of ``planmpc experiment`` (the paper's Figs. 9 and 10, quantified)."""

from __future__ import annotations

import json
from pathlib import Path as FilePath

import numpy as np

from ..experiment import CONTROLLERS, MU_TOLERANCE, ExperimentResult, experiment_metrics, metrics_table, patch_table
from ..problem import Problem
from ..sim.result import SimResult
from . import style
from .path_figure import draw_path
from .plan_figure import draw_patches_s
from .words import compare_errors

COLORS = style.CONTROLLER_COLORS
LABELS = {
    "low": "low level only (paper Fig. 9)",
    "fixed": "fixed-gain PID",
    "nmpc": "NMPC, nominal mu (ablation)",
    "combined": "combined (paper Fig. 10)",
}


def _label(name: str) -> str:
    return LABELS.get(name, name)


def plot_tracks(result: ExperimentResult, file: FilePath) -> FilePath:
    """Each controller's track over the path and the friction patches, one panel each."""
    runs = result.runs
    fig, axes = style.figure(1, len(runs), figsize=(5.6 * len(runs), 5.6), squeeze=False)
    for ax, (name, run) in zip(axes[0], runs.items()):
        draw_path(ax, result.problem, label_sections=False)
        log = run.log
        ax.plot(log["x"], log["y"], color=COLORS.get(name, "k"), lw=1.6, label="actual track")
        slip = log["slipping"] > 0
        if slip.any():
            ax.plot(np.where(slip, log["x"], np.nan), np.where(slip, log["y"], np.nan), color="magenta", lw=3.0, alpha=0.6, label="a wheel slips")
        verdict = "reached the goal" if run.completed else f"did not finish ({run.status.value})"
        ax.set_title(f"{_label(name)}\nmax error {run.error_max:.2f} m, {verdict}")
        style.legend_outside(ax, where="below", ncol=2, below=-0.12, fontsize=7)
    fig.suptitle(f"{result.problem.name}: path tracking over a floor that changes friction (seed {result.seed})")
    fig.tight_layout()
    return style.save(fig, file)


def chosen_section(result: ExperimentResult) -> int:
    """The section to show the wheel speeds of.

    On a floor with patches: the section holding the middle of the last patch on
    an arc (where the lateral traction runs out), else of the last patch;
    without patches: the section where the low level's error grows most.
    """
    path = result.problem.path
    patches = result.problem.surface.patches
    if patches:
        middles = [0.5 * (p.s_start + p.s_end) for p in patches]
        on_arcs = [m for m in middles if path.curvatures[int(path.section_index(m))] != 0]
        return int(path.section_index((on_arcs or middles)[-1]))
    low = result.runs.get("low") or next(iter(result.runs.values()))
    log = low.log
    err, s = log["error"], log["s"]
    sec = result.problem.path.section_index(s)
    growth = np.zeros(len(result.problem.path))
    for i in range(len(growth)):
        on = sec == i
        if on.sum() > 1:
            growth[i] = err[on].max() - err[on][0]
    return int(np.argmax(growth))


def _window(run: SimResult, s0: float, s1: float, margin: float = 0.5) -> np.ndarray:
    s = run.log["s"]
    return (s >= s0 - margin) & (s <= s1 + margin)


def plot_wheel_speeds(result: ExperimentResult, file: FilePath, section: int | None = None) -> FilePath:
    """Reference and actual wheel speeds over one section, per controller (the paper's Figs. 9b and 10b)."""
    path = result.problem.path
    i = chosen_section(result) if section is None else section
    s0, s1 = float(path.boundaries[i]), float(path.boundaries[i + 1])
    runs = result.runs
    fig, axes = style.figure(len(runs), 1, figsize=(10.0, 3.0 * len(runs) + 0.6), squeeze=False, sharex=True, sharey=True)
    right, left = style.WHEEL_COLORS["right"], style.WHEEL_COLORS["left"]
    slips = []
    for ax, (name, run) in zip(axes[:, 0], runs.items()):
        log = run.log
        on = _window(run, s0, s1)
        t = log["t"][on]
        t = t - t[0] if len(t) else t  # time since the robot entered the window: the panels share one axis
        ax.plot(t, log["ctrl_ref_r"][on], color=right, ls="--", lw=1.0, label="right, reference")
        ax.plot(t, log["omega_r"][on], color=right, lw=1.5, label="right, actual")
        ax.plot(t, log["ctrl_ref_l"][on], color=left, ls="--", lw=1.0, label="left, reference")
        ax.plot(t, log["omega_l"][on], color=left, lw=1.5, label="left, actual")
        slips.append((ax, t, (log["slipping"] > 0)[on]))
        if not len(t):  # the run ended before this section: say so rather than leave the panel blank
            ax.text(0.5, 0.5, f"not reached: {run.status.value}, {run.message}",
                    transform=ax.transAxes, ha="center", va="center", fontsize=9, wrap=True)
        ax.set_ylabel("wheel speed (rad/s)")
        ax.set_title(f"{_label(name)}", fontsize=9)
    for ax, t, slip in slips:  # shaded over the shared y range, once every panel has drawn
        if slip.any():
            lo, hi = ax.get_ylim()
            ax.fill_between(t, lo, hi, where=slip, color="magenta", alpha=0.12, lw=0, label="a wheel slips")
            ax.set_ylim(lo, hi)
    handles: dict = {}
    for ax, _, _ in slips:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    axes[0, 0].legend(handles.values(), handles.keys(), loc="lower center", bbox_to_anchor=(0.5, 1.18), ncol=5, fontsize=7)
    axes[-1, 0].set_xlabel("time since entering the window (s)")
    fig.suptitle(
        f"{result.problem.name}: wheel speeds over section {i} ({path.sections[i].kind}, s {s0:.1f}-{s1:.1f} m, "
        "0.5 m either side)"
    )
    fig.tight_layout()
    return style.save(fig, file)


def plot_errors(result: ExperimentResult, file: FilePath) -> FilePath:
    """Displacement error against time for every controller (the paper's Figs. 9c and 10c)."""
    fig, ax = style.figure(figsize=(10.0, 4.6))
    for name, run in result.runs.items():
        log = run.log
        ax.plot(log["t"], log["error"], color=COLORS.get(name, "k"), lw=1.5,
                label=f"{_label(name)}: max {run.error_max:.3f} m, RMS {run.error_rms:.3f} m")
    # shade the times the combined run spends on a patch
    ref = result.runs.get("combined") or next(iter(result.runs.values()))
    on_patch = ref.log["mu"] < result.problem.surface.mu - 1e-9
    if on_patch.any():
        lo, hi = ax.get_ylim()
        ax.fill_between(ref.log["t"], 0, hi, where=on_patch, color="tab:cyan", alpha=0.15, lw=0, label="combined run on a low-mu patch")
        ax.set_ylim(0, hi)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("distance to the path (m)")
    ax.set_title(f"{result.problem.name}: displacement error")
    style.legend_outside(ax, where="below", ncol=2, fontsize=8)
    return style.save(fig, file)


def plot_mu_estimate(result: ExperimentResult, file: FilePath) -> FilePath:
    """The combined controller's friction estimate against the true mu under the robot, over arc length."""
    run = result.runs["combined"]
    log = run.log
    fig, ax = style.figure(figsize=(10.0, 4.2))
    s = log["s"]
    ax.plot(s, log["mu"], color="k", lw=1.6, label="true mu under the robot")
    ax.plot(s, log["ctrl_mu_est"], color="tab:green", lw=1.6, label="estimate (friction map at the robot)")
    slip = log["ctrl_slipping"] > 0.5
    if slip.any():
        ax.fill_between(s, 0, 1.05 * result.problem.surface.mu, where=slip, color="magenta", alpha=0.15, lw=0, label="slip detected")
    for p in result.problem.surface.patches:
        ax.fill_between([p.s_start, p.s_end], [p.mu * (1 - MU_TOLERANCE)] * 2, [p.mu * (1 + MU_TOLERANCE)] * 2,
                        color="0.5", alpha=0.25, lw=0, label=f"true mu +-{MU_TOLERANCE:.0%}" if p is result.problem.surface.patches[0] else None)
    ax.set_xlabel("arc length s (m)")
    ax.set_ylabel("friction coefficient mu (-)")
    ax.set_ylim(0, 1.1 * result.problem.surface.mu)
    ax.set_title(f"{result.problem.name}: friction estimate of the combined controller")
    style.legend_outside(ax, where="below", ncol=4, fontsize=8)
    return style.save(fig, file)


def plot_speeds(result: ExperimentResult, file: FilePath) -> FilePath:
    """Forward speed against arc length for every controller, over the patches."""
    fig, ax = style.figure(figsize=(10.0, 4.2))
    draw_patches_s(ax, result.problem, alpha=0.25)
    for name, run in result.runs.items():
        ax.plot(run.log["s"], run.log["u"], color=COLORS.get(name, "k"), lw=1.4, label=_label(name))
    ax.set_xlabel("arc length s (m)")
    ax.set_ylabel("forward speed u (m/s)")
    ax.set_title(f"{result.problem.name}: speed along the path (the combined controller slows down where it learned low mu)")
    style.legend_outside(ax, where="below", ncol=4, fontsize=8)
    return style.save(fig, file)


def report_markdown(result: ExperimentResult, figures: dict[str, str]) -> str:
    """A short report: setup, the table, the friction estimate, and what the figures show."""
    p = result.problem
    runs = result.runs
    lines = [
        f"# planmpc experiment: {p.name}",
        "",
        f"{p.description}. Path {p.path.length:.2f} m in {len(p.path)} sections; floor mu {p.surface.mu:g} with "
        + ", ".join(f"mu {q.mu:g} on s {q.s_start:g}-{q.s_end:g} m" for q in p.surface.patches)
        + f". Sensor-noise seed {result.seed}. The controllers do not know the patches.",
        "",
        "## Metrics",
        "",
        metrics_table(result),
        "",
    ]
    if "low" in runs and "combined" in runs:
        low, comb = runs["low"], runs["combined"]
        lines += [
            f"The low level alone strays up to {low.error_max:.2f} m from the path "
            f"({'it reaches the goal' if low.completed else 'and does not finish: ' + low.message}); combined control "
            f"stays within {comb.error_max:.3f} m (RMS {comb.error_rms:.3f} m) and ends {comb.error_final:.3f} m from "
            f"the goal: {compare_errors('combined', comb.error_max, 'the low level', low.error_max)}.",
            "",
        ]
    if "nmpc" in runs and "combined" in runs:
        lines += [f"Against its friction-blind ablation: {compare_errors('combined', runs['combined'].error_max, 'nmpc', runs['nmpc'].error_max)}.", ""]
    if result.patches:
        lines += ["## Friction estimate (combined)", "", patch_table(result), ""]
    lines += ["## Figures", ""]
    for title, name in figures.items():
        lines += [f"### {title}", "", f"![{title}]({name})", ""]
    lines += [
        "Reproduce: `planmpc experiment " + _problem_argument(p) + f" --seed {result.seed}`.",
        "",
    ]
    return "\n".join(lines)


#: The files :func:`write_experiment` writes (``mu_estimate.png`` only with the combined controller).
EXPERIMENT_FILES = (
    "tracks.png", "wheel_speeds.png", "displacement_error.png", "speed.png", "mu_estimate.png",
    "metrics.md", "metrics.json", "report.md",
)


def _problem_argument(problem: Problem) -> str:
    """How to name the problem on a command line: a bundled problem by its name, a file by its path as given."""
    from ..loader import bundled_problems

    source = problem.source
    bundled = bundled_problems()
    if source is None or (problem.name in bundled and FilePath(source) == bundled[problem.name]):
        return problem.name
    stem = FilePath(source).stem
    if stem in bundled and FilePath(source).resolve() == bundled[stem].resolve():
        return stem
    return source


def write_experiment(result: ExperimentResult, out: str | FilePath) -> list[FilePath]:
    """Write the figures, ``metrics.md``, ``metrics.json`` and ``report.md`` into the directory ``out``.

    ``out`` is created if needed (with its parents). Everything is written
    into a temporary sibling directory that replaces ``out`` only once
    complete (:func:`planmpc.files.staged_directory`), so an interrupted
    run leaves the previous run's files untouched. An existing ``out`` may
    hold only files of :data:`EXPERIMENT_FILES` (it is replaced whole).

    Returns
    -------
    list of Path
        The files written, under ``out``.

    Raises
    ------
    InputError
        When ``out`` cannot be written or holds other files.
    """
    from ..files import staged_directory

    out = FilePath(out)
    with staged_directory(out, EXPERIMENT_FILES) as stage:
        figures = {"Tracks over the path (Figs. 9a, 10a)": "tracks.png"}
        names = [plot_tracks(result, stage / "tracks.png").name]
        names.append(plot_wheel_speeds(result, stage / "wheel_speeds.png").name)
        figures["Wheel speeds over a chosen section (Figs. 9b, 10b)"] = "wheel_speeds.png"
        names.append(plot_errors(result, stage / "displacement_error.png").name)
        figures["Displacement error (Figs. 9c, 10c)"] = "displacement_error.png"
        names.append(plot_speeds(result, stage / "speed.png").name)
        figures["Speed along the path"] = "speed.png"
        if "combined" in result.runs:
            names.append(plot_mu_estimate(result, stage / "mu_estimate.png").name)
            figures["Friction estimate against the true mu"] = "mu_estimate.png"
        (stage / "metrics.md").write_text(metrics_table(result) + ("\n\n" + patch_table(result) if result.patches else "") + "\n")
        (stage / "metrics.json").write_text(json.dumps(experiment_metrics(result), indent=2, allow_nan=False) + "\n")
        (stage / "report.md").write_text(report_markdown(result, figures))
        names += ["metrics.md", "metrics.json", "report.md"]
    return [out / name for name in names]


__all__ = ["CONTROLLERS", "EXPERIMENT_FILES", "write_experiment"]

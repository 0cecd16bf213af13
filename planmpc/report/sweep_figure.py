"""Figures of a sweep: the CDF of max error, the excess over the bound against the patch, the worst tracks."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path as FilePath
from typing import Any

import numpy as np

from ..problem import Problem
from . import style
from .path_figure import draw_path

#: Colours of the controllers (the experiment's, and new names in order).
CONTROLLER_COLORS = {"low": "tab:red", "fixed": "tab:brown", "nmpc": "tab:orange", "combined": "tab:green"}
_EXTRA = ("tab:blue", "tab:purple", "tab:cyan", "tab:olive", "tab:pink", "tab:gray")
#: Markers of the patch placements.
WHERE_MARKERS = {
    "straight": "s",
    "before_curve": "<",
    "curve_entry": "o",
    "inside_curve": "D",
    "braking_zone": "v",
    "after_curve": ">",
    "given": "*",
}

TrackLoader = Callable[[tuple[str, str, str, int]], "np.ndarray | None"]


def colour(controller: str, controllers: Sequence[str]) -> str:
    """The colour of a controller."""
    if controller in CONTROLLER_COLORS:
        return CONTROLLER_COLORS[controller]
    others = [c for c in controllers if c not in CONTROLLER_COLORS]
    return _EXTRA[others.index(controller) % len(_EXTRA)] if controller in others else "k"


def _ok(records: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    return [r for r in records if r.get("result") is not None]


def plot_error_cdf(records: Sequence[dict[str, Any]], controllers: Sequence[str], families: Sequence[str], file: str | FilePath) -> FilePath:
    """Empirical CDF of each controller's max error, one panel per family, with the bound's CDF."""
    n = len(families)
    fig, axes = style.figure(1, n, figsize=(5.2 * n, 4.9), squeeze=False, constrained_layout=True)
    for ax, fam in zip(axes[0], families):
        rec = [r for r in _ok(records) if r["family"] == fam]
        lo = 1e-3
        for c in controllers:
            e = np.sort([r["result"]["error"]["max"] for r in rec if r["controller"] == c])
            if e.size:
                ax.step(np.maximum(e, lo), np.arange(1, e.size + 1) / e.size, where="post", color=colour(c, controllers), lw=1.6, label=f"{c} ({e.size} runs)")
        # The bound depends on the state a run reaches the patch in: draw that of one controller's runs.
        with_bound = [c for c in controllers if any(r["controller"] == c and r.get("bound") is not None for r in rec)]
        if with_bound:
            ref = "combined" if "combined" in with_bound else with_bound[0]
            bounds = np.sort([r["bound"] for r in rec if r["controller"] == ref and r.get("bound") is not None])
            ax.step(np.maximum(bounds, lo), np.arange(1, bounds.size + 1) / bounds.size, where="post", color="k", ls="--", lw=1.2,
                    label=f"clairvoyant bound of the {ref} runs ({bounds.size})")
        ax.set_xscale("log")
        ax.set_xlim(lo, None)
        ax.set_ylim(0, 1.02)
        ax.set_xlabel("max distance from the path (m, log scale)")
        ax.set_ylabel("share of runs with at most this error (-)")
        ax.set_title(f"{fam}: max error per run")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=2, fontsize=8)  # below the axes: clear of every curve
    return style.save(fig, file)


def _first_patch(record: dict[str, Any]) -> dict[str, Any] | None:
    patches = record.get("scenario", {}).get("patches") or []
    return patches[0] if patches else None


def _patch(record: dict[str, Any]) -> dict[str, Any]:
    """:func:`_first_patch` of a record known to have one."""
    patch = _first_patch(record)
    assert patch is not None
    return patch


def plot_excess(records: Sequence[dict[str, Any]], controllers: Sequence[str], family: str, file: str | FilePath) -> FilePath | None:
    """Excess of max error over the bound against the (first) patch's position relative to its curve, and against its mu.

    One row per controller; marker shape by placement, colour by mu (left) or
    by placement (right). None when no run of ``family`` has a bound.
    """
    rec = [r for r in _ok(records) if r["family"] == family and r.get("excess") is not None and _first_patch(r)]
    ctrls = [c for c in controllers if any(r["controller"] == c for r in rec)]
    if not ctrls:
        return None
    fig, axes = style.figure(len(ctrls), 2, figsize=(11.5, 3.1 * len(ctrls) + 0.6), squeeze=False, constrained_layout=True)
    mus = [_patch(r)["mu"] for r in rec]
    norm = style.plt.Normalize(min(mus), max(mus) if max(mus) > min(mus) else min(mus) + 1e-3)
    cmap = style.plt.get_cmap("viridis")
    wheres = sorted({_patch(r)["where"] for r in rec})
    where_colour = {w: f"C{i}" for i, w in enumerate(wheres)}
    scatter = None
    for row, c in zip(axes, ctrls):
        mine = [r for r in rec if r["controller"] == c]
        for w in wheres:
            sel = [r for r in mine if _patch(r)["where"] == w]
            if not sel:
                continue
            x = [(_patch(r).get("rel_s") if _patch(r).get("rel_s") is not None else np.nan) for r in sel]
            mu = [_patch(r)["mu"] for r in sel]
            ex = [r["excess"] for r in sel]
            marker = WHERE_MARKERS.get(w, "o")
            scatter = row[0].scatter(x, ex, c=mu, cmap=cmap, norm=norm, marker=marker, s=18, edgecolors="none", label=w)
            row[1].scatter(mu, ex, color=where_colour[w], marker=marker, s=18, edgecolors="none", label=w)
        for ax in row:
            ax.axhline(0.0, color="0.3", lw=0.8)
            ax.set_ylabel(f"{c}: max error - bound (m)")
        row[0].set_xlabel("patch start relative to its curve's entry (m; < 0 before the curve)")
        row[1].set_xlabel("patch mu (-)")
        row[0].set_title(f"{c}: by patch position (colour: patch mu)", fontsize=10)
        row[1].set_title(f"{c}: by patch mu (colour: placement)", fontsize=10)
        row[1].legend(loc="upper right", fontsize=7)
    if scatter is not None:
        fig.colorbar(scatter, ax=axes.ravel().tolist(), label="patch mu (-)", shrink=0.8, location="right")
    fig.suptitle(f"{family}: max error over the clairvoyant bound")
    return style.save(fig, file)


def worst_scenarios(records: Sequence[dict[str, Any]], family: str, count: int = 6) -> list[str]:
    """The ``count`` scenarios of ``family`` with the largest excess over the bound (max error where there is no bound)."""
    worst: dict[str, float] = {}
    for r in _ok(records):
        if r["family"] != family:
            continue
        value = r["excess"] if r.get("excess") is not None else r["result"]["error"]["max"]
        worst[r["problem"]] = max(worst.get(r["problem"], -np.inf), value)
    return sorted(worst, key=lambda name: -worst[name])[:count]


def plot_worst_tracks(
    records: Sequence[dict[str, Any]],
    controllers: Sequence[str],
    family: str,
    problems: Mapping[str, Problem],
    track: TrackLoader,
    file: str | FilePath,
    count: int = 6,
) -> FilePath | None:
    """The tracks of every controller on the ``count`` worst scenarios of ``family`` (first seed)."""
    names = [n for n in worst_scenarios(records, family, count) if n in problems]
    if not names:
        return None
    cols = min(3, len(names))
    rows = (len(names) + cols - 1) // cols
    fig, axes = style.figure(rows, cols, figsize=(5.6 * cols, 6.2 * rows), squeeze=False, constrained_layout=True)
    by_name = {n: [r for r in _ok(records) if r["problem"] == n] for n in names}
    for ax, name in zip(axes.ravel(), names):
        problem = problems[name]
        draw_path(ax, problem, label_sections=False)
        rec = by_name[name]
        seed = min(int(r["seed"]) for r in rec)
        for c in controllers:
            r = next((x for x in rec if x["controller"] == c and int(x["seed"]) == seed), None)
            if r is None:
                continue
            xy = track((r["problem"], r["fingerprint"], c, seed))
            err = r["result"]["error"]["max"]
            b = "" if r.get("bound") is None else f" (bound {100 * r['bound']:.0f})"
            if xy is not None:
                ax.plot(xy[:, 0], xy[:, 1], color=colour(c, controllers), lw=1.3, label=f"{c}: max {100 * err:.0f} cm{b}")
        ax.set_title(f"{name} (seed {seed})", fontsize=9)
        handles, labels = ax.get_legend_handles_labels()
        unique = dict(zip(labels, handles))
        # below the axes: a legend inside would cover the track or a patch's label on some course
        ax.legend(unique.values(), unique.keys(), loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2, fontsize=6)
    for ax in axes.ravel()[len(names):]:
        ax.set_visible(False)
    fig.suptitle(f"{family}: the {len(names)} scenarios with the largest excess over the bound")
    return style.save(fig, file)


def write_sweep_figures(
    records: Sequence[dict[str, Any]],
    controllers: Sequence[str],
    families: Sequence[str],
    problems: Mapping[str, Problem],
    track: TrackLoader,
    directory: FilePath,
) -> list[FilePath]:
    """Every figure of a sweep into ``directory``; returns the files written."""
    files = [plot_error_cdf(records, controllers, families, directory / "max_error_cdf.png")]
    for fam in families:
        for made in (
            plot_excess(records, controllers, fam, directory / f"excess-{fam}.png"),
            plot_worst_tracks(records, controllers, fam, problems, track, directory / f"worst-{fam}.png"),
        ):
            if made is not None:
                files.append(made)
    return files

"""Matplotlib set-up shared by every figure: the Agg backend, a readable style, saving."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

RC: dict[Any, Any] = {  # matplotlib types its keys as a Literal of every rcParam
    "figure.dpi": 110,
    "savefig.dpi": 130,
    "font.size": 10,
    "axes.titlesize": 11,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "legend.fontsize": 8,
    "legend.framealpha": 0.85,
}


#: One colour per controller, in every figure (tracks, errors, speeds).
CONTROLLER_COLORS = {"low": "tab:red", "fixed": "tab:brown", "nmpc": "tab:orange", "combined": "tab:green"}
#: One colour per wheel, in every wheel-speed panel.
WHEEL_COLORS = {"right": "tab:blue", "left": "tab:purple"}


def legend_outside(ax: Any, where: str = "right", ncol: int = 1, below: float = -0.2, **kwargs: Any) -> Any:
    """A legend outside the axes (so it covers no data), one entry per label.

    ``where`` is ``"right"`` (beside the axes, top aligned) or ``"below"``
    (under the axes' x label, centred, ``ncol`` columns, its top ``below`` axes heights under the axes).
    """
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    if where == "right":
        place = {"loc": "upper left", "bbox_to_anchor": (1.02, 1.0), "borderaxespad": 0.0}
    else:
        place = {"loc": "upper center", "bbox_to_anchor": (0.5, below), "ncol": ncol}
    return ax.legend(unique.values(), unique.keys(), **place, **kwargs)


def patch_colors(mus: Any, floor_mu: float) -> dict[float, Any]:
    """A distinct shade per distinct patch mu: the lowest darkest, spread evenly over the colour map.

    Mapping mu linearly would give 0.15 and 0.18 nearly the same shade; by rank
    every distinct value gets its own.
    """
    distinct = sorted(set(float(m) for m in mus))
    cmap = plt.get_cmap("Blues_r")
    if len(distinct) == 1:
        return {distinct[0]: cmap(0.25 if distinct[0] < floor_mu else 0.6)}
    return {mu: cmap(0.05 + 0.5 * k / (len(distinct) - 1)) for k, mu in enumerate(distinct)}


def figure(*args: Any, **kwargs: Any) -> tuple[Any, Any]:
    """``plt.subplots`` under the project style."""
    with plt.rc_context(RC):
        return plt.subplots(*args, **kwargs)


def save(fig: Any, file: str | Path) -> Path:
    """Write ``fig`` to ``file`` (format from the suffix) atomically, and close it.

    The figure is written under a temporary name and renamed when complete:
    an interrupted write leaves the old file or none.
    """
    from ..files import atomic_path

    file = Path(file)
    fmt = file.suffix.lstrip(".").lower() or "png"
    try:
        with plt.rc_context(RC), atomic_path(file) as tmp:
            fig.savefig(tmp, bbox_inches="tight", format=fmt)
    finally:
        plt.close(fig)
    return file

"""Matplotlib set-up shared by every figure: the Agg backend, a readable style, saving."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


RC = {
    "figure.dpi": 110,
    "savefig.dpi": 130,
    "font.size": 10,
    "axes.titlesize": 11,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "legend.fontsize": 8,
    "legend.framealpha": 0.85,
}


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

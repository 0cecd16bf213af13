"""A sweep's summary files and figures: ``summary.json``, ``summary.md`` and the PNGs, written atomically."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from .runner import SweepOutcome, SweepRequest
from .store import SweepStore

SUMMARY_JSON, SUMMARY_MD = "summary.json", "summary.md"


def _write_text(file: Path, text: str) -> None:
    tmp = file.with_name(f".{file.name}.{os.getpid()}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, file)


def sweep_summary(outcome: SweepOutcome, request: SweepRequest, command: str | None = None) -> dict[str, Any]:
    """The ``summary.json`` object: what ran, and per family and controller the outcomes (see :mod:`.summary`)."""
    from .summary import summarise

    families = [src.name for src in request.sources]
    summary = summarise(outcome.records, request.controllers, families)
    return {
        "sweep": {
            **outcome.as_dict(),
            "sources": families,
            "controllers": list(request.controllers),
            "seeds": list(request.seeds),
            "nmpc_mode": request.nmpc_mode,
            "command": command,
        },
        **summary,
    }


def write_outputs(
    outcome: SweepOutcome, request: SweepRequest, *, command: str | None = None, figures: bool = True
) -> tuple[dict[str, Any], list[Path]]:
    """Write ``summary.json``, ``summary.md`` and (with ``figures``) the figures; return the summary and the files."""
    from .summary import summary_markdown

    directory = outcome.directory
    summary = sweep_summary(outcome, request, command)
    _write_text(directory / SUMMARY_JSON, json.dumps(summary, indent=2, allow_nan=False) + "\n")
    _write_text(directory / SUMMARY_MD, summary_markdown(summary, command) + "\n")
    files = [directory / SUMMARY_JSON, directory / SUMMARY_MD]
    if figures and outcome.records:
        from ..report.sweep_figure import write_sweep_figures

        problems = {sc.name: sc.ref.problem() for sc in request.scenarios()}
        store_dir = directory

        def track(key: tuple[str, str, str, int]) -> Any:
            return SweepStore.read_track(store_dir, key)

        files += write_sweep_figures(
            outcome.records, request.controllers, [src.name for src in request.sources], problems, track, directory
        )
    return summary, files

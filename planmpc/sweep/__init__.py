"""Robustness at scale: controllers over scenario families, on local cores or a Dask cluster.

- :mod:`.sources`: what a sweep runs on (families, problems);
- :mod:`.tasks`: the units of work (one run, one scenario's bound), pure functions of their specs;
- :mod:`.engine`: where they run (a process pool, or Dask);
- :mod:`.store`: the output directory (append-only JSON lines, resumption, tracks);
- :mod:`.runner`: the order of work, resubmission of lost tasks, the outcome;
- :mod:`.summary` and :mod:`.outputs`: the distributions, ``summary.json``, ``summary.md`` and the figures.
"""

from .runner import SweepOutcome, SweepRequest, run_sweep
from .sources import SweepScenario, SweepSource, resolve_sources

__all__ = ["SweepOutcome", "SweepRequest", "SweepScenario", "SweepSource", "resolve_sources", "run_sweep"]

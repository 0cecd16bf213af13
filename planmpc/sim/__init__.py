"""Closed-loop simulation: plant, sensors, controller and log.

``from planmpc.sim import simulate`` runs one closed loop
(:func:`planmpc.sim.simulator.simulate`). The settings dataclasses
(:mod:`planmpc.run_settings`, re-exported here) import nothing heavy; the
rest (CasADi) is imported on first use.
"""

from __future__ import annotations

from typing import Any

from ..run_settings import SensorSettings, SimSettings

__all__ = ["SensorSettings", "SimSettings", "simulate", "SimResult"]


def __getattr__(name: str) -> Any:
    if name in ("simulate", "SimResult"):
        from . import result, simulator

        return {"simulate": simulator.simulate, "SimResult": result.SimResult}[name]
    raise AttributeError(name)

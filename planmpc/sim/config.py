"""The ``[sim]`` and ``[sensors]`` settings' former home: they live in :mod:`planmpc.run_settings`."""

from ..run_settings import LOAD_PICKUPS, LoadPickup, SensorSettings, SimSettings

__all__ = ["LOAD_PICKUPS", "LoadPickup", "SensorSettings", "SimSettings"]

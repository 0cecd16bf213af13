"""The clairvoyant error bound: the least worst-case distance from the path any controller could reach.

(Placeholder docstring: completed below.)
"""

from __future__ import annotations

from .bound import clairvoyant_bound, pointmass_bound
from .capacity import cornering_capacity
from .result import BoundResult, BoundStatus
from .window import BoundOptions

__all__ = ["BoundOptions", "BoundResult", "BoundStatus", "clairvoyant_bound", "cornering_capacity", "pointmass_bound"]

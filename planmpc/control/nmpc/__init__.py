"""The high-level NMPC: a path-parametric OCP built once in CasADi, solved by real-time iteration (OSQP) or ipopt."""

from .ocp import Ocp, parameter_layout
from .settings import NmpcSettings, SolveMode
from .solution import OcpSolution, SolveStatus

__all__ = ["NmpcSettings", "Ocp", "OcpSolution", "SolveMode", "SolveStatus", "parameter_layout"]

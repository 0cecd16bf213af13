"""The high-level NMPC: an OCP built once in CasADi, solved by real-time iteration (OSQP) or ipopt."""

from .ocp import Ocp, OcpParams, mass_vector
from .settings import NmpcSettings, SolveMode
from .solution import OcpSolution, SolveStatus

__all__ = ["NmpcSettings", "Ocp", "OcpParams", "OcpSolution", "SolveMode", "SolveStatus", "mass_vector"]

"""Settings of the high-level NMPC: horizon, step, weights, solver mode."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum


class SolveMode(str, Enum):
    """How each NMPC step is solved."""

    RTI = "rti"  # real-time iteration: one linearisation, one OSQP solve, warm started
    CONVERGED = "converged"  # ipopt to convergence on the nonlinear problem (a prebuilt nlpsol)
    OPTI = "opti"  # the same OCP written with casadi.Opti and ipopt: the straightforward baseline


@dataclass(frozen=True)
class NmpcSettings:
    """NMPC design values (SI units; weights on squared errors).

    Attributes
    ----------
    horizon : stages N
    dt : stage length (s); horizon * dt is the look-ahead (1.5 s by default)
    q_lat, q_lon : lateral / longitudinal position error weights (1/m^2)
    q_heading : heading error weight (1/rad^2)
    q_v, q_omega : speed and yaw-rate error weights
    q_curvature : weight of the curvature error omega - v kappa
    r_a, r_alpha : weights of the inputs' deviation from the reference accelerations
    r_da, r_dalpha : input-rate weights (smoothness between stages)
    terminal_factor : multiplies the state weights at the last stage
    slack_l1, slack_l2 : penalties of the friction-constraint slack (exact L1 plus quadratic)
    mu_margin : the friction circle uses mu_margin * mu (a safety factor on the estimate)
    v_min : lowest speed the NMPC may plan (m/s; slightly negative lets it settle at the goal)
    sideslip : predict the tyres' sideslip near the friction limit (see :func:`.ocp.sideslip_velocity`)
    osqp_max_iter : OSQP iteration cap of one RTI solve (a fixed cap keeps runs deterministic)
    osqp_eps : OSQP absolute and relative tolerance
    ipopt_max_iter : ipopt iteration cap of one converged solve
    failures_before_fallback : consecutive failed solves before the controller falls back
    """

    horizon: int = 20
    dt: float = 0.075
    q_lat: float = 800.0
    q_lon: float = 40.0
    q_heading: float = 20.0
    q_v: float = 4.0
    q_omega: float = 0.2
    q_curvature: float = 10.0
    r_a: float = 0.4
    r_alpha: float = 0.1
    r_da: float = 2.0
    r_dalpha: float = 0.5
    terminal_factor: float = 5.0
    slack_l1: float = 300.0
    slack_l2: float = 100.0
    mu_margin: float = 0.85
    v_min: float = -0.1
    sideslip: bool = True
    osqp_max_iter: int = 400
    osqp_eps: float = 2e-5
    ipopt_max_iter: int = 100
    failures_before_fallback: int = 5

"""Fixed-step integration of the plant over one control period, as one CasADi Function.

The control period is split into ``substeps`` classical Runge-Kutta (RK4)
steps, with the inputs (motor voltages) and parameters (friction, mass) held
constant over the period: zero-order hold, as a digital controller applies
them. One call of :func:`period_function` advances the state by a whole
period and returns the outputs at its end, so the simulator crosses the
Python-CasADi boundary once per control period.

Step size
---------
RK4 is stable for ``|h lambda| < 2.78`` on the real axis and ``< 2.83`` on the
imaginary axis. :func:`fastest_rate` bounds the plant's fastest eigenvalue
magnitude from its parameters (armature L/R, the wheel on the tyre's
standstill spring, slip relaxation at the top rim speed, the Coulomb-friction
blend); :func:`substeps_for` picks the number of substeps so that
``h <= min(max_step, 1 / fastest_rate)``. With the default robot the
armature dominates (R/L = 600 1/s); the default ``max_step`` of 1 ms gives
``|h lambda| <= 0.6``. Halving the step changes a whole run by far less than
the tolerance stated in tests/test_integrator.py.
"""

from __future__ import annotations

import math
from functools import cache
from typing import Any

import casadi as ca

from ..quasistatic import GRAVITY
from .model import NP, NU, NX, plant_model
from .motor import COULOMB_SPEED
from .params import PlantParams


def fastest_rate(params: PlantParams) -> float:
    """Upper estimate (1/s) of the plant's largest eigenvalue magnitude."""
    rim_top = params.voltage_max / params.motor_constant * params.wheel_radius
    load_max = params.mass * GRAVITY  # all the weight on one wheel: conservative
    contact = math.sqrt(
        params.wheel_radius**2 * params.slip_stiffness * load_max / (params.wheel_inertia * params.relaxation_length)
    )
    return max(
        params.resistance / params.inductance,
        contact,
        max(rim_top, params.speed_floor) / params.relaxation_length,
        params.coulomb_friction / (params.wheel_inertia * COULOMB_SPEED),
        params.motor_constant**2 / (params.resistance * params.wheel_inertia),
    )


def substeps_for(params: PlantParams, period: float, max_step: float) -> int:
    """Number of RK4 substeps per control ``period`` (s): step at most ``max_step`` and 1 / :func:`fastest_rate`."""
    h = min(max_step, 1.0 / fastest_rate(params))
    return max(1, math.ceil(period / h - 1e-9))


def rk4_step() -> Any:
    """``casadi.Function('plant_rk4', [x, u, p, h], [x_next])``: one RK4 step of length h (s)."""
    m = plant_model()
    x, u, p, h = ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("p", NP), ca.SX.sym("h")
    k1 = m.f(x, u, p)
    k2 = m.f(x + 0.5 * h * k1, u, p)
    k3 = m.f(x + 0.5 * h * k2, u, p)
    k4 = m.f(x + h * k3, u, p)
    return ca.Function("plant_rk4", [x, u, p, h], [x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)])


@cache
def period_function(substeps: int) -> Any:
    """``casadi.Function('plant_period_<n>', [x, u, p, dt], [x_next, y])``.

    Parameters
    ----------
    substeps
        RK4 steps per call; each is ``dt / substeps`` long.

    Returns
    -------
    casadi.Function
        Inputs: state (NX,), commanded voltages (2,) held over the period,
        parameters (NP,), period dt (s, scalar). Outputs: the state after dt
        (NX,) and the plant outputs at that state (NY,), see
        :class:`~planmpc.dynamics.model.Output`.
    """
    if substeps < 1:
        raise ValueError(f"substeps must be >= 1, got {substeps}")
    m = plant_model()
    step = rk4_step()
    x, u, p, dt = ca.MX.sym("x", NX), ca.MX.sym("u", NU), ca.MX.sym("p", NP), ca.MX.sym("dt")
    h = dt / substeps
    xk = x
    for _ in range(substeps):
        xk = step(xk, u, p, h)
    return ca.Function(f"plant_period_{substeps}", [x, u, p, dt], [xk, m.h(xk, u, p)], ["x", "u", "p", "dt"], ["x_next", "y"])

"""The numeric plant: state, parameters and one compiled call per control period.

:class:`Plant` wraps :func:`~planmpc.dynamics.integrator.period_function`
(compiled, :mod:`.compile`) with preallocated numpy buffers bound through
``casadi.Function.buffer()``, so one period costs one C call and no
numpy-to-DM conversion (which costs tens of microseconds per argument).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import motor_law
from ..body import MassProperties
from .compile import compiled
from .integrator import period_function, substeps_for
from .model import NX, NY, State
from .params import MASS_INDEX, MU_INDEX, PlantParams

FloatArray = NDArray[np.float64]


if TYPE_CHECKING:
    from ..robot import Robot


class PlantDiverged(RuntimeError):
    """The integration produced a non-finite state (outside the model's range)."""


def rest_state(x: float, y: float, heading: float) -> FloatArray:
    """State (NX,) of the robot at rest at pose (x, y, heading): zero velocities, currents and slips."""
    state = np.zeros(NX)
    state[State.X], state[State.Y], state[State.HEADING] = x, y, heading
    return state


def rolling_state(x: float, y: float, heading: float, speed: float, yaw_rate: float, robot: Robot) -> FloatArray:
    """State (NX,) of the robot rolling at ``speed`` (m/s) and ``yaw_rate`` (rad/s) through pose (x, y, heading).

    The wheels turn at the rolling speeds, the slips are zero (no force yet:
    the first period builds them up) and the armature currents hold the wheels
    against the motors' viscous and Coulomb friction. With zero speed and yaw
    rate this is :func:`rest_state`.
    """
    state = rest_state(x, y, heading)
    half, rw = 0.5 * robot.track, robot.wheel_radius
    state[State.U], state[State.R] = speed, yaw_rate
    motor = robot.motor
    for omega_i, current_i, w in (
        (State.OMEGA_R, State.CURRENT_R, (speed + yaw_rate * half) / rw),
        (State.OMEGA_L, State.CURRENT_L, (speed - yaw_rate * half) / rw),
    ):
        state[omega_i] = w
        state[current_i] = motor_law.armature_current(motor, motor_law.friction_torque(w, motor.viscous_friction, motor.coulomb_friction, math.tanh))
    return state


class Plant:
    """The robot, advanced one control period at a time.

    Parameters
    ----------
    params
        Plant parameters (friction and mass properties may be changed later).
    state
        Initial state, shape (NX,), see :class:`~planmpc.dynamics.model.State`.
    period
        Control period (s): each :meth:`advance` integrates this long with the
        voltages held (zero-order hold).
    max_step
        Largest RK4 step (s); the step is also kept below the stability bound
        of :func:`~planmpc.dynamics.integrator.substeps_for`.
    compile
        Compile the period function to C (cached); False runs CasADi's
        virtual machine (same results, about 10x slower).

    Attributes
    ----------
    state : current state (NX,), updated in place by :meth:`advance`
    outputs : plant outputs at the current state (NY,), see :class:`~planmpc.dynamics.model.Output`
    params : parameter vector (NP,)
    substeps : RK4 steps per period
    step : RK4 step length (s)
    """

    def __init__(
        self, params: PlantParams, state: ArrayLike, period: float, max_step: float = 1e-3, compile: bool = True
    ) -> None:
        if not (period > 0 and math.isfinite(period)):
            raise ValueError(f"period must be positive, got {period!r}")
        self.period = float(period)
        self.substeps = substeps_for(params, period, max_step)
        self.step = self.period / self.substeps
        fun = period_function(self.substeps)
        self.function = compiled(fun, "the plant", 1) if compile else fun
        self.state = np.array(state, dtype=float).reshape(NX)
        self.params = params.vector()
        self.outputs = np.zeros(NY)
        self._u = np.zeros(2)
        self._dt = np.zeros(1)
        self._next = np.zeros(NX)
        self._buffer, self._trigger = self.function.buffer()
        for i, arr in enumerate((self.state, self._u, self.params, self._dt)):
            self._buffer.set_arg(i, arr.data)
        self._buffer.set_res(0, self._next.data)
        self._buffer.set_res(1, self.outputs.data)
        self.refresh()

    def refresh(self) -> None:
        """Recompute :attr:`outputs` at the current state (a zero-length period)."""
        self._dt[0] = 0.0
        self._trigger()
        self._dt[0] = self.period

    def advance(self, voltages: ArrayLike) -> None:
        """Integrate one period with the commanded ``voltages`` (V, right then left) held.

        Raises
        ------
        ValueError
            On non-finite voltages (controllers must sanitise their commands).
        PlantDiverged
            When the state becomes non-finite.
        """
        u = self._u
        u[0], u[1] = voltages[0], voltages[1]  # type: ignore[index]
        if not (math.isfinite(u[0]) and math.isfinite(u[1])):
            raise ValueError(f"non-finite voltage command {u.tolist()}")
        self._dt[0] = self.period
        self._trigger()
        nxt = self._next
        if not math.isfinite(nxt.sum()):
            raise PlantDiverged(f"non-finite state after advancing from {self.state.tolist()}")
        self.state[:] = nxt

    def set_state(self, state: ArrayLike) -> None:
        """Replace the state (NX,) and refresh the outputs."""
        self.state[:] = np.asarray(state, dtype=float).reshape(NX)
        self.refresh()

    def set_mu(self, mu_r: float, mu_l: float) -> None:
        """Friction under the right and left driven wheel (held until changed)."""
        self.params[MU_INDEX[0]] = mu_r
        self.params[MU_INDEX[1]] = mu_l

    def set_mass_properties(self, props: MassProperties) -> None:
        """Mass, CoG and yaw inertia (loads going on or off)."""
        values = (props.mass, props.cog[0], props.cog[1], props.cog[2], props.yaw_inertia)
        for i, v in zip(MASS_INDEX, values):
            self.params[i] = v

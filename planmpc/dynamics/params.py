"""Plant parameters: one flat vector that the symbolic model takes as its parameter input.

The CasADi model (:mod:`planmpc.dynamics.model`) is built once, with every
physical quantity a *parameter*: friction under each wheel, mass, CoG and yaw
inertia (which change when loads go on and off), robot geometry, motor and
tyre constants. :class:`PlantParams` holds them as a frozen dataclass;
:meth:`PlantParams.vector` packs them in the order of :data:`PARAM_NAMES`, the
order of the model's ``p`` input.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np
from numpy.typing import NDArray

from ..body import MassProperties
from ..robot import Robot

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class PlantParams:
    """Everything the plant model needs, SI units.

    Attributes
    ----------
    mu_r, mu_l : friction coefficient under the right / left driven wheel (-)
    mass : total mass with the loads on board (kg)
    cog_x, cog_y, cog_z : CoG in the body frame (m); cog_x is the paper's L_R
    yaw_inertia : about the vertical axis through the CoG (kg m^2)
    track : driven-wheel spacing T_r (m)
    wheel_radius : R_t (m)
    wheelbase : driven axle to castor contact (m)
    wheel_inertia : wheel + gearbox + rotor, reflected to the wheel (kg m^2)
    castor_rr : castor rolling-resistance coefficient (-)
    voltage_max : supply voltage (V)
    resistance : armature resistance (ohm)
    inductance : armature inductance (H)
    motor_constant : torque per ampere at the wheel, k_t G (N m/A), also V s/rad
    current_max : driver current limit (A)
    viscous_friction : at the wheel axis (N m s/rad)
    coulomb_friction : at the wheel axis (N m)
    slip_stiffness : tyre slip stiffness per unit load (-)
    relaxation_length : tyre relaxation length (m)
    speed_floor : slip reference-speed floor (m/s)
    """

    mu_r: float
    mu_l: float
    mass: float
    cog_x: float
    cog_y: float
    cog_z: float
    yaw_inertia: float
    track: float
    wheel_radius: float
    wheelbase: float
    wheel_inertia: float
    castor_rr: float
    voltage_max: float
    resistance: float
    inductance: float
    motor_constant: float
    current_max: float
    viscous_friction: float
    coulomb_friction: float
    slip_stiffness: float
    relaxation_length: float
    speed_floor: float

    @staticmethod
    def from_robot(robot: Robot, props: MassProperties | None = None, mu: float = 0.8) -> PlantParams:
        """Parameters of ``robot`` carrying ``props`` (default: empty) on a floor of friction ``mu``."""
        props = props or robot.mass_properties
        m, t = robot.motor, robot.tyre
        return PlantParams(
            mu_r=mu,
            mu_l=mu,
            mass=props.mass,
            cog_x=props.cog[0],
            cog_y=props.cog[1],
            cog_z=props.cog[2],
            yaw_inertia=props.yaw_inertia,
            track=robot.track,
            wheel_radius=robot.wheel_radius,
            wheelbase=robot.wheelbase,
            wheel_inertia=robot.wheel_inertia,
            castor_rr=robot.castor_rolling_resistance,
            voltage_max=m.voltage_max,
            resistance=m.resistance,
            inductance=m.inductance,
            motor_constant=m.emf_constant_wheel,
            current_max=m.current_max,
            viscous_friction=m.viscous_friction,
            coulomb_friction=m.coulomb_friction,
            slip_stiffness=t.slip_stiffness,
            relaxation_length=t.relaxation_length,
            speed_floor=t.speed_floor,
        )

    def with_mass_properties(self, props: MassProperties) -> PlantParams:
        """A copy with the mass, CoG and yaw inertia of ``props``."""
        return replace(
            self, mass=props.mass, cog_x=props.cog[0], cog_y=props.cog[1], cog_z=props.cog[2], yaw_inertia=props.yaw_inertia
        )

    def with_mu(self, mu_r: float, mu_l: float | None = None) -> PlantParams:
        """A copy with friction ``mu_r`` under the right wheel and ``mu_l`` (default: the same) under the left."""
        return replace(self, mu_r=mu_r, mu_l=mu_r if mu_l is None else mu_l)

    def vector(self) -> FloatArray:
        """The parameters in :data:`PARAM_NAMES` order, shape (P,)."""
        return np.array([getattr(self, name) for name in PARAM_NAMES], dtype=float)


#: Names of the model's parameter vector, in order.
PARAM_NAMES: tuple[str, ...] = tuple(f.name for f in fields(PlantParams))
#: Index of each parameter in the vector.
PARAM_INDEX: dict[str, int] = {name: i for i, name in enumerate(PARAM_NAMES)}
#: Indices of the entries that change during a run (friction and loads).
MU_INDEX: tuple[int, int] = (PARAM_INDEX["mu_r"], PARAM_INDEX["mu_l"])
MASS_INDEX: tuple[int, ...] = tuple(PARAM_INDEX[n] for n in ("mass", "cog_x", "cog_y", "cog_z", "yaw_inertia"))

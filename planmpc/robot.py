"""Robot parameters: the paper's differential-drive cart, its DC motors, and their defaults.

The paper gives m = 40 kg, J = 2.627 kg m^2, L_F = 0.3 m, L_R = 0.1 m and says
its actuators reach its limits (2 m/s, 1.5 m/s^2, 2 rad/s, 1.5 rad/s^2). Every
other parameter is this project's choice, documented here and in
docs/problem-format.md, and sized so that the limits are reachable all at once
(see :func:`planmpc.actuation.limit_check`).

Modelling assumptions
---------------------
- Two driven rear wheels on one axle, a free-swivel castor in front at
  ``wheelbase`` (m) ahead of the axle on the centre line.
- The driven wheels' rotating parts (wheel, gearbox, rotor) are lumped into one
  inertia ``wheel_inertia`` reflected to the wheel axis (the paper's "I_Z" of
  eqs. 18-21).
- One permanent-magnet DC motor per wheel behind a gearbox of ratio
  ``gear_ratio`` (motor turns per wheel turn), lossless but for the viscous
  and Coulomb friction given at the wheel axis. Torque constant equals the
  back-EMF constant (SI units).
- The driven wheels' tyres follow an isotropic brush model with transient
  (relaxation-length) slip: :class:`Tyre` holds its parameters and
  :mod:`planmpc.dynamics.tyre` the model. The paper gives none of them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from .body import Body, MassProperties

Preset = Literal["paper"]
PRESETS: tuple[Preset, ...] = ("paper",)


@dataclass(frozen=True)
class Motor:
    """A DC motor with gearbox driving one wheel.

    Attributes
    ----------
    voltage_max : supply voltage, |V| <= voltage_max (V)
    resistance : armature resistance (ohm)
    inductance : armature inductance (H); 1.7 ms electrical time constant by default
    torque_constant : motor torque per ampere (N m/A), also the back-EMF constant (V s/rad)
    gear_ratio : motor revolutions per wheel revolution (-)
    current_max : driver current limit (A)
    viscous_friction : viscous friction at the wheel axis (N m s/rad)
    coulomb_friction : Coulomb friction at the wheel axis (N m)
    """

    voltage_max: float = 24.0
    resistance: float = 0.3
    inductance: float = 0.5e-3
    torque_constant: float = 0.035
    gear_ratio: float = 20.0
    current_max: float = 20.0
    viscous_friction: float = 0.005
    coulomb_friction: float = 0.05

    @property
    def emf_constant_wheel(self) -> float:
        """Back-EMF per wheel angular velocity, k_t * G (V s/rad); also wheel torque per ampere (N m/A)."""
        return self.torque_constant * self.gear_ratio

    @property
    def no_load_speed(self) -> float:
        """Wheel angular velocity at which back-EMF equals voltage_max (rad/s)."""
        return self.voltage_max / self.emf_constant_wheel


@dataclass(frozen=True)
class Tyre:
    """Contact parameters of the driven wheels (the plant's tyre model, :mod:`planmpc.dynamics.tyre`).

    Attributes
    ----------
    slip_stiffness : slip stiffness per unit normal load, C / N (-): force per
        unit slip at small slip, divided by the normal load; the same
        longitudinally and laterally (isotropic brush). 15 is in the range of
        pneumatic tyres (10-20 per unit slip); the paper gives no tyre data.
    relaxation_length : distance rolled for the slip to build up, sigma (m):
        the first-order transient slip of Pacejka's single-contact-point model.
    speed_floor : speed (m/s) below which the slip's reference speed is held
        up (``sqrt(max(|omega R|, |u_w|)^2 + speed_floor^2)``), so that slip
        stays defined at standstill.
    """

    slip_stiffness: float = 15.0
    relaxation_length: float = 0.03
    speed_floor: float = 0.05


@dataclass(frozen=True)
class Robot:
    """The differential-drive robot.

    Attributes
    ----------
    mass_properties : mass, CoG (body frame) and inertia tensor of the empty robot
    wheelbase : driven axle to castor contact, along x (m); L_R + L_F
    track : distance between the driven wheels' contact points, T_r (m)
    wheel_radius : driven wheel radius, R_t (m)
    wheel_inertia : wheel + gearbox + rotor inertia reflected to the wheel (kg m^2)
    motor : the motor of each driven wheel
    tyre : the driven wheels' contact parameters
    castor_rolling_resistance : castor rolling-resistance coefficient (-), force = c * N_castor
    preset : the parameter set the defaults came from
    body : the particle body, when the mass properties come from one
    """

    mass_properties: MassProperties
    wheelbase: float = 0.4
    track: float = 0.5
    wheel_radius: float = 0.1
    wheel_inertia: float = 0.02
    motor: Motor = field(default_factory=Motor)
    tyre: Tyre = field(default_factory=Tyre)
    castor_rolling_resistance: float = 0.0
    preset: Preset = "paper"
    body: Body | None = field(default=None, compare=False)

    @property
    def mass(self) -> float:
        """Mass of the empty robot (kg)."""
        return self.mass_properties.mass

    @property
    def yaw_inertia(self) -> float:
        """Yaw inertia about the CoG (kg m^2)."""
        return self.mass_properties.yaw_inertia

    @property
    def lr(self) -> float:
        """Driven axle to CoG along x, L_R (m)."""
        return self.mass_properties.cog[0]

    @property
    def lf(self) -> float:
        """CoG to castor contact along x, L_F (m)."""
        return self.wheelbase - self.lr

    @property
    def cg_height(self) -> float:
        """CoG height above the ground (m)."""
        return self.mass_properties.cog[2]

    @staticmethod
    def from_parameters(
        mass: float = 40.0,
        yaw_inertia: float = 2.627,
        lr: float = 0.1,
        lf: float = 0.3,
        cg_height: float = 0.2,
        **kwargs: object,
    ) -> Robot:
        """A robot from lumped parameters (the paper's values by default).

        Roll and pitch inertias are not given by lumped parameters and are not
        used by the planar model; the tensor uses the thin-plate estimate
        I_xx = I_yy = I_zz / 2 (perpendicular-axis theorem, even split).
        """
        props = MassProperties(
            mass,
            (lr, 0.0, cg_height),
            ((yaw_inertia / 2, 0.0, 0.0), (0.0, yaw_inertia / 2, 0.0), (0.0, 0.0, yaw_inertia)),
        )
        return Robot(mass_properties=props, wheelbase=lr + lf, **kwargs)  # type: ignore[arg-type]

    @staticmethod
    def from_body(body: Body, **kwargs: object) -> Robot:
        """A robot whose mass, CoG and inertia come from a particle body."""
        return Robot(mass_properties=body.mass_properties(), wheelbase=body.wheelbase, body=body, **kwargs)  # type: ignore[arg-type]


def paper_robot() -> Robot:
    """The paper's robot with this project's defaults for what the paper does not give."""
    return Robot.from_parameters()

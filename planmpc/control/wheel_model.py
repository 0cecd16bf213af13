"""Discrete model of one wheel (voltage -> wheel speed) and the pole-placement PID design.

Model (sampled every T s; w is the wheel speed the encoders measure, the mean
speed over the last period)::

    w(k) = -a1 w(k-1) + b1 V(k-1) + d sgn(w(k-1))

First order: the mechanical pole of wheel, gearbox, rotor and the share of
the body the wheel moves (back-EMF and viscous damping), with an offset d for
the friction torques, which turn with the wheel (sgn smoothed:
:func:`smooth_sign`). The armature lag (1.7 ms) is much shorter than T.

Controller: a PID on the **wheel-angle error** ``e(k) = theta_ref(k) - theta(k)``
(the integral of the speed error; the encoders measure the angle exactly, up
to one count), in velocity form ``dV(k) = s0 e(k) + s1 e(k-1) + s2 e(k-2)``.
The plant from V to the angle is ``(1 + a1 q^-1)(1 - q^-1) theta = T b1 q^-1 V``,
so the closed loop has the characteristic polynomial (z = q^-1)::

    (1 + a1 z)(1 - z)^2 + T b1 z (s0 + s1 z + s2 z^2)

of degree 3, and the three PID coefficients place all three poles exactly: at
the dominant pair ``s^2 + 2 zeta omega_n s + omega_n^2`` and a real pole at
``-p`` (both sampled), i.e. ``1 + t1 z + t2 z^2 + t3 z^3 =
(1 - 2 r cos(omega_d T) z + r^2 z^2)(1 - exp(-p T) z)``::

    s0 = (t1 + 2 - a1) / (T b1),  s1 = (t2 - 1 + 2 a1) / (T b1),  s2 = (t3 - a1) / (T b1)

Acting on the angle, not the speed, the loop leaves no accumulated error
after a transient: the wheel turns through the planned angle, so speed errors
do not integrate into heading errors (the low level has no other way to see
the heading).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from ..body import MassProperties
from ..robot import Robot

#: Speed (rad/s) of the smooth sign of the friction offset.
SIGN_SPEED = 0.5


def smooth_sign(w: float) -> float:
    """tanh(w / SIGN_SPEED): the direction of rotation, smooth through zero."""
    return math.tanh(w / SIGN_SPEED)


class WheelModel(NamedTuple):
    """Coefficients of ``w(k) = -a1 w(k-1) + b1 V(k-1) + d sgn(w(k-1))`` (w in rad/s, V in volts); immutable.

    A NamedTuple rather than a frozen dataclass: the self-tuning PID builds
    one on every estimator update, and this is several times cheaper.
    """

    a1: float
    b1: float
    d: float

    @property
    def static_gain(self) -> float:
        """Steady-state rad/s per volt, b1 / (1 + a1)."""
        return self.b1 / (1.0 + self.a1)

    @property
    def time_constant(self) -> float:
        """Time constant of the pole, -T / ln(-a1), in sampling periods."""
        return -1.0 / math.log(-self.a1) if 0.0 < -self.a1 < 1.0 else math.inf

    @staticmethod
    def nominal(robot: Robot, props: MassProperties, period: float) -> WheelModel:
        """The model of the nominal robot from its physics, sampled every ``period`` s.

        Assumptions: no slip, the other wheel moving alike (the small coupling
        term of the 2x2 wheel-space inertia matrix dropped), armature
        inductance neglected. Equivalent inertia at one wheel:
        ``J_w + m R^2 / 4 + (I_z + m (x_g^2 + y_g^2)) R^2 / T^2`` (the diagonal of
        the wheel-space inertia matrix); damping ``K^2 / R + b`` (back-EMF and
        viscous friction); the Coulomb friction goes into d.
        """
        return WheelModel.of_body(robot, props.mass, props.cog[0], props.cog[1], props.yaw_inertia, period)

    @staticmethod
    def of_body(robot: Robot, mass: float, xg: float, yg: float, yaw_inertia: float, period: float) -> WheelModel:
        """:meth:`nominal` from the body's mass (kg), CoG (m, body frame) and yaw inertia about the CoG (kg m^2)."""
        m = robot.motor
        k = m.emf_constant_wheel
        rw, track = robot.wheel_radius, robot.track
        j_eq = robot.wheel_inertia + mass * rw * rw / 4.0 + (yaw_inertia + mass * (xg * xg + yg * yg)) * rw * rw / track**2
        damping = k * k / m.resistance + m.viscous_friction
        pole = math.exp(-damping / j_eq * period)
        return WheelModel(a1=-pole, b1=(1.0 - pole) * (k / m.resistance) / damping, d=-(1.0 - pole) * m.coulomb_friction / damping)


@dataclass(frozen=True)
class PoleDesign:
    """Closed-loop design poles of the wheel-angle loop.

    Attributes
    ----------
    natural_frequency : omega_n of the dominant pair (rad/s)
    damping : zeta of the dominant pair (-)
    real_pole : the third pole at s = -real_pole (rad/s)
    speed_gain_max : the largest gain from the speed error to the voltage,
        ``s2 T`` (V s/rad), the design may use; when a model calls for more
        (a heavier robot needs more gain for the same poles), the poles are
        slowed down (omega_n and real_pole scaled alike, zeta kept) until it
        does not

    The defaults (6 rad/s, 0.9, 8 rad/s) are close to the empty robot's own
    mechanical pole (7.5 rad/s straight ahead) and well damped. The gain
    limit comes from what the first-order model leaves out: the wheel, its
    gearbox and rotor (0.02 kg m^2) also spin on the tyre's compliance, a mode
    near 200 rad/s that is close to the 314 rad/s Nyquist frequency of the
    100 Hz loop and does not get heavier with the load. Measured with the
    default robot on a course of speed steps (rms wheel-speed error): speed
    gain 1.13 V s/rad (this design) 0.021 rad/s, 1.27: 0.024, 1.40: 0.047,
    1.54: 0.16, 1.67: 1.4 (a slip limit cycle). The limit, 1.2 V s/rad, is
    specific to this wheel and tyre.
    """

    natural_frequency: float = 6.0
    damping: float = 0.9
    real_pole: float = 8.0
    speed_gain_max: float = 1.2

    def polynomial(self, period: float) -> tuple[float, float, float]:
        """(t1, t2, t3) of ``1 + t1 q^-1 + t2 q^-2 + t3 q^-3`` for sampling period ``period`` (s)."""
        wn, z = self.natural_frequency, self.damping
        r = math.exp(-z * wn * period)
        if z < 1.0:
            c = -2.0 * r * math.cos(wn * period * math.sqrt(1.0 - z * z))
        else:
            c = -2.0 * r * math.cosh(wn * period * math.sqrt(z * z - 1.0))
        q = math.exp(-self.real_pole * period)
        # (1 + c z + r^2 z^2)(1 - q z)
        return c - q, r * r - c * q, -r * r * q


class PidGains(NamedTuple):
    """Velocity-form PID on the angle error: ``dV(k) = s0 e(k) + s1 e(k-1) + s2 e(k-2)`` (V per rad); immutable."""

    s0: float
    s1: float
    s2: float

    @property
    def kp(self) -> float:
        """Proportional gain on the angle error (V/rad)."""
        return -self.s1 - 2.0 * self.s2

    @property
    def ki(self) -> float:
        """Integral gain per sample (V/rad)."""
        return self.s0 + self.s1 + self.s2

    @property
    def kd(self) -> float:
        """Derivative gain per sample (V/rad); on the angle, i.e. a proportional gain T kd on the speed error."""
        return self.s2


def place_poles(
    model: WheelModel, design: PoleDesign, period: float, polynomial: tuple[float, float, float] | None = None
) -> PidGains:
    """PID coefficients that give ``model`` the closed-loop poles of ``design`` (module docstring).

    ``polynomial`` may pass ``design.polynomial(period)`` when it is already
    known. If the speed gain ``s2 T = (t3 - a1) / b1`` would exceed
    ``design.speed_gain_max``, the poles are slowed down: ``t3 =
    -exp(-(2 zeta omega_n + p) T)``, so the largest admissible
    ``2 zeta omega_n + p`` follows in closed form and both frequencies are
    scaled by its ratio to the design's.
    """
    t1, t2, t3 = polynomial or design.polynomial(period)
    a1, b1 = model.a1, model.b1
    if (t3 - a1) / b1 > design.speed_gain_max:
        floor = -a1 - design.speed_gain_max * b1
        total = 2.0 * design.damping * design.natural_frequency + design.real_pole
        allowed = -math.log(floor) / period if 0.0 < floor < 1.0 else 0.0
        scale = min(max(allowed / total, 1e-3), 1.0)
        slow = PoleDesign(design.natural_frequency * scale, design.damping, design.real_pole * scale, design.speed_gain_max)
        t1, t2, t3 = slow.polynomial(period)
    beta = period * b1
    return PidGains(s0=(t1 + 2.0 - a1) / beta, s1=(t2 - 1.0 + 2.0 * a1) / beta, s2=(t3 - a1) / beta)

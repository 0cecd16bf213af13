"""Self-tuning pole-placement PID for one wheel (the paper's low level, section 4.1).

Every control period the estimator (:class:`~.rls.RecursiveLeastSquares`)
updates the discrete wheel model (:class:`~.wheel_model.WheelModel`) from the
last measured speed, and the PID gains and feedforward are recomputed from it
by pole placement (certainty equivalence).

What is estimated
-----------------
The model ``w(k) = -a1 w(k-1) + b1 V(k-1) + d sgn(w(k-1))`` has a static gain
``g = b1 / (1 + a1)`` and a friction offset ``delta = d / (1 + a1)`` (in rad/s)
fixed by motor data alone (torque constant, resistance, viscous and Coulomb
friction: ``g = (K/R) / (K^2/R + b)``, ``delta = -c / (K^2/R + b)``), which
the controller knows. What a load changes is the inertia, i.e. the pole
``a1``. So the estimator is grey-box, one parameter: with ``b1 = (1 + a1) g``
and ``d = (1 + a1) delta`` the model is linear in ``theta = [a1]``::

    y = w(k) - u(k-1),   phi = [u(k-1) - w(k-1)],   u = g V + delta sgn(w)

(u is the speed the applied voltage would sustain in steady state).

``u - w`` is proportional to the wheel's acceleration: the estimator is
excited whenever the wheel accelerates, also along the constant-acceleration
ramps of the planned profile (where a black-box ``[a1, b1, d]`` regression is
collinear and learns little). Other load torques (rolling resistance, the
coupling with the other wheel) are left to the PID's integral action.

Safeguards (values in :class:`AdaptationSettings`):

- update only when excited: ``|u(k-1) - w(k-1)|`` above a threshold (the
  wheel accelerates measurably), and the wheel turns (|w| above a minimum,
  where the Coulomb friction term holds);
- no update on samples where the command was clipped by the driver window
  (the applied voltage is then less certain);
- dead zone on the prediction error (encoder quantisation is about 0.03 rad/s);
- forgetting applied only on updates; covariance trace bounded;
- parameter projection: the pole's time constant within a factor of the
  nominal robot's.

The estimator cannot tell a change of the floor from a change of the robot:
a slipping wheel, nearly free of the body, looks like a much lighter robot
(the projection bounds the damage). That is the paper's point about the low
level ("it can not estimate or cope with the changes in the surface
conditions").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .base import DriverLimits
from .pid import WheelPid
from .rls import RecursiveLeastSquares
from .wheel_model import SIGN_SPEED, PoleDesign, WheelModel


@dataclass(frozen=True)
class AdaptationSettings:
    """Estimator settings of the self-tuning PID.

    Attributes
    ----------
    forgetting : RLS forgetting factor (-); 0.98 weighs the last ~50 updates
    dead_zone : prediction errors below this (rad/s) do not update; one encoder quantum at 100 Hz
    excitation : update only if |u(k-1) - w(k-1)| exceeds this (rad/s); 0.5 rad/s
        is an acceleration of about 3.4 rad/s^2 (0.34 m/s^2 at the rim) for the empty robot
    min_speed : ... and |w(k-1)| exceeds this (rad/s)
    variance0 : initial variance of a1 (-)
    variance_max : bound of the variance (the covariance trace)
    time_constant_range : the pole's time constant stays within [nominal / f, nominal * f]
    """

    forgetting: float = 0.98
    dead_zone: float = 0.03
    excitation: float = 0.5
    min_speed: float = 1.0
    variance0: float = 1e-3
    variance_max: float = 1e-3
    time_constant_range: float = 4.0


class AdaptiveWheelPid:
    """The self-tuning PID of one wheel.

    Parameters
    ----------
    nominal
        Model of the nominal robot: the initial estimate, the static gain g
        and the friction offset delta (kept), the centre of the projection bounds.
    design, period, limits, feedforward
        As :class:`~.pid.WheelPid`.
    settings
        Estimator settings.
    """

    def __init__(
        self,
        nominal: WheelModel,
        design: PoleDesign,
        period: float,
        limits: DriverLimits,
        settings: AdaptationSettings = AdaptationSettings(),
        feedforward: bool = True,
    ) -> None:
        self.nominal = nominal
        self.settings = settings
        self.gain = nominal.static_gain
        self.offset = nominal.d / (1.0 + nominal.a1)
        self.pid = WheelPid(nominal, design, period, limits, feedforward)
        f = settings.time_constant_range
        tau = nominal.time_constant  # in samples
        slow, fast = -math.exp(-1.0 / (tau * f)), -math.exp(-f / tau)
        self.rls = RecursiveLeastSquares(
            [nominal.a1],
            [settings.variance0],
            forgetting=settings.forgetting,
            dead_zone=settings.dead_zone,
            trace_max=settings.variance_max,
            lower=[slow],
            upper=[fast],
        )
        self._w1 = 0.0  # w(k-1)
        self._v1 = 0.0  # applied V(k-1)
        self._clipped1 = False
        self._excitation, self._min_speed = settings.excitation, settings.min_speed

    @property
    def model(self) -> WheelModel:
        """The current estimate."""
        return self.pid.model

    def step(self, r_now: float, r_next: float, omega: float) -> float:
        """Adapt on the newest sample, then the PID step (see :meth:`~.pid.WheelPid.step`)."""
        g, w1 = self.gain, self._w1
        sustained = g * self._v1 + self.offset * math.tanh(w1 / SIGN_SPEED)
        surplus = sustained - w1
        if (
            abs(surplus) > self._excitation
            and abs(w1) > self._min_speed
            and not self._clipped1
            and math.isfinite(omega)
            and self.rls.update((surplus,), omega - sustained)
        ):
            a1 = self.rls._theta[0]
            self.pid.set_model(WheelModel(a1, (1.0 + a1) * g, (1.0 + a1) * self.offset))
        v = self.pid.step(r_now, r_next, omega)
        self._clipped1 = self.pid.clipped
        if math.isfinite(omega):
            self._w1 = omega
        self._v1 = v
        return v

"""Slip detection for the high level: the wheels against the body estimate.

Slip detection
--------------
Each driven wheel's rim speed ``R_t w`` (encoders) is compared with the
longitudinal velocity of its contact point from the wheel-independent body
estimate (:mod:`planmpc.control.estimator`): ``u -+ r T_r / 2``. The lateral
velocity ``v`` of the axle midpoint (zero while the tyres grip) shows sideways
sliding. A wheel slips when its slip velocity exceeds

``n_sigma * std + kappa_on * max(|u_i|, v_floor) + encoder resolution``

where ``std`` is the estimate's standard deviation (from the filter's
covariance, itself set by the sensor noise) and ``kappa_on`` a slip ratio
that normal traction never reaches on the tyre model (its force peak lies at a
slip ratio of about 0.1, so grip with margin stays well below ``kappa_on``).
Levels are slow to show a saturating tyre (the slip ratio at the force peak
is only ~3 mu / C, a few per cent on ice, well inside the estimate's noise),
but *changes* are precise: over a short window the body's speed change is the
integral of the accelerometer (noise ~accel_noise sqrt(W T) T), the rim's is
an encoder difference (one count), so the growth of each wheel's slip velocity
over the window is known to a few mm/s. A tyre that saturates under a
sustained demand lets its slip velocity grow without bound, while a gripping
tyre's slip follows its force along the brush curve, ``s ~ F / (k N)`` at small
use, for slip stiffness k per unit load (the tyre's data sheet value; :class:`~planmpc.robot.Tyre`). The window
test therefore compares the growth of each wheel's slip velocity with the
growth the traction explains (forces from the measured accelerations through
:func:`planmpc.quasistatic.body_contact_forces`, the lateral force shared in
proportion to the normal loads), and flags an unexplained growth above
``n_sigma`` of its noise plus ``window_floor``. On ice the tyres saturate at a
slip of only ``3 mu / k`` (a few per cent), so without this compensation the
normal compliance of hard braking in a turn on a dry floor looks the same as
saturation on ice.

The fastest sign of sideways sliding is not the lateral velocity but its
rate: while the tyres hold the turn, the accelerometer's lateral reading is
``u r`` (the axle point's centripetal acceleration); when they saturate the
body slides and ``a_y - u r = dv/dt`` departs from zero at once. Its
threshold is ``n_sigma`` standard deviations of that residual from the
accelerometer and gyro noise (after a short moving average) plus a floor
for the tyres' own lateral compliance.
Hysteresis: ``on_count`` consecutive samples above a threshold switch the
detector on, ``off_count`` samples below ``off_fraction`` of it switch it off.

The friction belief that slip teaches is :mod:`.friction_belief`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..body import MassProperties
from ..quasistatic import body_contact_forces, lateral_share_by_load
from ..robot import Robot

if TYPE_CHECKING:
    from ..problem import Problem
from .estimator import BodyEstimate, YawRateDerivative
from .reference import brush_slip

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class SlipSettings:
    """Thresholds of :class:`SlipDetector`.

    Attributes
    ----------
    n_sigma : multiples of the estimate's standard deviation in the threshold
    kappa_on : slip ratio part of the longitudinal threshold (-)
    beta_on : lateral-to-forward velocity ratio part of the lateral threshold (-)
    v_floor : speed floor of the ratio parts (m/s), for starting and stopping
    encoder_resolution : rim-speed resolution of the encoders (m/s)
    accel_noise, gyro_noise : IMU noise (m/s^2, rad/s) for the lateral-acceleration residual
    residual_window : samples of the residual's moving average
    residual_floor : part of the residual threshold for the tyres' compliance (m/s^2)
    window : samples of the slip-growth window (the window test)
    end_samples : samples averaged at each end of the window
    window_floor : part of the window thresholds for unmodelled tyre behaviour (m/s)
    slip_stiffness : the tyres' slip stiffness per unit load k (-), for the compliance the traction explains
    period : control period (s)
    on_count, off_count : hysteresis sample counts
    off_fraction : the off threshold as a fraction of the on threshold
    """

    n_sigma: float = 4.0
    kappa_on: float = 0.08
    beta_on: float = 0.06
    v_floor: float = 0.25
    encoder_resolution: float = 0.003
    accel_noise: float = 0.05
    gyro_noise: float = 0.005
    residual_window: int = 4
    residual_floor: float = 0.15
    window: int = 20
    end_samples: int = 5
    window_floor: float = 0.02
    slip_stiffness: float = 15.0
    period: float = 0.01
    on_count: int = 3
    off_count: int = 20
    off_fraction: float = 0.6

    @staticmethod
    def for_sensors(
        counts_per_rev: int, period: float, wheel_radius: float, accel_noise: float, gyro_noise: float, **kwargs: Any
    ) -> SlipSettings:
        """Settings for these sensors: one encoder count per control period at the rim, the IMU's noise."""
        return SlipSettings(
            encoder_resolution=2 * math.pi * wheel_radius / (counts_per_rev * period),
            accel_noise=accel_noise,
            gyro_noise=gyro_noise,
            period=period,
            **kwargs,
        )

    @staticmethod
    def for_problem(problem: Problem, period: float) -> SlipSettings:
        """Settings for a problem's sensors and tyres."""
        sensors, robot = problem.sensors, problem.robot
        return SlipSettings.for_sensors(
            sensors.encoder_counts, period, robot.wheel_radius, sensors.accel_noise, sensors.gyro_noise,
            slip_stiffness=robot.tyre.slip_stiffness,
        )

    def window_threshold(self, half_track: float) -> float:
        """Threshold (m/s) of a wheel's slip-velocity growth over the window."""
        m = self.end_samples
        rim = self.encoder_resolution / math.sqrt(6.0 * m)  # difference of two means of m quantised speeds
        body = self.accel_noise * self.period * math.sqrt(self.window)
        yaw = half_track * self.gyro_noise * math.sqrt(2.0 / m)
        return self.n_sigma * math.sqrt(rim * rim + body * body + yaw * yaw) + self.window_floor

    def lateral_window_threshold(self, u: float) -> float:
        """Threshold (m/s) of the lateral velocity's growth over the window."""
        sigma = math.hypot(self.accel_noise, abs(u) * self.gyro_noise) * self.period * math.sqrt(self.window)
        return self.n_sigma * sigma + self.window_floor

    def residual_threshold(self, u: float) -> float:
        """Threshold (m/s^2) of the averaged lateral-acceleration residual at speed u (m/s)."""
        sigma = math.hypot(self.accel_noise, abs(u) * self.gyro_noise) / math.sqrt(self.residual_window)
        return self.n_sigma * sigma + self.residual_floor


@dataclass(frozen=True)
class SlipState:
    """Detector output at one instant.

    Attributes
    ----------
    slipping : any slip (longitudinal or lateral), after hysteresis
    kappa_r, kappa_l : longitudinal slip ratios (-), (R w - u_i) / max(|R w|, |u_i|, v_floor)
    slip_velocity_r, slip_velocity_l : R w - u_i (m/s)
    lateral : lateral velocity of the axle midpoint (m/s)
    excess : largest ratio of a slip velocity to its threshold (-); above 1 counts towards "on"
    """

    slipping: bool
    kappa_r: float
    kappa_l: float
    slip_velocity_r: float
    slip_velocity_l: float
    lateral: float
    excess: float


class SlipDetector:
    """Longitudinal and lateral slip from encoders against the body estimate, with hysteresis."""

    def __init__(self, robot: Robot, settings: SlipSettings = SlipSettings()) -> None:
        self.robot = robot
        self.settings = settings
        self.slipping = False
        self.last_excess = 0.0
        self._above = 0
        self._below = 0
        self._residuals: list[float] = []
        # Window history: rim speeds, gyro, explained slips, integrated body speeds, per sample.
        self._hist: list[tuple[float, ...]] = []
        self._body_u = 0.0
        self._body_v = 0.0
        self._r_dot = YawRateDerivative(settings.period)

    def _compliance(self, est: BodyEstimate, props: MassProperties, mu: float) -> tuple[float, float, float]:
        """Slip velocities (m/s) the traction explains on a floor of friction ``mu``: right and left
        longitudinal (the brush model's inverse), and the lateral velocity of the axle."""
        s = self.settings
        # The IMU at the axle reads a_x = du/dt - v r: the axle point's forward acceleration is a_x + v r.
        r, rd = est.r, self._r_dot.update(est.r)
        f = body_contact_forces(self.robot, props.mass, props.cog, props.yaw_inertia, est.u, r, est.ax + est.v * r, rd)
        n_r, n_l = max(f.n_r, 1.0), max(f.n_l, 1.0)
        half = 0.5 * self.robot.track
        fy_r = lateral_share_by_load(f.fy, n_r, n_l, max)  # n_r, n_l >= 1: the floor never applies
        sxr, syr = brush_slip(f.fx_r, fy_r, n_r, mu, s.slip_stiffness)
        sxl, _ = brush_slip(f.fx_l, f.fy - fy_r, n_l, mu, s.slip_stiffness)
        ur, ul = abs(est.u + r * half), abs(est.u - r * half)
        return float(sxr) * ur, float(sxl) * ul, -float(syr) * abs(est.u)

    def _window_excess(
        self, rim_r: float, rim_l: float, est: BodyEstimate, half: float, props: MassProperties, mu: float
    ) -> float:
        """Largest unexplained slip growth over the window, as a fraction of its threshold.

        Each quantity is averaged over ``end_samples`` samples at both ends of the
        window, which removes the wheels' resonance on the tyre compliance (tens
        of hertz, excited by encoder quantisation at low speed) from the test.
        """
        s = self.settings
        T = s.period
        self._body_u += (est.ax + est.v * est.r) * T  # integrated accelerometer: body speed up to a constant
        self._body_v += (est.ay - est.u * est.r) * T
        self._hist.append((rim_r, rim_l, est.r, *self._compliance(est, props, mu), self._body_u, self._body_v))
        if len(self._hist) <= s.window:
            return 0.0
        del self._hist[0]
        m = s.end_samples
        # column means in numpy's order of summation (row by row), without its per-call cost
        first = [sum(col) / m for col in zip(*self._hist[:m])]
        last = [sum(col) / m for col in zip(*self._hist[-m:])]
        r0, l0, g0, cr0, cl0, cv0, u0, v0 = first
        r1, l1, g1, cr1, cl1, cv1, u1, v1 = last
        du, dr = u1 - u0, g1 - g0
        grow_r = (r1 - r0) - (du + half * dr) - (cr1 - cr0)
        grow_l = (l1 - l0) - (du - half * dr) - (cl1 - cl0)
        thr = s.window_threshold(half)
        lateral = abs((v1 - v0) - (cv1 - cv0)) / s.lateral_window_threshold(est.u)
        return float(max(abs(grow_r) / thr, abs(grow_l) / thr, lateral))

    def update(
        self,
        omega_r: float,
        omega_l: float,
        est: BodyEstimate,
        props: MassProperties | None = None,
        mu: float = 0.8,
    ) -> SlipState:
        """One sample.

        Parameters
        ----------
        omega_r, omega_l
            Encoder wheel speeds (rad/s).
        est
            The wheel-independent body estimate.
        props
            Mass properties with the loads on board (default: the empty robot).
        mu
            The friction the floor is believed to have here (the map's estimate): the tyres'
            compliance on it is what the window test expects.
        """
        props = props or self.robot.mass_properties
        s, R, half = self.settings, self.robot.wheel_radius, 0.5 * self.robot.track
        excess = 0.0
        kappas, slips = [], []
        for omega, u_i in ((omega_r, est.u + est.r * half), (omega_l, est.u - est.r * half)):
            rim = R * omega
            dv = rim - u_i
            slips.append(dv)
            kappas.append(dv / max(abs(rim), abs(u_i), s.v_floor))
            thr = s.n_sigma * est.std_u + s.kappa_on * max(abs(u_i), s.v_floor) + s.encoder_resolution
            excess = max(excess, abs(dv) / thr)
        thr_lat = s.n_sigma * est.std_v + s.beta_on * max(abs(est.u), s.v_floor)
        excess = max(excess, abs(est.v) / thr_lat)
        res = self._residuals
        res.append(est.ay - est.u * est.r)
        if len(res) > s.residual_window:
            del res[0]
        excess = max(excess, abs(sum(res) / len(res)) / s.residual_threshold(est.u))
        excess = max(excess, self._window_excess(R * omega_r, R * omega_l, est, half, props, mu))
        if not math.isfinite(excess):
            excess = 0.0
        self.last_excess = excess
        if excess > 1.0:
            self._above += 1
            self._below = 0
        elif excess < s.off_fraction:
            self._below += 1
            self._above = 0
        else:
            self._above = self._below = 0
        if not self.slipping and self._above >= s.on_count:
            self.slipping = True
        elif self.slipping and self._below >= s.off_count:
            self.slipping = False
        return SlipState(self.slipping, kappas[0], kappas[1], slips[0], slips[1], est.v, excess)

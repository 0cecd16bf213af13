"""An active traction test before a fast curve while the floor is unproven: a short braking pulse.

Why
---
A patch met at cruise on a straight gives no evidence: the tyres deliver
little force there, far inside any friction circle, and neither the slip
detector (:mod:`.slip`) nor the belief (:mod:`.friction_belief`) can tell ice
from a dry floor until the curve asks for the force. By then the robot is in
the curve at the prior's speed, and no reaction holds the path: on the 42
hardest training scenarios of ``ice-on-curves`` (1000-1199) the slip evidence
came 0.3-1.1 s after the axle reached the patch, and the controller handed
the patch's true mu at that instant (``perfect-detection``) erred 0.088 m on
average against the learning controller's 0.154 m.

What
----
While the robot is on a straight with a curve's entry at most ``lookahead``
ahead, the curve at today's speed asks more than ``demand_floor`` g of
lateral acceleration, the belief at the robot is still (nearly) the prior, no
slip is seen and no patch has been met yet, both wheel references are
lowered by a triangular pulse: the wheel-speed offset rises at ``a / R`` and
falls back within ``duration``, ``a = clip(scale u^2 kappa, a_min, a_max)``
the braking it tests (m/s^2), and no more than what uses ``prior_use`` of the
driven wheels' friction on the prior floor (a test that nearly saturates a
dry floor's tyres shows slip there too); one pulse every ``duration + interval``. A
floor that carries the curve's lateral demand with the margin ``scale``
passes the pulse without slip; one that does not saturates the tyres, and the
detector sees it then, on the straight, where braking for the curve still has
all the friction. The pulse costs about ``a duration^2 / 4`` of progress (1
cm at 4 m/s^2) and a moment of braking the tracker takes back.

Assumptions: the curve's demand is the point mass's ``u^2 kappa`` at the
robot's present speed (the plan may still brake before the curve: the test
then asks more than the curve will, the safe side); the pulse is the same on
both wheels (no yaw moment); once a patch has been met the floor has shown
what it holds and the curves ahead are driven with caution
(:mod:`.curve_hazard`), so no more tests are made.

The settings were chosen on training scenarios only. ``scale`` 1.0 (a test
at the curve's own demand) passed where the curve then slid: the NMPC turns
in ahead of the arc and brakes into it, asking more than ``u^2 kappa``; on the
42 hardest curve-entry scenarios of ``ice-on-curves`` 1000-1199 the mean max
error went 0.154 -> 0.144 m with 1.0 and -> 0.130 m with 1.6 (``a_min`` 1.5).
Shipped (with the wheel PIDs' adaptation held through the pulses), on
``ice-on-curves`` 1000-1099: max error p50 / p90 / mean 0.035 / 0.247 / 0.083
-> 0.024 / 0.143 / 0.065 m (24 better, 5 worse by more than 2 cm); ``mixed``
1000-1059: 0.040 / 0.280 / 0.114 -> 0.039 / 0.294 / 0.104 m (11 better, 7
worse; two runs within 0.5 s of the time limit went past it).
Testing again after a patch had been met was no better on ``mixed`` (mean
0.106 m against 0.102 m), hence ``patch_seen``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..body import MassProperties
from ..geometry import Path
from ..quasistatic import GRAVITY, body_contact_forces
from ..robot import Robot


@dataclass(frozen=True)
class ProbeSettings:
    """When and how hard the traction test brakes.

    Attributes
    ----------
    scale : the test's braking over the next curve's lateral demand ``u^2 kappa`` (-): its margin
    a_min, a_max : bounds of the tested braking (m/s^2)
    prior_use : ... and at most the braking that uses this share of the driven wheels' friction on the
        prior floor (-): a test that nearly saturates a dry floor's tyres shows slip there too (at 4 m/s^2 the
        paper's cart uses 0.93 of mu 0.8, and the detector then saw a patch on a dry floor)
    duration : length of one pulse (s)
    interval : pause between pulses (s)
    lookahead : a test is made only this close (m) to the next curve's entry
    settle : ... and only if the pulse ends this long (s) before the robot reaches the entry at its speed:
        a pulse that spills into the turn-in disturbs it (the wheels ring on their tyres, and the detector
        saw a patch on a dry floor)
    demand_floor : curves asking at most this many g of lateral acceleration are not tested (-)
    gate : the belief at the robot must be at least this fraction of the prior (-)
    time_reserve : a test is made only while the plan ends at least this long (s) before the run's time
        limit (a test, and the caution it may start, spend spare time only)
    adaptation_hold : the wheels' self-tuning estimators skip the pulse and this long (s) after it
        (:meth:`TractionProbe.holds_adaptation`)
    """

    scale: float = 1.6
    a_min: float = 1.5
    a_max: float = 4.0
    prior_use: float = 0.5
    duration: float = 0.10
    interval: float = 0.20
    lookahead: float = 1.2
    settle: float = 0.2
    demand_floor: float = 0.12
    gate: float = 0.95
    time_reserve: float = 2.0
    adaptation_hold: float = 0.2

    def __post_init__(self) -> None:
        if not (
            self.scale > 0 and 0 < self.a_min <= self.a_max and 0 < self.prior_use < 1 and self.duration > 0
            and self.interval >= 0 and self.adaptation_hold >= 0
        ):
            raise ValueError(f"invalid traction probe settings: {self}")


class TractionProbe:
    """Decides when to test and gives the wheel-speed offset of the pulse under way.

    Parameters
    ----------
    path
        The path driven (its straights and arcs).
    robot
        The robot (its wheel radius and contact geometry).
    mu_prior
        The floor's nominal mu (-): the belief a test must still have.
    settings
        When and how hard.
    """

    def __init__(self, path: Path, robot: Robot, mu_prior: float, settings: ProbeSettings = ProbeSettings()) -> None:
        self.settings = settings
        self._bounds = np.asarray(path.boundaries, dtype=float)
        self._kappa = np.abs(np.asarray(path.curvatures, dtype=float))
        self._robot = robot
        self._radius = robot.wheel_radius
        self._mu_prior = mu_prior
        self._t0 = -np.inf  # start of the last pulse (s)
        self._accel = 0.0  # its tested braking (m/s^2)
        self.count = 0

    def next_curve(self, s: float) -> tuple[float, float] | None:
        """(distance to the entry (m), |curvature| (1/m)) of the next arc, from a straight at ``s``; None in an arc or past the last."""
        i = int(np.searchsorted(self._bounds, s, side="right") - 1)
        kappa = self._kappa
        if i < 0 or i >= len(kappa) or kappa[i] != 0.0:
            return None
        ahead = np.flatnonzero(kappa[i + 1 :] != 0.0)
        if ahead.size == 0:
            return None
        j = i + 1 + int(ahead[0])
        return float(self._bounds[j]) - s, float(kappa[j])

    def braking_cap(self, speed: float, props: MassProperties) -> float:
        """The braking (m/s^2) that uses ``prior_use`` of the driven wheels' friction on the prior floor.

        Straight-line braking at ``speed`` (m/s) with the loads on board: the normal loads of the three-contact
        statics (:func:`planmpc.quasistatic.body_contact_forces`, load transfer to the castor included),
        solved for ``m a = prior_use mu_0 (N_r + N_l)`` by fixed-point steps (the loads change little with a).
        """
        target = self.settings.prior_use * self._mu_prior
        a = target * GRAVITY
        for _ in range(4):
            f = body_contact_forces(self._robot, props.mass, props.cog, props.yaw_inertia, speed, 0.0, -a, 0.0)
            a = target * max(float(f.n_r + f.n_l), 0.0) / props.mass
        return a

    def update(
        self, t: float, s: float, speed: float, mu_belief: float, props: MassProperties, *,
        slipping: bool, patch_seen: bool, time_spare: float,
    ) -> bool:
        """One control period: start a pulse at time ``t`` (s) if one is due; True if it started.

        ``s`` the progress (m), ``speed`` the estimated forward speed (m/s), ``mu_belief`` the belief at the
        robot (-), ``props`` the mass properties with the loads on board, ``slipping`` the detector's verdict,
        ``patch_seen`` whether the belief has met a patch, ``time_spare`` how long (s) before the run's time
        limit the plan ends.
        """
        cfg = self.settings
        if t - self._t0 < cfg.duration + cfg.interval or slipping or patch_seen or time_spare < cfg.time_reserve:
            return False
        if mu_belief < cfg.gate * self._mu_prior:
            return False
        curve = self.next_curve(s)
        if curve is None or curve[0] > cfg.lookahead or curve[0] < speed * (cfg.duration + cfg.settle):
            return False
        demand = speed * speed * curve[1]
        if demand <= cfg.demand_floor * GRAVITY:
            return False
        accel = min(max(cfg.scale * demand, cfg.a_min), cfg.a_max, self.braking_cap(speed, props))
        self._t0, self._accel = t, accel
        self.count += 1
        return True

    def offset(self, t: float) -> float:
        """The wheel-speed reduction (rad/s) of the pulse at time ``t`` (s), the same on both wheels; 0 outside one."""
        x = t - self._t0
        T = self.settings.duration
        if not 0.0 < x < T:
            return 0.0
        return self._accel / self._radius * (x if x <= 0.5 * T else T - x)

    def holds_adaptation(self, t: float) -> bool:
        """True from a pulse's start until ``adaptation_hold`` (s) after its end: the wheel PIDs do not adapt then.

        The pulse is the test's, not the robot's: a 0.1 s dip of the reference excites the wheel where its
        first-order model is least true (the tyre's compliance, and on a patch a wheel nearly free of the
        body), and an estimate learnt there tracks the plan's slower ramps worse. On the training scenarios
        ``ice-on-curves`` 1000-1099, learning through the pulses cost max error p50 / p90 / mean 0.024 /
        0.143 / 0.065 -> 0.030 / 0.197 / 0.072 m.
        """
        return 0.0 <= t - self._t0 <= self.settings.duration + self.settings.adaptation_hold

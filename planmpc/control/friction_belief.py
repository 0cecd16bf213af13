"""What the high level believes of the floor: friction along the path, built from evidence.

The floor model
---------------
The floor has a nominal friction ``mu_0`` (the prior: what the robot was told)
and patches of lower friction whose positions are unknown. Two kinds of
evidence reach the robot, both from the measured accelerations (the
accelerometer moved to the CoG, :func:`traction_use`):

- **slip** (the detector, :mod:`.slip`, says the tyres saturate): while
  saturated the driven tyres deliver their friction limit, so the traction
  they show, ``m |a_cog| / (N_r + N_l)``, *is* the floor's mu there (its peak
  over the event: lower readings mean the controller backed off, not that the
  floor changed). The belief there is that value, with an uncertainty from
  the readings' spread and the model (castor rolling resistance neglected;
  when only one wheel saturates this underestimates mu, the safe side);
- **grip** (the tyres deliver clearly more than the patch seen before could
  give, whatever the detector still says): the floor there has at least that
  friction, so the patch has ended; the belief from there on is the prior
  again, at once.

Where there is no evidence, the belief ahead of the last slip relaxes to the
prior with distance: ``mu(s) = mu_0 - (mu_0 - mu_e) exp(-(s - s_e) / l)``,
``s_e`` the last slip position. This is the mean of a floor whose patches end
as a memoryless process with mean remaining length ``l``
(:attr:`BeliefSettings.relaxation_length`): the chance that the floor ``d``
ahead is still the patch is ``exp(-d / l)``. The belief's standard deviation
is that mixture's (:meth:`FrictionBelief.std_at`). ``l`` is 3 m by default:
the floors' patches (puddles, polished or icy stretches of one to a few
metres) are as likely to go on over the NMPC's look-ahead (1.5 s at up to
2 m/s) as to end within it. The two ways of being wrong do not cost the same:
a belief that ends a patch too soon sends the robot into the rest of it at
speed, one that keeps it too long costs speed only, because the NMPC's first
stages ask for the force that holds the path whatever the belief says
(:attr:`.nmpc.settings.NmpcSettings.belief_stage`), and the grip that shows
then ends the patch at once. For the same reason the controller plans with
the mean less one standard deviation (:attr:`BeliefSettings.caution`): on
the patch-or-prior mixture that is the patch's own mu until the patch is
more likely over than not (``exp(-d / l) = 1/2``, ``d = l ln 2``, about 2 m
past the last slip), then it rises to the prior. Nothing is kept for a fixed
distance, and slip on a straight does not make the dry curve after it ice:
the belief comes back as the robot goes on without slipping, and at once when
the tyres show grip.

Besides the learned belief (:class:`FrictionBelief`, the ``combined``
controller), :class:`NominalBelief` is the friction-blind ablation's (the
prior everywhere, ``nmpc``), :class:`TouchOracleBelief` is handed each patch's
true mu the instant a wheel touches it (``perfect-detection``: detection
delay removed, reaction kept) and :class:`ClairvoyantBelief` knows the whole
floor from the start (``clairvoyant``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..body import MassProperties
from ..quasistatic import body_contact_forces
from ..robot import Robot
from ..surface import Patch, Surface
from .estimator import BodyEstimate, YawRateDerivative

FloatArray = NDArray[np.float64]


class FrictionBeliefLike(Protocol):
    """What the high level asks of a friction belief."""

    version: int  # grows whenever the belief changes enough to replan
    estimates: bool  # False for a belief that only repeats the prior (it estimates nothing)

    def update(
        self, s: float, wheel_s: tuple[float, float], slipping: bool, est: BodyEstimate, props: MassProperties, saturated: bool | None = None
    ) -> None:
        """One control period: the robot's progress (m), its wheels' (m), the detector's verdict, the estimate.

        ``slipping`` is the detector's verdict (with its hysteresis); ``saturated`` whether a slip cue is
        above its threshold at this very sample (default: ``slipping``).
        """
        ...

    def mu_at(self, s: float) -> float:
        """The believed mu at arc length ``s`` (m)."""
        ...

    def mu_along(self, s: ArrayLike) -> FloatArray:
        """The believed mu at arc lengths ``s`` (m), vectorised."""
        ...

    def surface(self) -> Surface:
        """The belief as a piecewise-constant floor for the planner."""
        ...

    def worst_seen(self) -> float | None:
        """The lowest friction of the patches met so far (-); None before any, or for a belief that needs no caution."""
        ...


def traction_use(robot: Robot, est: BodyEstimate, props: MassProperties, r_dot: float) -> float:
    """The friction the driven tyres use now: ``m |a_cog| / (N_r + N_l)`` (-).

    The accelerometer (at the axle point) moved to the CoG with the gyro's yaw
    rate and its derivative ``r_dot`` (rad/s^2); the normal loads from the
    three-contact statics of :mod:`planmpc.quasistatic` at that acceleration.
    """
    xg, yg, _ = props.cog
    r = est.r
    # The IMU reads the axle point's acceleration: a_x = du/dt - v r; the no-slip kinematics' a is a_x + v r.
    f = body_contact_forces(robot, props.mass, props.cog, props.yaw_inertia, est.u, r, est.ax + est.v * r, r_dot)
    n_axle = f.n_r + f.n_l
    agx = est.ax - r_dot * yg - r * r * xg
    agy = est.ay + r_dot * xg - r * r * yg
    if not n_axle > 1.0:
        return math.inf
    return props.mass * math.hypot(agx, agy) / float(n_axle)


@dataclass(frozen=True)
class BeliefSettings:
    """Settings of :class:`FrictionBelief`.

    Attributes
    ----------
    relaxation_length : mean remaining length (m) of a patch after the last slip: the distance over which
        the belief ahead of it relaxes to the prior (see the module's floor model)
    behind : the slip evidence starts this far (m) before the first slip seen (detection lags the patch's edge)
    learn_below : slip teaches only when its mu is below this fraction of the prior (hard braking on the
        nominal floor, seen by the detector as slip, teaches nothing)
    settle_samples : samples of a slip event skipped before its readings count (the tyres reach their peak)
    smoothing : exponential smoothing factor of the traction readings (0..1, per sample)
    mu_floor : lowest mu the belief holds (-)
    change_fraction : relative change of an event's mu that counts as new evidence (replanning)
    grip_factor : traction above this multiple of the last patch's mu is evidence of grip ...
    grip_samples : ... when it lasts this many consecutive samples
    mature_samples : readings of a slip event before its mu is judged against later traction
    model_error : relative error of a slip reading from the model (castor, load transfer, one wheel saturated)
    caution : the belief the controller plans with is the mean minus this many standard deviations (never
        below the patch's own mu): 0 plans with the mean; 1 (the default) holds the patch's mu until the
        patch is more likely over than not (see the module's floor model). On the sweep's training
        scenarios (ice-on-curves 1012-1059, wet-braking-zones and mixed 1000-1011) it cut the mean max
        error on ice from 0.092 to 0.086 m and kept icy-arcs' long icy arcs at 0.03 m (0.58 m with 0)
    """

    relaxation_length: float = 3.0
    behind: float = 0.3
    learn_below: float = 0.9
    settle_samples: int = 2
    smoothing: float = 0.15
    mu_floor: float = 0.05
    change_fraction: float = 0.1
    grip_factor: float = 1.3
    grip_samples: int = 5
    mature_samples: int = 10
    model_error: float = 0.05
    caution: float = 1.0


@dataclass
class SlipEvidence:
    """A stretch of floor where the tyres were seen to saturate.

    Attributes
    ----------
    s_start, s_last : from just before the first slip to the last one (m)
    mu : the friction the tyres delivered there (-)
    std : its standard deviation (-)
    s_grip : where grip was seen after it (m), None until then: the patch has ended there
    """

    s_start: float
    s_last: float
    mu: float
    std: float
    s_grip: float | None = None


@dataclass
class FrictionBelief:
    """The friction belief learned from slip and grip (the ``combined`` controller's).

    Parameters
    ----------
    robot
        Geometry for the normal loads.
    mu_prior
        The floor's nominal mu.
    period
        Control period (s).
    settings
        See :class:`BeliefSettings`.
    """

    robot: Robot
    mu_prior: float
    period: float
    settings: BeliefSettings = field(default_factory=BeliefSettings)
    version: int = 0
    estimates: bool = True
    evidence: list[SlipEvidence] = field(default_factory=list)
    last_use: float = 0.0
    _r_dot: YawRateDerivative | None = None
    _smooth: float | None = None
    _event_samples: int = 0
    _event_start: float = 0.0
    _event_peak: float | None = None
    _event_readings: list[float] = field(default_factory=list)
    _event_evidence: SlipEvidence | None = None
    _event_closed: bool = False
    _event_mature: float | None = None
    _grip_count: int = 0

    def __post_init__(self) -> None:
        self._r_dot = YawRateDerivative(self.period)

    # -- evidence ------------------------------------------------------------
    def update(
        self, s: float, wheel_s: tuple[float, float], slipping: bool, est: BodyEstimate, props: MassProperties, saturated: bool | None = None
    ) -> None:
        """One control period at progress ``s`` (m) with the detector's verdict.

        A slip event lasts as long as the detector says (its hysteresis); its readings and the extent of
        its evidence count only the samples where a cue is above its threshold (``saturated``): once the
        tyres grip again, the detector's verdict lingers, and the traction it then shows is the grip's,
        not the patch's.
        """
        assert self._r_dot is not None
        saturated = slipping if saturated is None else saturated
        use = traction_use(self.robot, est, props, self._r_dot.update(est.r))
        cfg = self.settings
        if math.isfinite(use):
            self._smooth = use if self._smooth is None else self._smooth + cfg.smoothing * (use - self._smooth)
        self.last_use = self._smooth or 0.0
        gripping = self._grip(s)
        if slipping and saturated and not gripping and not self._event_closed:
            self._slip(s, use)
        if not slipping:
            self._end_event()

    def _slip(self, s: float, use: float) -> None:
        """A saturated sample of a slip event: its traction is the floor's mu."""
        cfg = self.settings
        self._event_samples += 1
        if self._event_samples == 1:
            self._event_start = s
        if self._event_samples <= cfg.settle_samples or self._smooth is None or not math.isfinite(use):
            return
        self._event_readings.append(use)
        peak = max(self._smooth, cfg.mu_floor) if self._event_peak is None else max(self._event_peak, self._smooth)
        if self._event_mature is not None:
            # Once the event has measured the patch, later readings refine it a little, never ratchet it up:
            # a steady climb is the tyres gripping again (off the patch), which the grip test judges.
            peak = min(peak, (1.0 + cfg.change_fraction) * self._event_mature)
        elif len(self._event_readings) >= cfg.mature_samples:
            self._event_mature = peak
        self._event_peak = peak
        if peak >= cfg.learn_below * self.mu_prior:
            return
        readings = np.asarray(self._event_readings)
        spread = float(np.std(readings)) / math.sqrt(len(readings)) if len(readings) > 1 else 0.0
        std = math.hypot(spread, cfg.model_error * peak)
        ev = self._event_evidence
        if ev is None:
            last = self.evidence[-1] if self.evidence else None
            if last is not None and last.s_grip is None and s <= last.s_last + cfg.relaxation_length:
                ev = last  # the same patch, seen again: it extends
            else:
                ev = SlipEvidence(max(0.0, self._event_start - cfg.behind), s, peak, std)
                self.evidence.append(ev)
                self.version += 1
            self._event_evidence = ev
        changed = abs(peak - ev.mu) > cfg.change_fraction * ev.mu
        ev.s_last, ev.mu, ev.std = max(ev.s_last, s), peak, std
        if changed:
            self.version += 1

    def _end_event(self) -> None:
        self._event_samples = 0
        self._event_peak = None
        self._event_readings = []
        self._event_evidence = None
        self._event_closed = False
        self._event_mature = None

    def _grip(self, s: float) -> bool:
        """Traction well above what the last patch could give: the patch has ended (True once seen).

        Checked at every sample, also while the detector's verdict still lingers after a slip (its
        windows remember the slip for a while): relative to the patch's mu, not to the relaxed belief,
        since the controller never asks for more than the belief allows, but as the belief relaxes it
        asks for more than the patch could give. While the event that measures the patch is still young
        (fewer than ``mature_samples`` readings) its mu is still rising to the peak and is not judged.
        """
        if not self.evidence:
            return False
        ev = self.evidence[-1]
        if ev.s_grip is not None:
            return False
        young = self._event_evidence is ev and self._event_mature is None
        if not young and self._smooth is not None and self._smooth > max(self.settings.grip_factor * ev.mu, ev.mu + 3.0 * ev.std):
            self._grip_count += 1
            if self._grip_count >= self.settings.grip_samples:
                ev.s_grip = max(s, ev.s_start)
                ev.s_last = min(ev.s_last, ev.s_grip)
                self._event_closed = True  # the rest of this event is grip, not the patch
                self.version += 1
                return True
        else:
            self._grip_count = 0
        return False

    # -- belief --------------------------------------------------------------
    def _governing(self, s: float) -> SlipEvidence | None:
        """The latest evidence at or behind ``s``."""
        for ev in reversed(self.evidence):
            if ev.s_start <= s:
                return ev
        return None

    def mean_at(self, s: float) -> float:
        """The belief's mean at arc length ``s`` (m)."""
        ev = self._governing(s)
        if ev is None:
            return self.mu_prior
        if s <= ev.s_last:
            return ev.mu
        if ev.s_grip is not None and s >= ev.s_grip:
            return self.mu_prior
        return self.mu_prior - (self.mu_prior - ev.mu) * math.exp(-(s - ev.s_last) / self.settings.relaxation_length)

    def mu_at(self, s: float) -> float:
        """The mu the controller plans with at arc length ``s`` (m): the mean, less ``caution`` deviations."""
        mean = self.mean_at(s)
        k = self.settings.caution
        if k <= 0.0:
            return mean
        ev = self._governing(s)
        floor = ev.mu if ev is not None else self.mu_prior
        return max(floor, mean - k * self.std_at(s))

    def std_at(self, s: float) -> float:
        """The belief's standard deviation at ``s`` (m): the patch-or-prior mixture's (the prior taken as exact)."""
        ev = self._governing(s)
        if ev is None or (ev.s_grip is not None and s >= ev.s_grip):
            return 0.0
        p = 1.0 if s <= ev.s_last else math.exp(-(s - ev.s_last) / self.settings.relaxation_length)
        gap = self.mu_prior - ev.mu
        return math.sqrt(p * ev.std**2 + p * (1.0 - p) * gap * gap)

    def evidence_at(self, s: float) -> float | None:
        """The mu slip taught at ``s`` (m) where ``s`` lies on a patch's evidence (start to last slip), else None."""
        ev = self._governing(s)
        if ev is None or s > ev.s_last:
            return None
        return ev.mu

    def mu_along(self, s: ArrayLike) -> FloatArray:
        """The believed mu at arc lengths ``s`` (m), vectorised."""
        arr = np.asarray(s, dtype=float)
        if not self.evidence:
            return np.full(arr.shape, self.mu_prior)
        return np.vectorize(self.mu_at, otypes=[float])(arr)

    def worst_seen(self) -> float | None:
        """The lowest mu slip has taught so far (-), None before any slip evidence."""
        return min((ev.mu for ev in self.evidence), default=None)

    def surface(self) -> Surface:
        """The belief as patches for the planner: each evidence, then its relaxation in steps of l / 4.

        Each step holds the relaxation's value at its start (the lower end: a plan
        on this floor never asks for more than the belief); the steps stop where the
        belief is within 1 % of the prior.
        """
        patches: list[Patch] = []
        step = 0.25 * self.settings.relaxation_length
        for i, ev in enumerate(self.evidence):
            patches.append(Patch(ev.s_start, max(ev.s_last, ev.s_start + 1e-3), ev.mu))
            stop = self.evidence[i + 1].s_start if i + 1 < len(self.evidence) else math.inf
            if ev.s_grip is not None:
                stop = min(stop, ev.s_grip)
            a = ev.s_last
            while a < stop:
                mu = self.mu_at(a + 1e-9)
                if mu >= 0.99 * self.mu_prior:
                    break
                b = min(a + step, stop)
                patches.append(Patch(a, b, mu))
                a = b
        return Surface(self.mu_prior, tuple(patches))


@dataclass
class NominalBelief:
    """The prior everywhere: the friction-blind ablation (``nmpc``)."""

    mu_prior: float
    version: int = 0
    estimates: bool = False

    def update(
        self, s: float, wheel_s: tuple[float, float], slipping: bool, est: BodyEstimate, props: MassProperties, saturated: bool | None = None
    ) -> None:
        """Learns nothing."""

    def mu_at(self, s: float) -> float:
        """The prior."""
        return self.mu_prior

    def mu_along(self, s: ArrayLike) -> FloatArray:
        """The prior, vectorised."""
        return np.full(np.shape(s), self.mu_prior)

    def surface(self) -> Surface:
        """The nominal floor."""
        return Surface(self.mu_prior)

    def worst_seen(self) -> float | None:
        """Nothing is ever seen."""
        return None


@dataclass
class TouchOracleBelief:
    """Each patch's true mu, handed over the instant a wheel touches it (``perfect-detection``).

    Parameters
    ----------
    truth
        The true floor (the problem's surface).
    """

    truth: Surface
    version: int = 0
    estimates: bool = True
    known: list[Patch] = field(default_factory=list)
    _surface: Surface | None = None

    @property
    def mu_prior(self) -> float:
        """The nominal mu."""
        return self.truth.mu

    def update(
        self, s: float, wheel_s: tuple[float, float], slipping: bool, est: BodyEstimate, props: MassProperties, saturated: bool | None = None
    ) -> None:
        """Learn every patch under a wheel now."""
        for patch in self.truth.patches:
            if patch not in self.known and any(patch.s_start <= w < patch.s_end for w in wheel_s):
                self.known.append(patch)
                self._surface = Surface(self.truth.mu, tuple(self.known))
                self.version += 1

    def worst_seen(self) -> float | None:
        """The lowest mu of the patches touched so far (-), None before any."""
        return min((p.mu for p in self.known), default=None)

    def surface(self) -> Surface:
        """The patches touched so far."""
        if self._surface is None:
            self._surface = Surface(self.truth.mu)
        return self._surface

    def mu_at(self, s: float) -> float:
        """The true mu where a touched patch lies, the prior elsewhere."""
        return float(self.surface().mu_at_s(s))

    def mu_along(self, s: ArrayLike) -> FloatArray:
        """Vectorised :meth:`mu_at`."""
        return self.surface().mu_at_s(s)


@dataclass
class ClairvoyantBelief:
    """The whole true floor from the start (``clairvoyant``): an upper reference, not a controller anyone can have."""

    truth: Surface
    version: int = 0
    estimates: bool = True

    @property
    def mu_prior(self) -> float:
        """The nominal mu."""
        return self.truth.mu

    def update(
        self, s: float, wheel_s: tuple[float, float], slipping: bool, est: BodyEstimate, props: MassProperties, saturated: bool | None = None
    ) -> None:
        """Nothing to learn."""

    def surface(self) -> Surface:
        """The true floor."""
        return self.truth

    def worst_seen(self) -> float | None:
        """None: knowing where every patch lies, it needs no caution about where the next one may be."""
        return None

    def mu_at(self, s: float) -> float:
        """The true mu."""
        return float(self.truth.mu_at_s(s))

    def mu_along(self, s: ArrayLike) -> FloatArray:
        """The true mu, vectorised."""
        return self.truth.mu_at_s(s)

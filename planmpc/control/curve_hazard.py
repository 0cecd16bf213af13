"""Caution in the curves ahead once the floor has shown a patch: the re-timing's hazard floor.

The floor model of :mod:`.friction_belief` has patches at unknown places. Slip
evidence tells where one patch lies and how slippery it is; it also tells that
*this* floor has patches that slippery. A patch that begins at a curve's entry
(or inside it) cannot be detected before the driven wheels are on it, at the
curve's speed, and from there no reaction holds the path when the patch cannot
carry that speed's lateral force: handed the patch's true mu the instant a
wheel touched it (``perfect-detection``), the combined controller still left
the path by 0.3-1.6 m on 9 of the 12 ``mixed`` scenarios (0-199) that it did
not complete (ae470cf's store); 8 of those 12 had met an earlier patch.

So once a patch of mu ``mu_seen`` (the lowest seen) has been met, the re-timed
plan drives every curve ahead at the speed a patch of ``mu_seen`` could carry,
where the belief allows more. This shapes the plan only, the NMPC's speed
preference; its friction circles stay at the belief, so on a dry curve it may
still use the grip it has to hold the path (the belief's evidence is not
stretched over the curve). The cost is time in the curves after a patch,
never path accuracy.

A curve too close to brake for (from the robot's speed down to the hazard
speed, at ``brake_share`` of the believed friction where the robot is) keeps
the belief's friction: demanding the braking there would ask for more than the
floor gives, which is what slides a robot wide. And caution spends only spare
time: the controller (:class:`.high_level.HighLevelController`) takes a
cautious plan only when it still ends ``time_reserve`` before the run's time
limit; when the full cap does not fit, it raises the cap towards the prior
until one fits (``grade_steps`` bisection steps), and plans on the belief
alone only when even the mildest cap tried does not fit. On a long course the
caution is then spread thinner rather than dropped.

Before any patch has been met the floor is unproven: a patch may begin at
the very next curve's entry, where (above) it is found too late. So, unless
``unproven`` is None, the controller plans its first plan the same way as if a
patch of ``unproven`` times the prior mu had been met already (the lowest of
that and the patches met is the hazard's mu from then on). On the families of
generated scenarios most of combined's remaining error was speed in tight
curves entered on ice found at the entry; this caution costs time only in
curves tighter than what ``unproven * mu_0`` carries (``sqrt(mu g R)``: 1.5 m/s
at R = 1 m for mu 0.24) and only while the time reserve allows it. It is a choice
of path accuracy over speed, which the planners' optimum (how fast the robot
*can* drive the path) does not make.

Assumptions: a point-mass estimate of the hazard speed (``sqrt(mu g R)``) is
used only to judge whether a curve is far enough ahead; the plan itself comes
from the optimal planner on the resulting floor, with its full traction model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..geometry import Path
from ..quasistatic import GRAVITY
from ..surface import Patch, Surface


@dataclass(frozen=True)
class HazardSettings:
    """Settings of the curve hazard.

    Attributes
    ----------
    blend : the curves are capped at ``mu_seen + blend * (mu_0 - mu_seen)`` (0: the worst patch seen; 1: no cap)
    brake_share : fraction of the believed friction (at the robot) counted on to brake for a curve ahead (-)
    margin : extra distance (m) before a curve's entry that the braking must leave
    time_reserve : a cautious plan is taken only if it ends this long (s) before the run's time limit
        (caution spends spare time, never the time a recovery may need)
    grade_steps : when the plan capped at the hazard's mu does not end in time, bisection steps on a cap
        raised towards the prior mu, the most cautious that fits kept (0: all or nothing, the belief's
        plan when the full cap does not fit)
    unproven : before (and after) any patch has been met, the curves are also capped at this fraction of
        the prior mu (-); None: no caution until a patch is met. The default, 0.3, is mu 0.24 on a floor of
        0.8, chosen with the graded caution (``grade_steps``) on training scenarios (seed 0): against
        6efe183's 0.375, max error p50 / p90 on ice-on-curves 1000-1059 0.020 / 0.124 -> 0.016 / 0.078 m
        (12 better by > 2 cm, none worse, +0.4 s a run; 1046 now times out), mixed 1000-1059 0.025 / 0.216
        -> 0.021 / 0.135 (12 better, 1 worse), loads 1000-1099 0.022 / 0.067 -> 0.017 / 0.045 (13 better,
        none worse), wet-braking-zones 1000-1059 0.025 / 0.047 -> 0.020 / 0.040 (2 better, 1 worse).
        0.25 did better still there (ice 0.014 / 0.033, mixed 0.020 / 0.106) but spent so much of the time
        limit that the bundled ``icy-arcs`` (three long icy arcs, whose ice costs 1.6 s of the 5 s margin
        even to the clairvoyant plan) timed out on sensor seeds 0 and 5, and so did loads-1090; without
        the grading (all or nothing) 0.25 gained nothing on mixed, where its plans overran the reserve
        and lost the caution altogether
    lag_margin : while the plan in force is cautious, a robot that has fallen so far behind it (a slide
        and its recovery, a slow start under load) that it would end less than this long (s) before the
        time limit has the rest of the path re-timed from where it is, the caution graded again against
        the time that is left (None: never). The reserve is the time a recovery may need; a recovery that
        has taken it is paid for by the caution, not by the run
    lag_check : how often (s) the lag is checked
    """

    blend: float = 0.0
    brake_share: float = 0.5
    margin: float = 0.5
    time_reserve: float = 2.0
    grade_steps: int = 3
    unproven: float | None = 0.3
    lag_margin: float | None = 1.0
    lag_check: float = 0.5

    def mu_hazard(self, mu_seen: float | None, mu_prior: float) -> float | None:
        """The mu the curves ahead are planned for: the lowest of the patches met (``mu_seen``, None before any)
        and, unless ``unproven`` is None, ``unproven * mu_prior`` (the floor not yet proven); None: no caution."""
        caution = None if self.unproven is None else self.unproven * mu_prior
        if mu_seen is None:
            return caution
        return mu_seen if caution is None else min(mu_seen, caution)


def curve_hazard_surface(
    surface: Surface, path: Path, s: float, v: float, mu_seen: float, mu_here: float, settings: HazardSettings = HazardSettings()
) -> Surface:
    """``surface`` with every curve ahead of ``s`` (m) capped at ``mu_seen`` where it is higher.

    Parameters
    ----------
    surface
        The floor the re-timing would plan on (the belief's, arc lengths on ``path``).
    path
        The path.
    s, v
        The robot's progress (m) and speed (m/s).
    mu_seen
        The lowest friction of the patches met so far (-).
    mu_here
        The believed friction at the robot (-), for the braking to the first curves.
    settings
        See :class:`HazardSettings`.

    Returns
    -------
    Surface
        The same default mu; the belief's patches, then one patch per capped curve stretch (later
        patches override earlier ones), each at ``min(mu_seen, belief)``.
    """
    mu_seen = mu_seen + settings.blend * max(0.0, surface.mu - mu_seen)
    bounds = path.boundaries
    brake = max(settings.brake_share * mu_here * GRAVITY, 1e-6)
    added: list[Patch] = []
    for i, sec in enumerate(path.sections):
        a, b = float(bounds[i]), float(bounds[i + 1])
        kappa = abs(sec.curvature)
        if kappa == 0.0 or b <= s:
            continue
        v_hazard = math.sqrt(mu_seen * GRAVITY / kappa)
        needed = max(0.0, v * v - v_hazard * v_hazard) / (2.0 * brake) + settings.margin
        if a < s or a - s < needed:
            continue  # on the curve already, or too close to brake for it: the belief decides
        cuts = sorted({a, b, *(x for p in surface.patches for x in (p.s_start, p.s_end) if a < x < b)})
        for lo, hi in zip(cuts[:-1], cuts[1:]):
            mu = float(surface.mu_at_s(0.5 * (lo + hi)))
            if mu > mu_seen:
                added.append(Patch(lo, hi, mu_seen))
    if not added:
        return surface
    return Surface(surface.mu, surface.patches + tuple(added))

"""The friction belief: slip teaches, grip restores at once, no evidence relaxes to the prior; the oracles."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planmpc.control.estimator import BodyEstimate
from planmpc.control.friction_belief import (
    BeliefSettings,
    ClairvoyantBelief,
    FrictionBelief,
    NominalBelief,
    TouchOracleBelief,
    traction_use,
)
from planmpc.quasistatic import GRAVITY
from planmpc.robot import paper_robot
from planmpc.surface import Patch, Surface

ROBOT = paper_robot()
PROPS = ROBOT.mass_properties
N_AXLE = PROPS.mass * GRAVITY * ROBOT.lf / ROBOT.wheelbase  # the driven axle's static load


def braking(a: float, s: float = 0.0) -> BodyEstimate:
    """A straight-line estimate decelerating at ``a`` (m/s^2)."""
    return BodyEstimate(s, 0.0, 0.0, 1.0, 0.0, 0.0, -a, 0.0, 0.02, 0.02)


def feed(belief: FrictionBelief, s0: float, s1: float, slipping: bool, a: float) -> None:
    for s in np.arange(s0, s1, 0.02):
        belief.update(float(s), (float(s), float(s)), slipping, braking(a, float(s)), PROPS)


def test_traction_use_is_the_axle_s_share_of_the_deceleration():
    # braking moves load to the castor: the axle carries less than static, so the use is above m a / N_static
    use = traction_use(ROBOT, braking(1.0), PROPS, 0.0)
    assert PROPS.mass * 1.0 / N_AXLE < use < 1.2 * PROPS.mass * 1.0 / N_AXLE


def test_slip_teaches_the_traction_the_tyres_deliver():
    belief = FrictionBelief(ROBOT, 0.8, 0.01)
    a = 0.2 * N_AXLE / PROPS.mass  # an axle saturated at mu 0.2 (statically) decelerates this much
    feed(belief, 5.0, 5.6, True, a)
    ev = belief.evidence[-1]
    assert ev.mu == pytest.approx(traction_use(ROBOT, braking(a), PROPS, 0.0), rel=1e-3)
    assert belief.mu_at(5.3) == pytest.approx(ev.mu)
    assert ev.s_start == pytest.approx(5.0 - belief.settings.behind) and ev.s_last == pytest.approx(5.58)
    assert belief.mu_at(ev.s_start - 0.01) == 0.8
    assert belief.version >= 1
    assert 0.0 < ev.std < 0.2 * ev.mu


def test_ahead_of_the_last_slip_the_belief_relaxes_to_the_prior():
    settings = BeliefSettings(relaxation_length=2.0)
    belief = FrictionBelief(ROBOT, 0.8, 0.01, settings)
    feed(belief, 5.0, 5.6, True, 1.5)
    ev = belief.evidence[-1]
    for d in (0.5, 2.0, 6.0):
        expected = 0.8 - (0.8 - ev.mu) * math.exp(-d / 2.0)
        assert belief.mean_at(ev.s_last + d) == pytest.approx(expected, rel=1e-12)
    assert belief.mean_at(ev.s_last + 20.0) == pytest.approx(0.8, abs=1e-3)
    # the mixture's spread is largest half-way and vanishes on the patch (up to the reading's) and far ahead
    assert belief.std_at(ev.s_last + 2.0 * math.log(2.0)) > belief.std_at(ev.s_last + 8.0)
    assert belief.std_at(ev.s_last - 0.1) == pytest.approx(ev.std)


def test_grip_beyond_the_patch_restores_the_prior_at_once():
    belief = FrictionBelief(ROBOT, 0.8, 0.01)
    feed(belief, 5.0, 5.6, True, 1.5)
    ev = belief.evidence[-1]
    version = belief.version
    feed(belief, 5.6, 5.9, False, 0.5 * ev.mu * N_AXLE / PROPS.mass)  # little traction: no evidence either way
    assert ev.s_grip is None and belief.version == version
    feed(belief, 5.9, 6.3, False, 2.0 * ev.mu * N_AXLE / PROPS.mass)  # twice what the patch could give, no slip
    assert ev.s_grip is not None and 5.9 < ev.s_grip < 6.1
    assert belief.version == version + 1
    assert belief.mu_at(ev.s_grip) == 0.8 and belief.mu_at(ev.s_grip + 0.5) == 0.8
    assert belief.mu_at(ev.s_grip - 0.05) < 0.8  # before the grip was seen: still the relaxation


def test_slip_at_nominal_grip_teaches_nothing():
    belief = FrictionBelief(ROBOT, 0.4, 0.01)
    feed(belief, 1.0, 1.2, True, 4.0)  # a lot of traction: no low-mu floor, whatever the detector says
    assert belief.evidence == [] and belief.mu_at(1.1) == 0.4 and belief.surface().patches == ()


def test_the_planner_s_floor_never_asks_for_more_than_the_belief():
    belief = FrictionBelief(ROBOT, 0.8, 0.01)
    feed(belief, 5.0, 5.6, True, 1.5)
    surface = belief.surface()
    s = np.linspace(4.0, 14.0, 2001)
    assert np.all(surface.mu_at_s(s) <= belief.mu_along(s) + 0.01 * 0.8)  # the steps stop within 1 % of the prior
    assert surface.mu_at_s(np.array([5.2]))[0] == pytest.approx(belief.mu_at(5.2))


def test_caution_plans_below_the_mean_but_not_below_the_patch():
    cautious = FrictionBelief(ROBOT, 0.8, 0.01, BeliefSettings(caution=1.0))
    feed(cautious, 5.0, 5.6, True, 1.5)
    ev = cautious.evidence[-1]
    for d in (0.2, 1.0, 3.0):
        s = ev.s_last + d
        assert ev.mu <= cautious.mu_at(s) < cautious.mean_at(s)


def test_the_oracles():
    truth = Surface(0.8, (Patch(3.0, 5.0, 0.2), Patch(8.0, 9.0, 0.3)))
    touch = TouchOracleBelief(truth)
    est = braking(0.0)
    touch.update(2.9, (2.9, 2.95), False, est, PROPS)
    assert touch.mu_at(4.0) == 0.8 and touch.version == 0
    touch.update(2.95, (3.01, 2.99), False, est, PROPS)  # the right wheel touches the first patch
    assert touch.mu_at(4.0) == 0.2 and touch.mu_at(8.5) == 0.8 and touch.version == 1
    clairvoyant = ClairvoyantBelief(truth)
    assert clairvoyant.mu_at(8.5) == 0.3 and list(clairvoyant.mu_along([1.0, 4.0])) == [0.8, 0.2]
    assert NominalBelief(0.8).mu_at(4.0) == 0.8


def test_the_belief_on_evidence_is_what_the_slip_taught():
    belief = FrictionBelief(ROBOT, 0.8, 0.01)
    assert belief.evidence_at(5.0) is None
    feed(belief, 5.0, 5.6, True, 1.5)
    ev = belief.evidence[-1]
    assert belief.evidence_at(5.3) == ev.mu and belief.evidence_at(ev.s_last + 0.01) is None


def test_by_default_the_plan_holds_the_patch_until_it_is_more_likely_over():
    belief = FrictionBelief(ROBOT, 0.8, 0.01)  # caution 1: the mean less one standard deviation
    feed(belief, 5.0, 5.6, True, 1.5)
    ev = belief.evidence[-1]
    half = belief.settings.relaxation_length * math.log(2.0)
    assert belief.mu_at(ev.s_last + 0.9 * half) == pytest.approx(ev.mu, abs=0.02)
    assert belief.mu_at(ev.s_last + 1.5 * half) > ev.mu + 0.05
    assert belief.mu_at(ev.s_last + 10.0 * half) == pytest.approx(0.8, abs=0.02)

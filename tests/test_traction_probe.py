"""The traction test: when a pulse starts, how hard it brakes, and what blocks it."""

from __future__ import annotations

import math

import pytest

from planmpc.control.traction_probe import ProbeSettings, TractionProbe
from planmpc.geometry import ArcSpec, LineSpec, build_path
from planmpc.quasistatic import GRAVITY

#: line 0-5, arc of radius 1 m from 5 to 5 + pi/2, line of 3 m.
PATH = build_path((0.0, 0.0), 0.0, [LineSpec(length=5.0), ArcSpec(radius=1.0, turn=math.pi / 2), LineSpec(length=3.0)])
ARC = 5.0
RADIUS = 0.05  # m
MU = 0.8
OPEN = dict(slipping=False, patch_seen=False, time_spare=10.0)


def probe(**settings: float) -> TractionProbe:
    return TractionProbe(PATH, RADIUS, MU, ProbeSettings(**settings))


def test_next_curve_is_seen_from_a_straight_only():
    p = probe()
    assert p.next_curve(4.0) == pytest.approx((1.0, 1.0))
    assert p.next_curve(ARC + 0.1) is None  # in the arc
    assert p.next_curve(ARC + math.pi / 2 + 0.5) is None  # no arc after the last straight


def test_a_pulse_starts_near_a_fast_curve_and_brakes_at_the_scaled_demand():
    p = probe()
    assert not p.update(0.0, ARC - 2.0, 1.5, MU, **OPEN)  # too far from the curve
    assert p.update(0.0, ARC - 1.0, 1.5, MU, **OPEN)
    settings = p.settings
    demand = 1.5 * 1.5 * 1.0
    peak = p.offset(0.5 * settings.duration)
    assert peak == pytest.approx(settings.scale * demand / RADIUS * 0.5 * settings.duration)
    assert p.offset(0.0) == 0.0 and p.offset(settings.duration) == 0.0 and p.offset(-0.01) == 0.0
    assert p.offset(0.25 * settings.duration) == pytest.approx(0.5 * peak)  # the triangle's flank
    assert p.count == 1


def test_the_tested_braking_is_clipped():
    p = probe()
    p.update(0.0, ARC - 1.0, 3.0, MU, **OPEN)  # 9 m/s^2 of demand: a_max
    assert p.offset(0.5 * p.settings.duration) == pytest.approx(p.settings.a_max / RADIUS * 0.5 * p.settings.duration)
    q = probe(demand_floor=0.05)
    q.update(0.0, ARC - 1.0, 0.8, MU, **OPEN)  # 0.64 m/s^2: a_min
    assert q.offset(0.5 * q.settings.duration) == pytest.approx(q.settings.a_min / RADIUS * 0.5 * q.settings.duration)


def test_pulses_are_spaced_by_their_interval():
    p = probe()
    cfg = p.settings
    assert p.update(0.0, ARC - 1.0, 1.5, MU, **OPEN)
    assert not p.update(cfg.duration + cfg.interval - 0.01, ARC - 0.8, 1.5, MU, **OPEN)
    assert p.update(cfg.duration + cfg.interval + 0.01, ARC - 0.6, 1.5, MU, **OPEN)
    assert p.count == 2


@pytest.mark.parametrize(
    "speed, mu_belief, blocked",
    [
        (math.sqrt(0.12 * GRAVITY) - 0.01, MU, {}),  # a slow curve asks too little to test
        (1.5, 0.94 * MU, {}),  # the belief has already dropped
        (1.5, MU, {"slipping": True}),
        (1.5, MU, {"patch_seen": True}),
        (1.5, MU, {"time_spare": 1.9}),  # no spare time before the run's limit
    ],
)
def test_what_blocks_a_test(speed: float, mu_belief: float, blocked: dict[str, object]):
    p = probe()
    assert not p.update(0.0, ARC - 1.0, speed, mu_belief, **{**OPEN, **blocked})  # type: ignore[arg-type]
    assert p.offset(0.05) == 0.0 and p.count == 0


def test_invalid_settings_are_refused():
    with pytest.raises(ValueError):
        ProbeSettings(a_min=5.0, a_max=4.0)


def test_the_wheels_do_not_adapt_through_a_pulse_and_its_hold():
    p = probe()
    cfg = p.settings
    assert not p.holds_adaptation(0.0)  # no pulse yet
    p.update(1.0, ARC - 1.0, 1.5, MU, **OPEN)
    assert not p.holds_adaptation(0.99)
    assert p.holds_adaptation(1.0) and p.holds_adaptation(1.0 + cfg.duration + cfg.adaptation_hold - 1e-9)
    assert not p.holds_adaptation(1.0 + cfg.duration + cfg.adaptation_hold + 1e-6)

"""The curve hazard: which curves ahead are capped at the worst patch seen, and which keep the belief."""

from __future__ import annotations

import math

import pytest

from planmpc.control.curve_hazard import HazardSettings, curve_hazard_surface
from planmpc.geometry import ArcSpec, LineSpec, build_path
from planmpc.surface import Patch, Surface

#: line 0-5, arc 5-(5 + pi/2), line, arc, line: two curves of radius 1 m.
PATH = build_path((0.0, 0.0), 0.0, [LineSpec(length=5.0), ArcSpec(radius=1.0, turn=math.pi / 2), LineSpec(length=5.0),
                                     ArcSpec(radius=1.0, turn=-math.pi / 2), LineSpec(length=3.0)])
A1, A2 = 5.0, 5.0 + math.pi / 2
B1, B2 = A2 + 5.0, A2 + 5.0 + math.pi / 2


def mu_at(surface: Surface, s: float) -> float:
    return float(surface.mu_at_s(s))


def test_every_curve_far_enough_ahead_is_capped_at_the_worst_patch_seen():
    belief = Surface(0.8, (Patch(1.0, 2.0, 0.2),))
    out = curve_hazard_surface(belief, PATH, s=2.0, v=1.0, mu_seen=0.2, mu_here=0.8)
    for s in (A1 + 0.01, 0.5 * (A1 + A2), A2 - 0.01, B1 + 0.01, B2 - 0.01):
        assert mu_at(out, s) == pytest.approx(0.2)
    for s in (0.5, 1.5, 3.0, A2 + 1.0, B2 + 1.0):  # the straights and the belief's own patch are left alone
        assert mu_at(out, s) == pytest.approx(mu_at(belief, s))
    assert out.mu == belief.mu


def test_a_curve_too_close_to_brake_for_keeps_the_belief():
    belief = Surface(0.8)
    # 2 m/s down to sqrt(0.2 g) = 1.4 m/s at half of mu 0.8: 0.1 m, plus the 0.5 m margin
    near = curve_hazard_surface(belief, PATH, s=A1 - 0.3, v=2.0, mu_seen=0.2, mu_here=0.8)
    assert mu_at(near, 0.5 * (A1 + A2)) == pytest.approx(0.8)
    assert mu_at(near, 0.5 * (B1 + B2)) == pytest.approx(0.2)
    far = curve_hazard_surface(belief, PATH, s=A1 - 1.0, v=2.0, mu_seen=0.2, mu_here=0.8)
    assert mu_at(far, 0.5 * (A1 + A2)) == pytest.approx(0.2)
    # on the curve already: the belief decides there
    inside = curve_hazard_surface(belief, PATH, s=A1 + 0.5, v=0.5, mu_seen=0.2, mu_here=0.8)
    assert mu_at(inside, A1 + 1.0) == pytest.approx(0.8)


def test_a_lower_belief_inside_a_curve_is_kept():
    belief = Surface(0.8, (Patch(A1 + 0.2, A1 + 0.6, 0.1),))
    out = curve_hazard_surface(belief, PATH, s=0.0, v=0.0, mu_seen=0.3, mu_here=0.8)
    assert mu_at(out, A1 + 0.4) == pytest.approx(0.1)
    assert mu_at(out, A1 + 0.1) == pytest.approx(0.3)
    assert mu_at(out, A1 + 1.0) == pytest.approx(0.3)


def test_blend_moves_the_cap_towards_the_prior():
    out = curve_hazard_surface(Surface(0.8), PATH, s=0.0, v=0.0, mu_seen=0.2, mu_here=0.8, settings=HazardSettings(blend=0.5))
    assert mu_at(out, A1 + 0.5) == pytest.approx(0.5)
    same = curve_hazard_surface(Surface(0.8), PATH, s=0.0, v=0.0, mu_seen=0.2, mu_here=0.8, settings=HazardSettings(blend=1.0))
    assert mu_at(same, A1 + 0.5) == pytest.approx(0.8)


def test_nothing_ahead_gives_the_belief_back():
    belief = Surface(0.8, (Patch(1.0, 2.0, 0.2),))
    assert curve_hazard_surface(belief, PATH, s=B2 + 0.5, v=1.0, mu_seen=0.2, mu_here=0.8) is belief


def test_the_unproven_floor_caps_the_curves_until_a_lower_patch_is_met():
    settings = HazardSettings(unproven=0.375)
    assert settings.mu_hazard(None, 0.8) == pytest.approx(0.3)  # nothing met yet: the unproven floor's caution
    assert settings.mu_hazard(0.2, 0.8) == pytest.approx(0.2)  # a worse patch met: that patch
    assert settings.mu_hazard(0.5, 0.8) == pytest.approx(0.3)  # a milder patch does not lift the caution
    plain = HazardSettings(unproven=None)
    assert plain.mu_hazard(None, 0.8) is None and plain.mu_hazard(0.5, 0.8) == pytest.approx(0.5)

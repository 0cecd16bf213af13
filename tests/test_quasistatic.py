"""Quasi-static wheel forces: balances, load transfer, and the friction-use split."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planmpc import quasistatic
from planmpc.body import Load, loaded_mass_properties
from planmpc.quasistatic import GRAVITY, WheelForces, friction_use, wheel_forces
from planmpc.robot import paper_robot

ROBOT = paper_robot()
PROPS = ROBOT.mass_properties


def test_static_weight_split():
    f = wheel_forces(ROBOT, PROPS, 0.0, 0.0, 0.0)
    m = ROBOT.mass
    assert float(f.n_r + f.n_l + f.n_c) == pytest.approx(m * GRAVITY)
    assert float(f.n_c) == pytest.approx(m * GRAVITY * ROBOT.lr / ROBOT.wheelbase)
    assert float(f.n_r) == pytest.approx(float(f.n_l))


def test_straight_acceleration_transfers_load_to_the_axle():
    f = wheel_forces(ROBOT, PROPS, 1.0, 1.5, 0.0)
    assert float(f.fx_r + f.fx_l) == pytest.approx(ROBOT.mass * 1.5)
    assert float(f.fx_r) == pytest.approx(float(f.fx_l))
    static = wheel_forces(ROBOT, PROPS, 1.0, 0.0, 0.0)
    shift = ROBOT.mass * 1.5 * ROBOT.cg_height / ROBOT.wheelbase
    assert float(static.n_c - f.n_c) == pytest.approx(shift)


@given(
    v=st.floats(0.0, 2.0),
    a=st.floats(-1.5, 1.5),
    kappa=st.floats(-3.0, 3.0),
    dkappa=st.floats(-2.0, 2.0),
    load_x=st.floats(-0.1, 0.3),
    load_y=st.floats(-0.2, 0.2),
)
@settings(max_examples=200)
def test_newton_euler_balances(v, a, kappa, dkappa, load_x, load_y):
    props = loaded_mass_properties(PROPS, [Load(15.0, (load_x, load_y, 0.35))], 0.0)
    f = wheel_forces(ROBOT, props, v, a, kappa, dkappa)
    m, (xg, yg, h), izz = props.mass, props.cog, props.yaw_inertia
    r, r_dot = v * kappa, a * kappa + v * v * dkappa
    # CoG acceleration by finite differences of the CoG's world position along the motion
    agx = a - r_dot * yg - r * r * xg
    agy = v * r + r_dot * xg - r * r * yg
    assert float(f.fx_r + f.fx_l) == pytest.approx(m * agx, abs=1e-9)
    assert float(f.fy) == pytest.approx(m * agy, abs=1e-9)
    half = ROBOT.track / 2
    moment = (half + yg) * f.fx_r - (half - yg) * f.fx_l - xg * f.fy
    assert float(moment) == pytest.approx(izz * r_dot, abs=1e-9)
    # vertical force and the roll / pitch moments about the CoG's ground point
    assert float(f.n_r + f.n_l + f.n_c) == pytest.approx(m * GRAVITY)
    assert float(ROBOT.wheelbase * f.n_c) == pytest.approx(m * (GRAVITY * xg - agx * h))
    assert float(half * (f.n_l - f.n_r)) == pytest.approx(m * (GRAVITY * yg - agy * h))


def _brute_friction_use(f: WheelForces, mu: float) -> float:
    splits = np.linspace(-1.0, 2.0, 30001)
    fy_r = splits * float(f.fy)
    fy_l = float(f.fy) - fy_r
    use_r = np.hypot(float(f.fx_r), fy_r) / (mu * float(f.n_r))
    use_l = np.hypot(float(f.fx_l), fy_l) / (mu * float(f.n_l))
    return float(np.min(np.maximum(use_r, use_l)))


@given(v=st.floats(0.1, 2.0), a=st.floats(-1.5, 1.5), kappa=st.floats(-3.0, 3.0), mu=st.floats(0.1, 1.0))
@settings(max_examples=150)
def test_friction_use_is_the_best_lateral_split(v, a, kappa, mu):
    f = wheel_forces(ROBOT, PROPS, v, a, kappa)
    lam = float(friction_use(f, mu))
    if min(float(f.n_r), float(f.n_l)) <= 0:
        assert lam == float("inf")  # a driven wheel lifts off: no traction at all
    else:
        assert lam == pytest.approx(_brute_friction_use(f, mu), rel=2e-3, abs=1e-6)


def test_lateral_root_closed_form_equals_bisection(monkeypatch):
    """The closed-form root of the lateral split meets 60 bisections to rounding, without its guard."""
    rng = np.random.default_rng(7)
    n = 20000
    cr = rng.uniform(0.1, 100.0, n)
    cl = cr * rng.choice([1.0, 0.5, 1.7, 1.0 + 1e-9], n) * rng.uniform(0.5, 1.5, n)
    xr = rng.uniform(0.0, 1.5, n) * cr
    xl = rng.uniform(0.0, 1.5, n) * cl
    xr[::7] = 0.0
    xl[::11] = 0.0
    fy = rng.uniform(0.0, 3.0, n) * (cr + cl) * rng.choice([1.0, 1e-6], n)
    lo = np.maximum(xr / cr, xl / cl)
    hi = np.maximum(lo, (xr + xl + fy) / np.minimum(cr, cl)) + 1e-12
    room = np.sqrt(np.maximum((lo * cr) ** 2 - xr**2, 0)) + np.sqrt(np.maximum((lo * cl) ** 2 - xl**2, 0)) - fy
    need = room < 0
    args = [x[need] for x in (cr, cl, xr, xl, fy, lo, hi)]
    reference = quasistatic._bisect_lateral_root(*args)
    guarded: list[int] = []
    monkeypatch.setattr(quasistatic, "_bisect_lateral_root", lambda *a: guarded.append(len(a[0])) or reference[: len(a[0])])
    root = quasistatic._lateral_root(*args)
    assert need.sum() > 5000 and not guarded
    np.testing.assert_allclose(root, reference, rtol=2e-15, atol=0)


def test_friction_use_vectorised_and_lifted_wheel():
    v = np.linspace(0, 2, 5)
    f = wheel_forces(ROBOT, PROPS, v, 0.5, 1.0)
    lam = friction_use(f, 0.5)
    assert lam.shape == (5,)
    assert np.all(np.diff(lam) > 0)  # faster through the same arc needs more grip
    tip = wheel_forces(ROBOT, PROPS, 3.0, 0.0, 3.0)  # 27 m/s^2 lateral: the inner wheel lifts
    assert np.isinf(friction_use(tip, 0.8))


# -- the sliding axle (w, dw/dt), used by the clairvoyant bound --------------------------------------


def _original_law(robot, mass, cog, izz, v, r, a, r_dot):
    """body_contact_forces as it was before the sliding terms (the no-slip law), written out again."""
    xg, yg, h = cog
    half, wb = 0.5 * robot.track, robot.wheelbase
    agx = a - r_dot * yg - r * r * xg
    agy = v * r + r_dot * xg - r * r * yg
    n_c = mass * (GRAVITY * xg - agx * h) / wb
    n_axle = mass * GRAVITY - n_c
    n_diff = 2.0 * mass * (GRAVITY * yg - agy * h) / robot.track
    speed = np.sqrt(v * v + (r * wb) ** 2 + 1e-3**2)
    fc = robot.castor_rolling_resistance * np.maximum(n_c, 0.0)
    fcx, fcy = -fc * v / speed, -fc * r * wb / speed
    fy = mass * agy - fcy
    total_x = mass * agx - fcx
    moment = izz * r_dot + xg * fy - (wb - xg) * fcy - yg * fcx
    fx_r = (moment + (half - yg) * total_x) / robot.track
    return fx_r, total_x - fx_r, fy, 0.5 * (n_axle - n_diff), 0.5 * (n_axle + n_diff), n_c


def _inputs(seed):
    rng = np.random.default_rng(seed)
    v, r, a, rd = rng.uniform(0.0, 2.0, 50), rng.uniform(-2, 2, 50), rng.uniform(-1.5, 1.5, 50), rng.uniform(-3, 3, 50)
    return v, r, a, rd


@pytest.mark.parametrize("castor", [0.0, 0.03])
def test_no_sideslip_is_the_no_slip_law_bit_for_bit(castor):
    import dataclasses

    from planmpc.quasistatic import body_contact_forces

    robot = dataclasses.replace(ROBOT, castor_rolling_resistance=castor)
    props = loaded_mass_properties(PROPS, [Load(12.0, (0.2, -0.1, 0.4))], 0.0)
    v, r, a, rd = _inputs(1)
    args = (robot, props.mass, props.cog, props.yaw_inertia, v, r, a, rd)
    plain = body_contact_forces(*args)
    zero = body_contact_forces(*args, w=0.0, w_dot=0.0)
    for name, ref in zip(("fx_r", "fx_l", "fy", "n_r", "n_l", "n_c"), _original_law(*args)):
        assert np.array_equal(getattr(plain, name), getattr(zero, name))
        np.testing.assert_allclose(getattr(plain, name), ref, rtol=1e-12, atol=1e-9)


def test_no_sideslip_casadi_graph_is_unchanged():
    import casadi as ca

    from planmpc.quasistatic import body_contact_forces

    x = ca.SX.sym("x", 4)
    p = ca.SX.sym("p", 5)
    args = (ROBOT, p[0], (p[1], p[2], p[3]), p[4], x[0], x[1], x[2], x[3])
    kw = {"sqrt": ca.sqrt, "maximum": ca.fmax}
    plain = body_contact_forces(*args, **kw)
    zero = body_contact_forces(*args, **kw, w=0.0, w_dot=0.0)
    names = ("fx_r", "fx_l", "fy", "n_r", "n_l", "n_c", "omega_r", "omega_dot_r")
    f_plain = ca.Function("plain", [x, p], [getattr(plain, n) for n in names])
    f_zero = ca.Function("zero", [x, p], [getattr(zero, n) for n in names])
    v, r, a, rd = _inputs(2)
    for k in range(10):
        xv = [v[k], r[k], a[k], rd[k]]
        pv = [40.0, 0.1, 0.02, 0.25, 2.6]
        got_plain = [float(o) for o in f_plain(xv, pv)]
        got_zero = [float(o) for o in f_zero(xv, pv)]
        assert got_plain == got_zero
        num = body_contact_forces(ROBOT, 40.0, (0.1, 0.02, 0.25), 2.6, v[k], r[k], a[k], rd[k])
        np.testing.assert_allclose(got_plain, [float(getattr(num, n)) for n in names], rtol=1e-12, atol=1e-9)


def _world_motion(u, w, r, du, dw, dr, t):
    """Pose at time t (may be negative) of a body with heading 0 and its axle at the origin at t = 0, moving with
    constant body-frame accelerations: a fine midpoint integration, independent of the force law."""
    n = 400
    dt = t / n
    x = y = psi = 0.0
    for k in range(n):
        tm = (k + 0.5) * dt
        uu, ww = u + du * tm, w + dw * tm
        psi_m = psi + 0.5 * dt * (r + dr * tm)
        x += dt * (uu * np.cos(psi_m) - ww * np.sin(psi_m))
        y += dt * (uu * np.sin(psi_m) + ww * np.cos(psi_m))
        psi += dt * (r + dr * tm)
    return x, y, psi


def _body_point(motion, px, py, t):
    x, y, psi = _world_motion(*motion, t)
    return np.array([x + px * np.cos(psi) - py * np.sin(psi), y + px * np.sin(psi) + py * np.cos(psi)])


@given(
    u=st.floats(0.2, 2.0),
    w=st.floats(-0.5, 0.5),
    r=st.floats(-2.0, 2.0),
    du=st.floats(-1.5, 1.5),
    dw=st.floats(-2.0, 2.0),
    dr=st.floats(-3.0, 3.0),
    load_x=st.floats(-0.1, 0.3),
    load_y=st.floats(-0.2, 0.2),
)
@settings(max_examples=40)
def test_sliding_axle_newton_euler_by_finite_differences(u, w, r, du, dw, dr, load_x, load_y):
    import dataclasses

    from planmpc.quasistatic import body_contact_forces

    robot = dataclasses.replace(ROBOT, castor_rolling_resistance=0.02)
    props = loaded_mass_properties(PROPS, [Load(15.0, (load_x, load_y, 0.35))], 0.0)
    m, (xg, yg, h), izz = props.mass, props.cog, props.yaw_inertia
    f = body_contact_forces(robot, m, (xg, yg, h), izz, u, r, du, dr, w=w, w_dot=dw)

    # The CoG's and the castor's world positions at -tau, 0, +tau (body frame = world frame at t = 0).
    tau = 2e-3
    motion = (u, w, r, du, dw, dr)
    g = [_body_point(motion, xg, yg, t) for t in (-tau, 0.0, tau)]
    acc = (g[2] - 2 * g[1] + g[0]) / tau**2
    castor_v = (_body_point(motion, robot.wheelbase, 0.0, tau) - _body_point(motion, robot.wheelbase, 0.0, -tau)) / (2 * tau)
    # The castor's rolling resistance, from its independently measured velocity.
    fc = robot.castor_rolling_resistance * float(f.n_c)
    fcx, fcy = -fc * castor_v / np.hypot(*castor_v)
    total = np.array([float(f.fx_r + f.fx_l) + fcx, float(f.fy) + fcy])
    np.testing.assert_allclose(total, m * acc, atol=1e-4 * m)
    # Yaw moment of every contact force about the CoG: wheels at (0, -+T/2), castor at (wheelbase, 0).
    half = robot.track / 2
    moment = (
        (half + yg) * float(f.fx_r) - (half - yg) * float(f.fx_l) - xg * float(f.fy)
        + (robot.wheelbase - xg) * fcy + yg * fcx
    )
    assert moment == pytest.approx(izz * dr, abs=1e-4)  # the law smooths the castor speed by 1 mm/s
    # Vertical force and pitch / roll moments with the measured CoG acceleration.
    assert float(f.n_r + f.n_l + f.n_c) == pytest.approx(m * GRAVITY)
    assert float(robot.wheelbase * f.n_c) == pytest.approx(m * (GRAVITY * xg - acc[0] * h), abs=1e-4 * m)
    assert float(half * (f.n_l - f.n_r)) == pytest.approx(m * (GRAVITY * yg - acc[1] * h), abs=1e-4 * m)


def test_the_two_lateral_split_rules_agree_where_the_brush_tyre_is_linear():
    from planmpc.quasistatic import lateral_share_by_load, lateral_share_equal_sideslip
    from planmpc.tyre_law import slip_for_force

    rng = np.random.default_rng(3)
    n_r, n_l = rng.uniform(100.0, 300.0, 50), rng.uniform(100.0, 300.0, 50)
    fy = rng.uniform(-1.0, 1.0, 50) * 0.01 * (n_r + n_l)  # 1% of the friction: the linear range
    fx = np.zeros(50)
    speed = np.full(50, 1.5)
    by_load = lateral_share_by_load(fy, n_r, n_l)
    assert np.allclose(by_load / n_r, (fy - by_load) / n_l)  # the same fraction of each wheel's load
    lam = lateral_share_equal_sideslip(fx, fx, fy, n_r, n_l, speed, speed, 0.8, 15.0, 0.98)
    assert np.allclose(lam * fy, by_load, atol=3e-4 * np.abs(fy).max())  # equal speeds, linear tyres: the same split
    # away from the linear range the rule is what it says: equal sideways slip speeds
    fy_big = 0.6 * 0.8 * (n_r + n_l) * np.sign(fy)
    speed_l = np.full(50, 1.2)
    lam = lateral_share_equal_sideslip(fx, fx, fy_big, n_r, n_l, speed, speed_l, 0.8, 15.0, 0.98)
    _, s_r = slip_for_force(fx, lam * fy_big, n_r, 0.8, 15.0, 0.98)
    _, s_l = slip_for_force(fx, (1.0 - lam) * fy_big, n_l, 0.8, 15.0, 0.98)
    assert np.allclose(s_r * speed, s_l * speed_l, rtol=0.02, atol=1e-4)

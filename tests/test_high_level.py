"""The high-level controllers in closed loop on the plant: dry tracking, RTI vs converged, slip and friction."""

from __future__ import annotations

import math

import pytest

from planmpc.control.curve_hazard import HazardSettings
from planmpc.loader import load_problem
from planmpc.sim.simulator import simulate


@pytest.fixture(scope="module")
def fig4_runs():
    problem = load_problem("paper-fig4")
    return {
        mode: simulate(problem, "combined", seed=0, controller_options={"nmpc_mode": mode}) for mode in ("rti", "converged")
    }


def test_combined_on_a_dry_floor_tracks_without_slip(fig4_runs):
    r = fig4_runs["rti"]
    assert r.completed
    assert r.error_max < 0.10 and r.error_final < 0.05
    assert r.mpc.solves > 50 and r.mpc.failures == 0 and r.mpc.fallbacks == 0
    assert r.log["ctrl_slipping"].max() == 0.0  # no false alarm on the dry floor
    assert r.mu_estimate == pytest.approx(0.8)


def test_rti_tracks_within_ten_percent_of_converged(fig4_runs):
    rti, conv = fig4_runs["rti"], fig4_runs["converged"]
    assert conv.completed and conv.mpc.failures == 0
    assert rti.error_rms == pytest.approx(conv.error_rms, rel=0.10)


@pytest.fixture(scope="module")
def course_runs():
    problem = load_problem("paper-course")
    runs = {name: simulate(problem, name, seed=0) for name in ("nmpc", "combined")}
    runs["combined without the curve hazard"] = simulate(problem, "combined", seed=0, controller_options={"hazard": False})
    return problem, runs


def test_friction_awareness_on_the_paper_course(course_runs):
    problem, runs = course_runs
    comb, nmpc = runs["combined"], runs["nmpc"]
    # issue 6's bounds on the bundled experiment, and well ahead of the friction-blind ablation
    assert comb.completed and comb.error_max < 0.20 and comb.error_rms < 0.06 and comb.error_final < 0.05
    assert comb.error_max < nmpc.error_max - 0.05
    assert nmpc.mu_estimate is None and nmpc.mu_patches == ()  # the ablation has no friction estimate
    assert len(comb.mu_patches) == len(problem.surface.patches)
    assert comb.mu_patches[0].detected  # the wet patch, met at speed
    for est in comb.mu_patches:
        if est.detected:
            # what the slip taught is the patch's mu; off the slip the belief relaxes towards the prior
            assert est.mu_learned is not None and abs(est.mu_learned - est.mu) < 0.2 * est.mu, est
            assert est.mu_after is not None and est.mu_after > 2.0 * est.mu_learned
        else:
            # driven at the speed the first patch could carry, the oily one saturates the tyres too little for
            # the detector (measured: 0.9 s at full use, slip ratios below 0.05) and costs no path accuracy
            on = (comb.log["s"] >= est.s_start) & (comb.log["s"] <= est.s_end)
            assert on.any() and comb.log["error"][on].max() < 0.03, est
    log = comb.log
    assert all(math.isfinite(v) for v in log["cmd_r"]) and all(math.isfinite(v) for v in log["cmd_l"])
    # Where the plan asks for traction after a patch, grip shows and ends the patch's belief at once. With the
    # curve hazard the last curve (after the second patch) is driven at the speed the patch could carry, asks for
    # too little traction to show grip and ends with the belief still relaxing (measured: 0.68 of the prior 0.8).
    plain = runs["combined without the curve hazard"]
    assert all(est.recovered for est in plain.mu_patches), plain.mu_patches
    assert plain.log["ctrl_mu_est"][-1] == pytest.approx(problem.surface.mu)
    assert comb.mu_patches[0].recovered


def test_combined_on_the_icy_arcs():
    # three long icy arcs entered from tight dry corners: the belief must learn the ice and hold it
    problem = load_problem("icy-arcs")
    comb, nmpc = simulate(problem, "combined", seed=0), simulate(problem, "nmpc", seed=0)
    assert comb.completed and comb.error_rms < 0.06 and comb.error_final < 0.05
    assert comb.error_max < 0.25 and comb.error_max < nmpc.error_max - 0.3
    # The belief it planned with on each patch (judged after detection); what the slip evidence taught where the
    # robot was on it, where it taught anything there (evidence may lie just beside the robot's position).
    assert all(est.detected and abs(est.mu_median - est.mu) < 0.2 * est.mu for est in comb.mu_patches), comb.mu_patches
    assert all(abs(est.mu_learned - est.mu) < 0.2 * est.mu for est in comb.mu_patches if est.mu_learned is not None)
    assert sum(est.mu_learned is not None for est in comb.mu_patches) >= 2


def test_replanning_grid_grows_with_long_paths():
    from planmpc.benchmarks.generate import random_problem
    from planmpc.control.registry import REPLAN_GRID, replan_planner

    plan = replan_planner(random_problem(500, seed=2))  # more pieces than REPLAN_GRID intervals
    assert plan.ok and plan.info["grid"] > REPLAN_GRID


def test_the_first_plan_is_cautious_in_tight_curves_while_the_floor_is_unproven():
    from planmpc.control.registry import build_controller, default_plan

    def first_plan(problem, name, horizon=None, **options):
        traj = default_plan(name, problem).trajectory
        limit = traj.duration + problem.sim.time_margin if horizon is None else horizon
        return build_controller(name, problem, traj, 0.01, limit, **options).tracker.plan_trajectory, traj

    fig4 = load_problem("paper-fig4")  # one curve of R = 0.75 m: mu 0.24 carries 1.3 m/s there
    cautious, nominal = first_plan(fig4, "combined")
    assert cautious.duration > nominal.duration + 0.2
    s_arc = 0.5 * (fig4.path.boundaries[1] + fig4.path.boundaries[2])
    assert float(cautious.at_s(s_arc).v) <= math.sqrt(0.24 * 0.85 * 9.81 * 0.75) + 1e-6 < float(nominal.at_s(s_arc).v)
    plain, _ = first_plan(fig4, "combined", hazard={"unproven": None})
    assert plain.duration == pytest.approx(nominal.duration)
    assert first_plan(fig4, "nmpc")[0].duration == pytest.approx(nominal.duration)  # the ablation is never cautious
    assert first_plan(fig4, "combined-fast")[0].duration == pytest.approx(nominal.duration)  # combined without it
    # caution spends only spare time (the time reserve kept): with none to spare the nominal plan stays ...
    reserve = HazardSettings().time_reserve
    none_spare, _ = first_plan(fig4, "combined", horizon=nominal.duration + reserve)
    assert none_spare.duration == pytest.approx(nominal.duration)
    # ... and with less than the full caution needs, the curve's cap is raised until the plan fits
    spare = 0.5 * (cautious.duration - nominal.duration)
    graded, _ = first_plan(fig4, "combined", horizon=nominal.duration + reserve + spare)
    assert nominal.duration + 0.5 * spare < graded.duration <= nominal.duration + spare + 1e-9
    assert float(cautious.at_s(s_arc).v) < float(graded.at_s(s_arc).v) < float(nominal.at_s(s_arc).v)
    all_or_nothing, _ = first_plan(fig4, "combined", horizon=nominal.duration + reserve + spare, hazard={"grade_steps": 0})
    assert all_or_nothing.duration == pytest.approx(nominal.duration)
    # gentle curves (R >= 1 m at the warehouse's speeds) cost nothing
    warehouse = load_problem("warehouse")
    w_cautious, w_nominal = first_plan(warehouse, "combined")
    assert w_cautious.duration == pytest.approx(w_nominal.duration, abs=1e-6)


def test_a_robot_late_on_its_cautious_plan_has_the_caution_graded_again():
    from planmpc.control.registry import build_controller, default_plan

    fig4 = load_problem("paper-fig4")
    nominal = default_plan("combined", fig4).trajectory
    horizon = nominal.duration + 10.0  # spare enough for the full caution

    def late_by(ahead_of_limit: float, **hazard: object):
        """The controller's plan after a check at the time its cautious plan would end ``ahead_of_limit`` (s) before the limit."""
        ctrl = build_controller("combined", fig4, nominal, 0.01, horizon, hazard=hazard)
        cautious = ctrl.tracker.plan_trajectory
        assert cautious.duration > nominal.duration + 0.2 and ctrl._cautious
        t = horizon - cautious.duration - ahead_of_limit
        ctrl._t = t  # as step() sets it
        ctrl._regrade_if_late(t, 0.0, 0.0)
        assert ctrl._next_lag_check == pytest.approx(t + HazardSettings().lag_check)
        return ctrl, cautious, t

    # on time (the plan would end 1.5 s before the limit, more than lag_margin): the plan stays
    ctrl, cautious, _ = late_by(1.5)
    assert ctrl.tracker.plan_trajectory is cautious and ctrl.replans == 0
    # late (0.5 s before): no cautious plan ends time_reserve before the limit now, so the caution goes
    ctrl, cautious, _ = late_by(0.5)
    assert ctrl.replans == 1 and ctrl.tracker.plan_trajectory.duration == pytest.approx(nominal.duration)
    # with a margin that leaves room for part of it, the caution is graded to the time left
    ctrl, cautious, t = late_by(1.7, lag_margin=1.8)
    regraded = ctrl.tracker.plan_trajectory
    assert ctrl.replans == 1 and ctrl._cautious
    assert nominal.duration + 1e-6 < regraded.duration and t + regraded.duration <= horizon - HazardSettings().time_reserve + 1e-9
    # lag_margin None: never
    ctrl, cautious, _ = late_by(0.5, lag_margin=None)
    assert ctrl.tracker.plan_trajectory is cautious and ctrl.replans == 0


def test_no_evidence_is_taken_at_the_goal():
    # at the goal a slip alarm (the body rocking as a heavy robot settles) would re-time nothing: none is taken
    from types import SimpleNamespace

    from planmpc.control.estimator import BodyEstimate
    from planmpc.control.registry import build_controller, default_plan

    fig4 = load_problem("paper-fig4")
    nominal = default_plan("combined", fig4).trajectory
    end = fig4.path.end
    at_rest = BodyEstimate(float(end.x), float(end.y), float(end.heading), 0.0, 0.0, 0.0, 0.0, 0.0, 0.01, 0.01)
    reading = SimpleNamespace(t=nominal.duration, omega_r=0.0, omega_l=0.0)
    for s, taken in ((fig4.path.length, False), (fig4.path.length - 0.5, True)):
        ctrl = build_controller("combined", fig4, nominal, 0.01, nominal.duration + 5.0)
        calls: list[str] = []
        ctrl.estimator.update = lambda _reading: at_rest  # type: ignore[method-assign]
        ctrl.detector.update = lambda *a, _c=calls, _d=ctrl.detector.update: _c.append("detector") or _d(*a)  # type: ignore[method-assign]
        ctrl.belief.update = lambda *a, _c=calls, _b=ctrl.belief.update: _c.append("belief") or _b(*a)  # type: ignore[method-assign]
        ctrl.tracker.s = s
        ctrl.step(reading)  # type: ignore[arg-type]
        assert (calls == ["detector", "belief"]) is taken, (s, calls)

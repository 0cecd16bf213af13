"""JSON-ready summaries and plain-text tables of problems and bodies (no matplotlib here)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..actuation import limit_check
from ..body import Body, MassProperties, load_events
from ..geometry import Arc, Pose, wrap_angle
from ..problem import Problem

if TYPE_CHECKING:
    from ..planning.result import VelocityPlan
    from ..planning.violations import ProfileCheck


#: Friction use above which a profile is reported as slipping (1 up to the solvers' tolerance).
SLIP_THRESHOLD = 1.0 + 1e-6


def friction_fields(check: ProfileCheck | None, prefix: str = "") -> dict[str, Any]:
    """``friction_use_max`` (-) and ``friction_use_max_at_s`` (m) of a checked profile (None: no profile)."""
    if check is None:
        return {f"{prefix}friction_use_max": None, f"{prefix}friction_use_max_at_s": None}
    k = int(np.argmax(check.friction_use))
    return {f"{prefix}friction_use_max": check.friction_use_max, f"{prefix}friction_use_max_at_s": float(check.s[k])}


def friction_warning(use: float | None, at_s: float | None, what: str) -> str:
    """One line when a profile's friction use is above 1 ("" otherwise)."""
    if use is None or at_s is None or not use > SLIP_THRESHOLD:
        return ""
    return (
        f"{what} uses {use:.2f} of the available friction at s = {at_s:.2f} m: above 1 the quasi-static model "
        "predicts that the wheels slip (plan --profile optimal keeps it at 1 or below)"
    )


def _pose(p: Pose) -> list[float]:
    return [p.x, p.y, math.degrees(wrap_angle(p.heading))]


def mass_properties_dict(props: MassProperties) -> dict[str, Any]:
    """``mass`` (kg), ``cog`` [x, y, z] (m) and ``inertia`` 3x3 (kg m^2, about the CoG)."""
    return {"mass": props.mass, "cog": list(props.cog), "inertia": [list(row) for row in props.inertia]}


def problem_summary(problem: Problem, heuristic_check: ProfileCheck | None = None) -> dict[str, Any]:
    """The ``check --json`` object: the spec's keys plus limits, surface, loads, the motor check, and what
    the paper's heuristic profile does to the floor (``heuristic_friction_use_max`` and where; null when
    ``heuristic_check`` is None: no heuristic profile)."""
    sections = []
    for sec, spec in zip(problem.path.sections, problem.path_spec.sections):
        item: dict[str, Any] = {
            "type": sec.kind,
            "length": sec.length,
            "start": _pose(sec.start),
            "end": _pose(sec.end),
        }
        if isinstance(sec, Arc):
            item["radius"] = sec.radius
            item["turn_deg"] = math.degrees(sec.turn)
        item["v_max"] = spec.v_max
        sections.append(item)
    lim = problem.limits
    check = limit_check(problem.robot, lim)
    robot = problem.robot
    return {
        "name": problem.name,
        "description": problem.description,
        "source": problem.source,
        "length": problem.path.length,
        "v_start": problem.v_start,
        "v_end": problem.v_end,
        "sections": sections,
        "limits": {"v_max": lim.v_max, "a_max": lim.a_max, "omega_max": lim.omega_max, "alpha_max": lim.alpha_max, "j_max": lim.j_max},
        "robot": {
            "mass": robot.mass,
            "yaw_inertia": robot.yaw_inertia,
            "lr": robot.lr,
            "lf": robot.lf,
            "track": robot.track,
            "wheel_radius": robot.wheel_radius,
            "cg_height": robot.cg_height,
            "wheel_inertia": robot.wheel_inertia,
            "body": None if robot.body is None else robot.body.source,
        },
        "motor_check": {
            "ok": check.ok,
            "voltage_ratio": check.voltage_ratio,
            "current_ratio": check.current_ratio,
        },
        "surface": {
            "mu": problem.surface.mu,
            "patches": [{"s": [p.s_start, p.s_end], "mu": p.mu} for p in problem.surface.patches],
        },
        "loads": [
            {"mass": ld.mass, "position": list(ld.position), "at_s": ld.at_s, "until_s": ld.until_s}
            for ld in problem.loads
        ],
        **friction_fields(heuristic_check, "heuristic_"),
    }


def format_problem_summary(summary: dict[str, Any]) -> str:
    """A readable multi-line summary of :func:`problem_summary`."""
    lines = [f"{summary['name']}: {summary['description']}".rstrip(": ")]
    lines.append(
        f"path: {len(summary['sections'])} sections, {summary['length']:.3f} m, "
        f"v_start {summary['v_start']:g} m/s, v_end {summary['v_end']:g} m/s"
    )
    lines.append("")
    lines.append(f"{'#':>3}  {'type':<4}  {'length m':>9}  {'radius m':>8}  {'turn deg':>8}  {'v_max m/s':>9}  {'end x, y m; heading deg':<26}")
    for i, sec in enumerate(summary["sections"]):
        radius = f"{sec['radius']:8.3f}" if "radius" in sec else " " * 8
        turn = f"{sec['turn_deg']:8.1f}" if "turn_deg" in sec else " " * 8
        vmax = f"{sec['v_max']:9.2f}" if sec["v_max"] is not None else " " * 9
        ex, ey, eh = sec["end"]
        lines.append(f"{i:>3}  {sec['type']:<4}  {sec['length']:9.3f}  {radius}  {turn}  {vmax}  {ex:8.3f}, {ey:8.3f}; {eh:7.1f}")
    lines.append("")
    lim = summary["limits"]
    lines.append(
        f"limits: v_max {lim['v_max']:g} m/s, a_max {lim['a_max']:g} m/s^2, omega_max {lim['omega_max']:g} rad/s, "
        f"alpha_max {lim['alpha_max']:g} rad/s^2, j_max {lim['j_max']:g} m/s^3"
    )
    rob = summary["robot"]
    lines.append(
        f"robot: {rob['mass']:.2f} kg, J {rob['yaw_inertia']:.3f} kg m^2, L_R {rob['lr']:.3f} m, L_F {rob['lf']:.3f} m, "
        f"track {rob['track']:g} m, wheel radius {rob['wheel_radius']:g} m" + (f", body {rob['body']}" if rob["body"] else "")
    )
    mc = summary["motor_check"]
    verdict = "reach" if mc["ok"] else "DO NOT reach"
    lines.append(
        f"motors {verdict} all limits at once: {100 * mc['voltage_ratio']:.0f}% of voltage_max, "
        f"{100 * mc['current_ratio']:.0f}% of current_max at the worst corner"
    )
    surf = summary["surface"]
    patches = ", ".join(f"mu {p['mu']:g} on s [{p['s'][0]:g}, {p['s'][1]:g}] m" for p in surf["patches"])
    lines.append(f"surface: mu {surf['mu']:g}" + (f"; patches: {patches}" if patches else ""))
    for ld in summary["loads"]:
        until = "the end" if ld["until_s"] is None else f"s = {ld['until_s']:g} m"
        lines.append(f"load: {ld['mass']:g} kg at {ld['position']} m from s = {ld['at_s']:g} m to {until}")
    use = summary.get("heuristic_friction_use_max")
    if use is None:
        lines.append("friction use of the heuristic profile: none (the heuristic finds no profile)")
    else:
        verdict = "above 1: the wheels would slip" if use > SLIP_THRESHOLD else "within the friction circles"
        lines.append(
            f"friction use of the heuristic profile: max {use:.3f} at s = {summary['heuristic_friction_use_max_at_s']:.2f} m ({verdict})"
        )
    return "\n".join(lines)


def body_summary(body: Body) -> dict[str, Any]:
    """The ``body --json`` object for a particle body."""
    centres, masses, owner = body.particles()
    out = mass_properties_dict(body.mass_properties())
    out.update(
        source=body.source,
        particle=body.particle,
        wheelbase=body.wheelbase,
        lr=out["cog"][0],
        lf=body.wheelbase - out["cog"][0],
        particles=int(len(masses)),
        blocks=[
            {"name": b.name, "mass": float(masses[owner == i].sum()), "particles": int((owner == i).sum())}
            for i, b in enumerate(body.blocks)
        ],
    )
    return out


def robot_body_summary(problem: Problem) -> dict[str, Any]:
    """The ``body --json`` object for a problem's robot: the empty robot and each load interval."""
    robot = problem.robot
    out = body_summary(robot.body) if robot.body is not None else mass_properties_dict(robot.mass_properties)
    out.update(source=problem.source, problem=problem.name, lr=robot.lr, lf=robot.lf, wheelbase=robot.wheelbase)
    edges = [0.0, *[s for s in load_events(problem.loads) if s < problem.path.length], problem.path.length]
    out["intervals"] = [
        {"s": [a, b], **mass_properties_dict(problem.mass_properties_at(a))} for a, b in zip(edges[:-1], edges[1:])
    ]
    return out


def format_mass_properties(summary: dict[str, Any]) -> str:
    """Readable mass, CoG and inertia (and per-block masses / load intervals when present)."""
    lines = []
    if summary.get("source"):
        lines.append(f"source: {summary['source']}")
    if "particles" in summary:
        lines.append(f"particles: {summary['particles']} cubes of {summary['particle']:g} m")
    lines.append(f"mass: {summary['mass']:.4f} kg")
    cx, cy, cz = summary["cog"]
    lines.append(f"CoG: x {cx:.4f} m (L_R), y {cy:.4f} m, z {cz:.4f} m; L_F {summary['lf']:.4f} m")
    lines.append("inertia about the CoG (kg m^2):")
    for row in summary["inertia"]:
        lines.append("  " + "  ".join(f"{v:10.5f}" for v in row))
    for block in summary.get("blocks", []):
        lines.append(f"  block {block['name']}: {block['mass']:.3f} kg in {block['particles']} particles")
    intervals = summary.get("intervals", [])
    for item in intervals if len(intervals) > 1 else []:
        a, b = item["s"]
        lines.append(
            f"  s in [{a:g}, {b:g}] m: {item['mass']:.2f} kg, CoG ({item['cog'][0]:.3f}, {item['cog'][1]:.3f}, "
            f"{item['cog'][2]:.3f}) m, J_zz {item['inertia'][2][2]:.3f} kg m^2"
        )
    return "\n".join(lines)


def plan_summary(problem: Problem, plan: VelocityPlan, check: ProfileCheck | None = None) -> dict[str, Any]:
    """The ``plan --json`` object (spec keys plus junction speeds, planner info and, from ``check``, the
    largest friction use and where; null without a check)."""
    traj = plan.trajectory
    assert traj is not None, "plan_summary needs a plan with a trajectory"
    peak = traj.extrema()
    return {
        "problem": problem.name,
        "profile": plan.profile,
        "length": problem.path.length,
        "total_time": traj.duration,
        "solve_ms": plan.solve_ms,
        "sections": plan.sections.as_dicts(),
        "peak": {k: peak[k] for k in ("v", "a", "omega", "alpha", "jerk")},
        "omega_steps": [float(x) for x in traj.omega_steps()],
        "junction_v": [float(x) for x in plan.junction_v],
        "info": {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in plan.info.items()},
        **friction_fields(check),
    }


def format_plan_summary(summary: dict[str, Any]) -> str:
    """A readable table of the sections of :func:`plan_summary`."""
    lines = [
        f"{summary['problem']}: {summary['profile']} profile, {summary['length']:.3f} m in {summary['total_time']:.4f} s "
        f"(solved in {summary['solve_ms']:.3g} ms)",
        "",
        f"{'#':>3} {'type':<4} {'L m':>7} {'cap m/s':>7} {'a m/s2':>6} {'v_in':>6} {'v_peak':>6} {'v_out':>6} "
        f"{'d_A m':>7} {'d_C m':>7} {'d_D m':>7} {'t_A s':>6} {'t_C s':>6} {'t_D s':>6}",
    ]
    for i, s in enumerate(summary["sections"]):
        lines.append(
            f"{i:>3} {s['type']:<4} {s['length']:7.3f} {s['v_cap']:7.3f} {s['a_limit']:6.3f} {s['v_entry']:6.3f} "
            f"{s['v_peak']:6.3f} {s['v_exit']:6.3f} {s['d_accel']:7.3f} {s['d_cruise']:7.3f} {s['d_decel']:7.3f} "
            f"{s['t_accel']:6.3f} {s['t_cruise']:6.3f} {s['t_decel']:6.3f}"
        )
    pk = summary["peak"]
    lines.append("")
    lines.append(
        f"peak: v {pk['v']:.3f} m/s, a {pk['a']:.3f} m/s^2, omega {pk['omega']:.3f} rad/s, alpha {pk['alpha']:.3f} rad/s^2"
        + (f", jerk {pk['jerk']:.3f} m/s^3" if pk["jerk"] > 0 else "")
    )
    steps = summary["omega_steps"]
    if steps:
        lines.append("omega steps at the junctions (rad/s): " + ", ".join(f"{x:+.3f}" for x in steps))
    use = summary.get("friction_use_max")
    if use is not None:
        verdict = "above 1: the wheels would slip" if use > SLIP_THRESHOLD else "within the friction circles"
        lines.append(f"friction use: max {use:.3f} at s = {summary['friction_use_max_at_s']:.2f} m ({verdict})")
    return "\n".join(lines)


def format_simulation(result: Any) -> str:
    """A readable summary of a :class:`~planmpc.sim.result.SimResult`."""
    verdict = "completed" if result.completed else f"NOT completed ({result.status.value})"
    lines = [
        f"{result.problem}, controller {result.controller}: {verdict} at t = {result.time:.2f} s: {result.message}",
        f"error: max {result.error_max:.4f} m, rms {result.error_rms:.4f} m, final {result.error_final:.4f} m",
        f"slip: {result.slip_time:.2f} s in {result.slip_events} events",
    ]
    if result.plan_time:
        lines.append(f"time: {result.time:.2f} s against the plan's {result.plan_time:.2f} s ({result.time / result.plan_time - 1:+.0%})")
    lines += [
        f"plant: {result.substeps} RK4 substeps of {1e3 * result.control_period / result.substeps:.3g} ms per "
        f"{1e3 * result.control_period:.3g} ms control period; {result.time:.2f} s simulated in {result.wall_time:.3f} s "
        f"({result.real_time_factor:.0f}x real time)",
    ]
    if result.mpc.solves:
        m = result.mpc
        lines.append(f"mpc: {m.solves} solves, median {m.median_ms:.2f} ms, p95 {m.p95_ms:.2f} ms, max {m.max_ms:.2f} ms")
    if result.mu_estimate is not None:
        lines.append(f"mu estimate: {result.mu_estimate:.3f}")
    return "\n".join(lines)

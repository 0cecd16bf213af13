"""Settings of the high-level NMPC: horizon, step, weights, solver mode."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum


class SolveMode(str, Enum):
    """How each NMPC step is solved."""

    RTI = "rti"  # real-time iteration: one Gauss-Newton linearisation, one QP solve, warm started
    CONVERGED = "converged"  # ipopt to convergence on the nonlinear problem (a prebuilt nlpsol)
    OPTI = "opti"  # the same OCP written with casadi.Opti and ipopt: the straightforward baseline


@dataclass(frozen=True)
class NmpcSettings:
    """NMPC design values (SI units; weights on squared errors).

    Attributes
    ----------
    horizon : stages N
    dt : stage length (s); horizon * dt is the look-ahead (1.5 s by default)
    substeps : RK4 steps per stage of the prediction
    q_e : weight of the lateral offset from the path (1/m^2)
    q_chi : weight of the heading error (1/rad^2)
    offset_scale : the offset e costs ``q_e e^2 / sqrt(1 + (e / offset_scale)^2)`` (m): quadratic near the path,
        linear in |e| far from it (0: quadratic everywhere). Quadratically, a robot that has slid 0.4 m wide
        on ice is pulled back 4x harder than at 0.1 m: the plan aims steeply at the path within the
        horizon, arrives at an angle the floor's friction cannot turn out of at speed, and stops to pivot
    q_v : weight of the speed's deviation from the preference ((s/m)^2): small against q_e,
        so that the path comes first and the speed gives way. 0.25: a weak preference, so that the
        robot may fall a little behind the plan at junctions and at curves' entries, where a floor
        it has not yet seen (or has just found) cannot carry the plan's speed. Measured against 4 on
        the training scenarios (with ``r_split`` 1e4 in both): ``ice-on-curves`` 1000-1099 median max
        error 0.055 -> 0.035 m, mean 0.108 -> 0.083 m (36 runs better by more than 2 cm, 4 worse),
        ``mixed`` 1000-1059 median 0.049 -> 0.040 m, mean 0.125 -> 0.114 m (12 better, 4 worse),
        ``loads`` 1000-1059 median 0.043 -> 0.032 m (q_v alone), at about 0.3 s more a run; where the
        progress is held to the plan's clock as well (``q_lag`` 4) the gain is lost, and a speed weight
        lowered only where the belief is below the prior gains nothing: the gain is before detection
    q_omega : weight of the yaw rate's deviation from the plan's (a weak preference)
    q_lag : weight of the progress's lag behind the plan's progress (a weak preference: it gives
        the progress direction curvature, so the QP is well conditioned, without chasing a clock)
    q_goal : weight of the progress against the goal on the stages after the plan has ended at rest there
        (so that the robot settles at the goal rather than trading progress for lateral error)
    q_end : weight of progress past the stopping point (the path's end when it ends at rest)
    r_a, r_alpha : weights of the inputs' deviation from the plan's accelerations
    r_da, r_dalpha : input-rate weights (smoothness between stages)
    r_split : weight pulling the lateral-force split ``eta`` towards equal friction use. Large (1e4: a
        cost of 12.5 for 5 % of the weight's worth of lateral force moved between the wheels), because
        the real-time iteration linearises the friction rows: with a weak pull the QP meets both wheels'
        *linearised* rows by moving lateral force from one wheel to the other (each row falls along that
        direction, the true ones rise quadratically), so a plan that brakes at a_max while it turns on ice
        passes as feasible: on ``ice-on-curves`` 1169 with perfect detection the friction use evaluated
        at the RTI's solutions was 9-29x the limit just after the belief dropped, with 1e4 at most 2.4x
        (the state itself outside the circle). Measured against 1 (q_v 4): ``ice-on-curves`` 1000-1099
        mean max error 0.108 -> 0.104 m, none worse by more than 2 cm, 8 better; ``mixed`` 1000-1059
        2 timeouts -> 0; ``loads`` 1000-1059 unchanged (mean 0.068 m)
    terminal_factor : multiplies the state weights at the last stage
    slack_l1, slack_l2 : penalties of the friction-constraint slack (exact L1 plus quadratic)
    mu_margin : the friction circle uses mu_margin * mu (a safety factor on the belief)
    v_min : lowest speed the NMPC may plan (m/s; slightly negative lets it settle at the goal)
    v_reverse : how fast (m/s) the NMPC may back up once the robot has slid past the goal of a path that
        ends at rest by more than most of the goal tolerance (ice on the last metres of the approach): it
        backs up along the end's tangent, a straight line, instead of creeping back at ``v_min``
    sideslip : predict the tyres' sideslip near the friction limit (see :func:`.ocp.sideslip_velocity`)
    belief_stage : the stages before it (0.3 s by default) keep the nominal floor's friction circle (or the
        belief's where it is higher). The robot cannot change what the next few tenths of a second ask of
        the floor, and where the floor gives less than they ask the tyres saturate at its true limit
        whatever the plan says: asking there for the force that holds the path takes what the floor has,
        while a plan that cut that force down to the belief (which underestimates: one wheel saturated,
        the castor's share, the caution of :class:`.friction_belief.BeliefSettings`) gives the path up
        for nothing. The belief shapes the rest of the horizon: the speed shed before what lies ahead. 0
        applies the belief everywhere. Measured on the sweep's training scenarios (ice-on-curves
        1012-1059): with 4, combined was never worse than nmpc by more than 2 cm (9 of 48 with the
        belief's circle kept on curves, 10 of 48 with 8 stages gated so)
    belief_stage_hold : how long (s) after the friction belief last changed the first ``belief_stage`` stages
        keep the nominal floor's circle (a belief that never changes keeps it throughout). The reason for
        it (what the next tenths of a second ask is already committed) holds when the belief has just
        dropped; once the belief has stood longer than that, the motion was planned at it, and the
        nominal circle near the robot only lets the plan count on grip the floor is known not to have:
        on ice met wide of a curve, the plan would brake hard and pivot in those stages, which the
        floor cannot carry, and the robot stalls there, turning on the spot, again and again.
        With both this (0.5 s) and ``offset_scale`` (0.1 m), on the training scenarios: ice-on-curves
        1000-1199, combined's runs that end within 2 s of the time limit 19 -> 8 (timeouts 1 -> 0), mean max
        error 0.119 -> 0.118 m; mixed 1000-1099, completed 93 % -> 97 % (a prototype whose hold started one
        solve later); loads 1000-1099, completed 100 % -> 99 %, mean max error +2 mm (this code)
    slip_compensation : give the low level the wheel speeds that include the longitudinal slip the planned
        forces need (brush model at the belief), not the rolling ones
    rti_max_iterations : Gauss-Newton iterations per RTI step at most: more than one only while the new
        solution violates the nonlinear constraints by more than rti_violation (e.g. just after the
        friction belief dropped)
    rti_violation : violation (constraint units: m for the dynamics, friction use squared for the
        friction rows) below which one iteration is enough
    rti_converge_violation : when the RTI's solution still violates the nonlinear constraints by more than
        this, the step is solved to convergence by ipopt instead (0, the default: never; on the training
        scenarios the converged steps, 30-170 ms each, made the closed loop no better)
    qp_solver : the QP solver of the real-time iteration (:class:`.rti.QpSolver`: hpipm, osqp, daqp, ...)
    qp_max_iter : iteration cap of the interior-point QP solvers (HPIPM, proxqp)
    qp_tolerance : HPIPM's tolerances (stationarity, equality, inequality, complementarity; None: its
        defaults, 1e-8). 1e-3: a real-time iteration takes one QP step from a linearisation, so solving that
        QP far past the linearisation's own accuracy buys nothing. On 97 QPs of a combined run on
        paper-fig4 with ice on its arc, 5 iterations median against 7 and 0.46 ms a solve against 0.69,
        the steps within 7e-4 (median) and 0.022 (max) of the tight ones; on the training scenarios
        (seed 0; ice-on-curves, mixed, wet-braking-zones 1000-1059, loads 1000-1099) the closed loop's max
        errors equal the tight solves' within 2 cm on every run but two of mixed (one better, one worse)
    osqp_max_iter : OSQP iteration cap of one RTI solve (a fixed cap keeps runs deterministic)
    osqp_eps : OSQP absolute and relative tolerance
    ipopt_max_iter : ipopt iteration cap of one converged solve
    failures_before_fallback : consecutive failed solves before the controller falls back
    """

    horizon: int = 20
    dt: float = 0.075
    substeps: int = 1
    q_e: float = 800.0
    q_chi: float = 20.0
    offset_scale: float = 0.1
    q_v: float = 0.25
    q_omega: float = 0.2
    q_lag: float = 1.0
    q_goal: float = 200.0
    q_end: float = 2000.0
    r_a: float = 0.4
    r_alpha: float = 0.1
    r_da: float = 2.0
    r_dalpha: float = 0.5
    r_split: float = 1e4
    terminal_factor: float = 5.0
    slack_l1: float = 30.0
    slack_l2: float = 1000.0
    mu_margin: float = 0.85
    v_min: float = -0.1
    v_reverse: float = 0.5
    sideslip: bool = True
    slip_compensation: bool = True
    belief_stage: int = 4
    belief_stage_hold: float = 0.5
    rti_max_iterations: int = 3
    rti_violation: float = 0.05
    rti_converge_violation: float = 0.0
    qp_solver: str = "hpipm"
    qp_max_iter: int = 50
    qp_tolerance: float | None = 1e-3
    osqp_max_iter: int = 1000
    osqp_eps: float = 2e-5
    ipopt_max_iter: int = 100
    failures_before_fallback: int = 5

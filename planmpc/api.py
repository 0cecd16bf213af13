"""The documented Python API: plan a path, compare profiles, run planmpc's controllers in your own loop.

Everything here is exported by :mod:`planmpc` (``planmpc.__all__``); options
are keyword-only. The three jobs:

1. **Plan a custom path**: :func:`problem_from_dict` (or
   :func:`~planmpc.load_problem` for a file), then :func:`plan`.
2. **Compare profiles**: :func:`compare` (the heuristic, ruckig and the
   traction-aware optimum, each judged by the one checker, :func:`check`).
3. **Run planmpc's NMPC and low level in your own loop on your own plant**:
   :class:`RobotController`, fed a :class:`Reading` per control period,
   returns a :class:`Command` (motor voltages). :func:`simulate` runs the
   same controllers on planmpc's own plant, :func:`run_experiment` and
   :func:`write_experiment` the paper's experiment.

Units are SI throughout (m, s, rad, V); yaw counter-clockwise positive; body
frame x forward, y left. This facade is the stable surface: the controllers
behind it may change (their numbers do not, here).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, NamedTuple

if TYPE_CHECKING:
    from .experiment import ExperimentResult
    from .planning.comparison import Comparison
    from .planning.result import VelocityPlan
    from .planning.trajectory import Trajectory
    from .planning.violations import ProfileCheck
    from .problem import Problem
    from .sim.result import SimResult

Profile = Literal["heuristic", "ruckig", "optimal"]
Solver = Literal["fast", "exact"]
ControllerName = Literal["low", "fixed", "nmpc", "combined", "combined-fast", "perfect-detection", "clairvoyant"]
NmpcMode = Literal["rti", "converged", "opti"]


def problem_from_dict(data: Mapping[str, Any], *, name: str = "custom", base_dir: str | Path = ".") -> Problem:
    """A validated problem from a dict laid out like a problem file (docs/problem-format.md).

    Parameters
    ----------
    data
        The tables of a problem file as nested dicts and lists, e.g.
        ``{"path": {"sections": [{"type": "line", "length": 4.0}]}}``.
    name
        The problem's name when ``data`` has no ``name`` key; error messages
        name the problem where they would name a file.
    base_dir
        Directory a ``robot.body`` file name is relative to.

    Raises
    ------
    planmpc.InputError
        For malformed data, exactly as for a problem file (key, expected, got).
    """
    from .loader import parse_problem

    label = data.get("name", name)
    label = label if isinstance(label, str) and label and "/" not in label else name
    return parse_problem(dict(data), Path(base_dir) / label)


def plan(
    problem: Problem,
    *,
    profile: Profile = "heuristic",
    jerk: float | None = None,
    grid: int | None = None,
    solver: Solver = "fast",
) -> VelocityPlan:
    """The velocity profile of ``problem``.

    Parameters
    ----------
    problem
        The problem (:func:`~planmpc.load_problem`, :func:`problem_from_dict`).
    profile
        ``"heuristic"`` (the paper's two operations), ``"ruckig"`` (jerk
        limited) or ``"optimal"`` (traction-aware time-optimal).
    jerk
        ruckig only: the jerk limit (m/s^3; ``math.inf`` gives the heuristic);
        default ``problem.limits.j_max``.
    grid
        optimal only: grid intervals (default 1000, or 4 per piece on long paths).
    solver
        optimal only: ``"fast"`` (reachability passes) or ``"exact"`` (ipopt).

    Returns
    -------
    VelocityPlan
        ``.ok``, ``.status`` and ``.message`` (why, when infeasible);
        ``.trajectory`` (a :class:`~planmpc.planning.trajectory.Trajectory`:
        ``at_time(t)``, ``at_s(s)``, ``sample(dt)``, ``to_csv(file)``);
        ``.sections`` (the per-section table of ``plan --json``).
    """
    if profile == "heuristic":
        from .planning.heuristic import plan_heuristic

        return plan_heuristic(problem)
    if profile == "ruckig":
        from .planning.ruckig_profile import plan_ruckig

        return plan_ruckig(problem, jerk)
    if profile == "optimal":
        from .planning.optimal import plan_optimal

        return plan_optimal(problem, grid, solver)
    raise ValueError(f"profile must be heuristic, ruckig or optimal, got {profile!r}")


def compare(problem: Problem, *, grid: int | None = None, solver: Solver = "fast", jerk: float | None = None) -> Comparison:
    """The heuristic, ruckig and optimal profiles of ``problem``, each checked against every limit.

    Returns
    -------
    Comparison
        ``.methods[name].plan`` (a VelocityPlan) and ``.methods[name].check``
        (a :class:`~planmpc.planning.violations.ProfileCheck`: friction use
        along s, ``friction_use_max``, ``violations``); ``.failures`` lists
        the methods that found no profile.
    """
    from .planning.comparison import compare_profiles

    return compare_profiles(problem, grid, solver, jerk)


def check(problem: Problem, trajectory: Trajectory) -> ProfileCheck:
    """Check any trajectory along ``problem.path`` against every limit (dense samples, the project's models).

    Returns
    -------
    ProfileCheck
        ``friction_use_max`` (-; above 1 the wheels would slip), ``s`` and
        ``friction_use`` (arrays along the path), ``violations`` (constraint
        name -> largest relative excess, 0 where none).
    """
    from .planning.violations import check_profile

    return check_profile(problem, trajectory)


def simulate(
    problem: Problem,
    *,
    controller: ControllerName = "combined",
    seed: int = 0,
    plan: VelocityPlan | None = None,
    nmpc_mode: NmpcMode = "rti",
    progress: Callable[[float, float], None] | None = None,
    caution: float | None | Literal["default"] = "default",
) -> SimResult:
    """One closed-loop run on planmpc's plant, as ``planmpc simulate`` (same default controller: ``combined``).

    Parameters
    ----------
    problem
        The problem.
    controller
        ``"low"``, ``"fixed"``, ``"nmpc"``, ``"combined"`` (default), ``"combined-fast"``,
        ``"perfect-detection"`` or ``"clairvoyant"``.
    seed
        Seed of the sensor noise.
    plan
        The reference to follow (default: the heuristic profile for
        ``low``/``fixed``, the optimum on the nominal floor for the others).
        ``combined`` and ``perfect-detection`` take it as their first speed
        preference and at once re-time the path on their belief with the
        unproven floor's caution (``caution=None`` keeps it as given until
        their friction belief first changes), and again whenever the belief changes.
    nmpc_mode
        How the NMPC solves: ``"rti"``, ``"converged"`` or ``"opti"``.
    progress
        Called as ``progress(t, t_limit)`` every 10 simulated seconds.
    caution
        For ``combined`` and ``perfect-detection``: until the floor has shown a patch, curves are planned
        at the speed ``caution`` times the nominal mu carries (-; the default 0.3, i.e. mu 0.24 on a floor
        of 0.8; None: full speed until a patch is met, as ``combined-fast``). Lower is slower in tight
        curves and safer where ice may wait at a curve's entry; ignored by the other controllers.

    Returns
    -------
    SimResult
        ``.as_dict()`` is the ``simulate --json`` object; ``.log`` the time
        series (``log["x"]``, ``log.to_csv(file)``).

    Raises
    ------
    planmpc.sim.simulator.NoPlan
        When the reference planner finds no trajectory.
    """
    from .control.registry import caution_options
    from .sim.simulator import simulate as _simulate

    options: dict[str, object] = {"nmpc_mode": nmpc_mode}
    if caution != "default":
        options |= caution_options(controller, caution)
    return _simulate(problem, controller, seed, plan, progress=progress, controller_options=options)


def run_experiment(problem: Problem, *, seed: int = 0, progress: Callable[[str], None] | None = None) -> ExperimentResult:
    """``low``, ``nmpc`` and ``combined`` on ``problem`` (the paper's experiment); write it with :func:`write_experiment`."""
    from .experiment import run_experiment as _run

    return _run(problem, seed=seed, progress=progress)


def write_experiment(result: ExperimentResult, out: str | Path) -> list[Path]:
    """Write the experiment's figures, ``metrics.md``, ``metrics.json`` and ``report.md`` into ``out``.

    ``out`` is created if needed; it is replaced whole once everything is written.
    """
    from .report.experiment_report import write_experiment as _write

    return _write(result, out)


# -- your own loop ---------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class Reading:
    """What the robot's sensors read at one sampling instant: the input of :meth:`RobotController.step`.

    Attributes
    ----------
    t : float
        Time since the start (s); one reading per control period,
        ``t = k * controller.period``.
    omega_right, omega_left : float
        Driven wheels' angular velocities (rad/s, positive rolling forward),
        e.g. from the encoders (count difference over the last period).
    gyro : float
        Yaw rate (rad/s, counter-clockwise positive). Used by ``nmpc`` and
        ``combined`` (body estimate, slip detection); ``low``/``fixed`` ignore it.
    accel_x, accel_y : float
        Body-frame acceleration of the driven-axle midpoint (m/s^2, x
        forward, y left), what an accelerometer there reads (gravity
        removed). Used by ``nmpc`` and ``combined``; the slip detector and
        the friction estimate rely on it.
    pose : tuple of float or None
        ``(x, y, heading)`` (m, m, rad) of the driven-axle midpoint in the
        path's frame when a position fix arrived at this instant, else None.
        ``nmpc`` and ``combined`` need one every few periods (the bundled
        problems assume 20 Hz); ``low``/``fixed`` ignore it.
    """

    t: float
    omega_right: float
    omega_left: float
    gyro: float = 0.0
    accel_x: float = 0.0
    accel_y: float = 0.0
    pose: tuple[float, float, float] | None = None


class Command(NamedTuple):
    """The output of :meth:`RobotController.step`: motor voltages (V) for the next control period.

    Attributes
    ----------
    voltage_right, voltage_left : float
        Terminal voltage commands of the right and left motor (V), finite and
        within +-``robot.motor.voltage_max``; hold them for one period.
    wheel_speed_right, wheel_speed_left : float
        The wheel speeds (rad/s) the controller is tracking now (what it
        commanded its wheel loops), for logging and plots.
    """

    voltage_right: float
    voltage_left: float
    wheel_speed_right: float
    wheel_speed_left: float


class RobotController:
    """planmpc's controller for your own loop and plant: readings in, motor voltages out.

    Parameters
    ----------
    problem
        The problem: its robot (the controller's model), path, limits and
        nominal floor. The controller does not see the patches.
    controller
        ``"low"`` (the paper's low level: a self-tuning PID per wheel
        following the heuristic profile; wheel speeds only), ``"fixed"``
        (the same with fixed gains), ``"nmpc"`` (NMPC path tracking over the
        adaptive PIDs at the nominal mu) or ``"combined"`` (NMPC, slip
        detection, friction map and replanning; needs pose, gyro and
        accelerometer).
    plan
        The reference to follow (default as in :func:`simulate`).
    period
        Control period (s); default ``problem.sim.control_period``.
    horizon
        How long the controller may run (s); default the reference's
        duration plus ``problem.sim.time_margin``.
    nmpc_mode
        ``"rti"`` (default), ``"converged"`` or ``"opti"``.

    Raises
    ------
    planmpc.sim.simulator.NoPlan
        When the problem has no reference trajectory (the planner's reason).

    Notes
    -----
    Call :meth:`step` once per control period, at ``t = 0, period,
    2 period, ...``; apply the returned voltages until the next call. The
    first ``nmpc``/``combined`` controller of a process builds (and, with a
    C compiler, compiles once and caches) its NMPC, which takes seconds.
    """

    def __init__(
        self,
        problem: Problem,
        *,
        controller: ControllerName = "combined",
        plan: VelocityPlan | None = None,
        period: float | None = None,
        horizon: float | None = None,
        nmpc_mode: NmpcMode = "rti",
    ) -> None:
        from .control.registry import CONTROLLER_NAMES, build_controller, default_plan
        from .sim.simulator import NoPlan

        if controller not in CONTROLLER_NAMES:
            raise ValueError(f"controller must be one of {', '.join(CONTROLLER_NAMES)}, got {controller!r}")
        reference = plan if plan is not None else default_plan(controller, problem)
        if not reference.ok or reference.trajectory is None:
            raise NoPlan(f"{reference.status.value}: {reference.message}")
        self.problem = problem
        self.name: str = controller
        self.trajectory: Trajectory = reference.trajectory
        self.period: float = problem.sim.control_period if period is None else float(period)
        if not (math.isfinite(self.period) and self.period > 0):
            raise ValueError(f"period must be a positive number of seconds, got {period!r}")
        self.horizon: float = self.trajectory.duration + problem.sim.time_margin if horizon is None else float(horizon)
        self._impl = build_controller(controller, problem, self.trajectory, self.period, self.horizon, nmpc_mode=nmpc_mode)
        names = self._impl.telemetry_names
        self._ref = (names.index("ref_r"), names.index("ref_l")) if "ref_r" in names else None

    def step(self, reading: Reading) -> Command:
        """The motor voltages for the next control period, from this instant's ``reading``."""
        from .sim.sensors import SensorReading

        raw = SensorReading(
            t=float(reading.t),
            counts_r=0,
            counts_l=0,
            omega_r=float(reading.omega_right),
            omega_l=float(reading.omega_left),
            gyro=float(reading.gyro),
            accel_x=float(reading.accel_x),
            accel_y=float(reading.accel_y),
            pose=None if reading.pose is None else tuple(float(x) for x in reading.pose),  # type: ignore[arg-type]
        )
        v_r, v_l = self._impl.step(raw)
        if self._ref is not None:
            tel = self._impl.telemetry
            w_r, w_l = float(tel[self._ref[0]]), float(tel[self._ref[1]])
        else:
            w_r = w_l = math.nan
        return Command(float(v_r), float(v_l), w_r, w_l)

    @property
    def finished(self) -> bool:
        """True once the reference has ended and the controller has nothing more to do."""
        return bool(self._impl.finished)

    @property
    def mu_estimate(self) -> float | None:
        """The friction coefficient the controller believes is under the robot (``combined``; None otherwise)."""
        value = self._impl.mu_estimate
        return None if value is None else float(value)


__all__ = [
    "Command",
    "Reading",
    "RobotController",
    "check",
    "compare",
    "plan",
    "problem_from_dict",
    "run_experiment",
    "simulate",
    "write_experiment",
]

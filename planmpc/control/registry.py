"""The controllers ``planmpc simulate --controller`` can run, by name.

Each entry builds a complete controller (:class:`~.base.Controller`) from the
problem, the planned trajectory, the control period and the time horizon.
New controllers (the NMPC and the combined supervisor) register here.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import TYPE_CHECKING, Literal

from ..surface import Surface

# The builders import their controllers when called: naming the controllers (the command line's
# --controller choices) imports none of them.
if TYPE_CHECKING:
    from ..planning.result import VelocityPlan
    from ..planning.trajectory import Trajectory
    from ..problem import Problem
    from .base import Controller
    from .curve_hazard import HazardSettings

ControllerName = Literal["low", "fixed", "nmpc", "combined", "perfect-detection", "clairvoyant"]
Builder = Callable[..., "Controller"]  # (problem, trajectory, period, horizon, **options) -> controller


def _low(problem: Problem, trajectory: Trajectory, period: float, horizon: float, **options: object) -> Controller:
    from .low_level import LowLevelController, LowLevelDesign

    along = problem.mass_properties_along if problem.loads else None
    return LowLevelController(problem.robot, trajectory, period, horizon, LowLevelDesign(), mu=problem.surface.mu, name="low", props_along=along)


def _fixed(problem: Problem, trajectory: Trajectory, period: float, horizon: float, **options: object) -> Controller:
    from .low_level import LowLevelController, LowLevelDesign

    design = LowLevelDesign(adaptation=None, model_schedule=bool(options.get("model_schedule", False)))
    along = problem.mass_properties_along if problem.loads else None
    return LowLevelController(problem.robot, trajectory, period, horizon, design, mu=problem.surface.mu, name="fixed", props_along=along)


#: Grid of the optimal planner when the high level replans (intervals).
REPLAN_GRID = 400


def replan_planner(problem: Problem) -> VelocityPlan:
    """The optimal planner as the high level uses it to re-time the rest of a path.

    :data:`REPLAN_GRID` intervals, or four per piece on paths with more pieces
    than that allows (every piece boundary must be a node).
    """
    from ..planning.optimal import plan_optimal
    from ..planning.pieces import build_pieces

    pieces = len(build_pieces(problem))
    return plan_optimal(problem, grid=max(REPLAN_GRID, 4 * pieces))


def nominal_floor_plan(problem: Problem) -> VelocityPlan:
    """The plan the high level starts from: the optimal profile on the floor it expects (the nominal mu, no
    patches: it cannot know them), at the NMPC's friction margin (it asks for no more than the NMPC allows)."""
    return replan_planner(dataclasses.replace(problem, surface=_margin(Surface(problem.surface.mu))))


def true_floor_plan(problem: Problem) -> VelocityPlan:
    """The clairvoyant controller's first plan: the optimal profile on the true floor, at the NMPC's margin."""
    return replan_planner(dataclasses.replace(problem, surface=_margin(problem.surface)))


def _margin(surface: Surface) -> Surface:
    from .nmpc.settings import NmpcSettings

    return surface.scaled(NmpcSettings().mu_margin)


BeliefKind = Literal["learned", "nominal", "touch", "clairvoyant"]


def _hazard(kind: BeliefKind, option: object, unproven: bool = True) -> HazardSettings | None:
    """The curve hazard of a controller: the learning ones have it unless ``option`` is False (or its settings);
    ``unproven`` False drops the caution before a patch is met from the default settings."""
    from .curve_hazard import HazardSettings

    if kind not in ("learned", "touch") or option is False:
        return None
    default = HazardSettings() if unproven else HazardSettings(unproven=None)
    if isinstance(option, dict):
        return dataclasses.replace(default, **option)
    return option if isinstance(option, HazardSettings) else default


def _high(kind: BeliefKind, name: str, unproven: bool = True) -> Builder:
    def build(problem: Problem, trajectory: Trajectory, period: float, horizon: float, **options: object) -> Controller:
        from . import friction_belief as fb
        from .high_level import HighLevelController
        from .nmpc.settings import NmpcSettings, SolveMode
        from .slip import SlipDetector, SlipSettings

        mode = SolveMode(options.get("nmpc_mode", SolveMode.RTI))
        settings = options.get("nmpc_settings") or NmpcSettings()
        belief_settings = options.get("belief_settings") or fb.BeliefSettings()
        assert isinstance(settings, NmpcSettings) and isinstance(belief_settings, fb.BeliefSettings)
        mu = problem.surface.mu
        belief: fb.FrictionBeliefLike
        detector = None
        if kind == "learned":
            belief = fb.FrictionBelief(problem.robot, mu, period, belief_settings)
            slip_settings = SlipSettings.for_problem(problem, period)
            overrides = options.get("slip_overrides")
            if overrides:
                slip_settings = dataclasses.replace(slip_settings, **overrides)  # type: ignore[arg-type]
            detector = SlipDetector(problem.robot, slip_settings)
        elif kind == "nominal":
            belief = fb.NominalBelief(mu)
        elif kind == "touch":
            belief = fb.TouchOracleBelief(problem.surface)
        else:
            belief = fb.ClairvoyantBelief(problem.surface)
        return HighLevelController(
            problem, trajectory, period, horizon, belief=belief, detector=detector,
            planner=replan_planner if options.get("replan", True) else None, mode=mode,
            settings=settings, name=name,
            hazard=_hazard(kind, options.get("hazard", True), unproven),
        )

    return build


#: The controllers that take the unproven floor's caution (``caution_options``).
CAUTIOUS: tuple[str, ...] = ("combined", "perfect-detection")


def caution_options(controller: str, caution: float | None) -> dict[str, object]:
    """The builder options that set the unproven floor's caution of ``controller`` to ``caution``.

    ``caution`` is the fraction of the nominal mu the curves are planned for until a patch has been met
    (:class:`~.curve_hazard.HazardSettings` ``unproven``), None for none (``combined-fast``). Empty for the
    controllers without it.

    Raises
    ------
    ValueError
        Unless ``caution`` is None or a number in (0, 1].
    """
    caution = checked_caution(caution)
    return {"hazard": {"unproven": caution}} if controller in CAUTIOUS else {}


def checked_caution(caution: object) -> float | None:
    """``caution`` as a float in (0, 1], or None; ValueError otherwise (the one check of the CLI and the API)."""
    if caution is None:
        return None
    if isinstance(caution, bool) or not isinstance(caution, (int, float)) or not 0.0 < caution <= 1.0:
        raise ValueError(f"caution must be a fraction in (0, 1] of the nominal mu, or none, got {caution!r}")
    return float(caution)


#: High-level controllers and the plan each starts from.
_FIRST_PLAN = {
    "nmpc": nominal_floor_plan, "combined": nominal_floor_plan, "combined-fast": nominal_floor_plan,
    "perfect-detection": nominal_floor_plan, "clairvoyant": true_floor_plan,
}


def default_plan(name: str, problem: Problem) -> VelocityPlan:
    """The plan a controller starts from unless told otherwise: the paper's heuristic for the low level,
    the traction-aware optimum on the nominal floor for the high level (on the true floor for the clairvoyant one)."""
    from ..planning.heuristic import plan_heuristic

    first = _FIRST_PLAN.get(name)
    return first(problem) if first is not None else plan_heuristic(problem)


#: name -> (builder, one-line description)
CONTROLLERS: dict[str, tuple[Builder, str]] = {
    "low": (_low, "the paper's low level: self-tuning pole-placement PID per wheel on the heuristic profile, no position feedback"),
    "fixed": (_fixed, "the same wheel-speed loops with PID gains fixed for the nominal robot (for comparison)"),
    "nmpc": (_high("nominal", "nmpc"), "path-following NMPC over the adaptive PIDs at the nominal mu, no slip detection (the ablation)"),
    "combined": (
        _high("learned", "combined"),
        "NMPC + adaptive PIDs + slip detection and a friction belief learned from slip and grip; tight curves driven "
        "at what a patch could carry until the floor proves itself",
    ),
    "combined-fast": (
        _high("learned", "combined-fast", unproven=False),
        "combined without caution on the unproven floor: full speed in every curve until a patch is met (faster, "
        "less accurate where a patch waits at a curve)",
    ),
    "perfect-detection": (
        _high("touch", "perfect-detection"),
        "combined handed each patch's true mu the instant a wheel touches it (isolates detection delay from reaction)",
    ),
    "clairvoyant": (_high("clairvoyant", "clairvoyant"), "combined knowing the whole floor from the start (an upper reference)"),
}
CONTROLLER_NAMES: tuple[str, ...] = tuple(CONTROLLERS)


def build_controller(
    name: str, problem: Problem, trajectory: Trajectory, period: float, horizon: float, **options: object
) -> Controller:
    """The controller called ``name``; ``options`` reach its builder.

    The high level takes ``nmpc_mode`` (a :class:`~.nmpc.settings.SolveMode` value),
    ``nmpc_settings`` (:class:`~.nmpc.settings.NmpcSettings`), ``replan`` (False: never re-time the
    reference, neither when the belief changes nor as the fallback after failed solves), ``hazard``
    (False: no caution in the curves, :mod:`.curve_hazard`; a dict: fields of its
    :class:`~.curve_hazard.HazardSettings` replaced; ``combined`` and ``perfect-detection`` have it,
    ``combined-fast`` without the ``unproven`` floor's caution) and, for ``combined``, ``belief_settings``
    (:class:`~.friction_belief.BeliefSettings`) and ``slip_overrides`` (fields of
    :class:`~.slip.SlipSettings` replaced in the problem's detector settings). ``fixed`` takes
    ``model_schedule`` (True: its gains follow the loads on board, :class:`~.low_level.LowLevelDesign`).
    The ablations of a mechanism (the tests' and the tuning's) go through these options.

    Raises
    ------
    ValueError
        For an unknown name.
    """
    try:
        builder = CONTROLLERS[name][0]
    except KeyError:
        raise ValueError(f"unknown controller {name!r}; expected one of {', '.join(CONTROLLER_NAMES)}") from None
    return builder(problem, trajectory, period, horizon, **options)

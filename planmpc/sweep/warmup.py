"""Compile the models a sweep needs once, in the main process, before the workers start.

Workers that start with an empty compile cache would each compile the plant and
the NMPC's linearisation themselves (about 10 s each, at the same time); done
once here, they find the libraries in the cache (:mod:`planmpc.dynamics.compile`; the planner's
passes, :mod:`planmpc.planning.passes_c`, likewise).
A remote Dask cluster's workers compile on their first task instead (their
cache is theirs); the cache's atomic writes make that safe.
"""

from __future__ import annotations

from collections.abc import Sequence

from .tasks import ScenarioRef

#: Controllers that solve an NMPC (compile its linearisation).
NMPC_CONTROLLERS = ("nmpc", "combined")


def compile_models(scenarios: Sequence[ScenarioRef], controllers: Sequence[str]) -> None:
    """Build (and so compile and cache) the plant and NMPC functions of every distinct robot among ``scenarios``.

    Also the optimal planner's compiled passes (every controller plans).
    """
    from ..dynamics.params import PlantParams
    from ..dynamics.plant import Plant, rest_state
    from ..planning import passes_c

    passes_c.library()

    plants: set[tuple[object, ...]] = set()
    ocps: set[tuple[object, ...]] = set()
    for ref in scenarios:
        problem = ref.problem()
        key = (problem.robot, problem.sim.control_period, problem.sim.max_step)
        if key not in plants:
            plants.add(key)
            params = PlantParams.from_robot(problem.robot, problem.robot.mass_properties, problem.surface.mu)
            Plant(params, rest_state(0.0, 0.0, 0.0), problem.sim.control_period, problem.sim.max_step)
        if any(c in NMPC_CONTROLLERS for c in controllers) and (problem.robot, problem.limits) not in ocps:
            ocps.add((problem.robot, problem.limits))
            from ..control.nmpc.ocp import Ocp
            from ..control.nmpc.rti import RtiSolver
            from ..control.nmpc.settings import NmpcSettings

            RtiSolver(Ocp.shared(problem.robot, problem.limits, NmpcSettings()))

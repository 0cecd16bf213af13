"""The high level: NMPC time per step in closed loop, RTI and converged, against an Opti + ipopt baseline.

Each entry is one closed-loop run of the combined controller on a bundled
problem (the plant, sensors, slip detection and replanning all running); its
median and p95 are over the NMPC solves of that run. The three solution modes
run the same OCP on the same problem and seed in the same process, so their
ratio compares like with like: RTI (one linearisation, one HPIPM solve), the
converged ipopt solve (a prebuilt nlpsol, warm started) and the baseline, the
same OCP written with ``casadi.Opti`` and solved by ipopt each step. The note
gives each run's RMS tracking error, for the RTI-vs-converged check (issue 6:
within 10 %). The full run also times the RTI with its other QP solvers
(:data:`OTHER_QP_SOLVERS`) on the same problems.
"""

from __future__ import annotations

from planmpc.control.nmpc.settings import NmpcSettings
from planmpc.loader import load_problem
from planmpc.sim.simulator import simulate

from .harness import BenchResult, progress

#: Problems of the suite (quick runs only the first).
PROBLEMS = ("paper-course", "icy-arcs")


#: The RTI's other QP solvers, timed beside the default on the full (not the quick) run.
OTHER_QP_SOLVERS = ("hpipm-casadi", "osqp")


def _entry(
    name: str, problem: str, mode: str, baseline: BenchResult | None = None, settings: NmpcSettings | None = None
) -> tuple[BenchResult, float]:
    progress(f"combined on {problem}, NMPC mode {mode}" + (f", QP solver {settings.qp_solver}" if settings else ""))
    options: dict[str, object] = {"nmpc_mode": mode}
    if settings is not None:
        options["nmpc_settings"] = settings
    r = simulate(load_problem(problem), "combined", seed=0, controller_options=options)
    m = r.mpc
    note = f"{m.solves} solves, {m.failures} failed; RMS error {r.error_rms:.4f} m, max {r.error_max:.3f} m"
    if baseline is None:
        return BenchResult(name, m.median_ms, m.p95_ms, m.solves, note=note), r.error_rms
    ratio = m.median_ms / baseline.median_ms
    return BenchResult(name, m.median_ms, m.p95_ms, m.solves, baseline=baseline.name, ratio=ratio, note=note), r.error_rms



def run(quick: bool) -> list[BenchResult]:
    """RTI, converged and Opti per-step times in closed loop."""
    results: list[BenchResult] = []
    for problem in PROBLEMS[:1] if quick else PROBLEMS:
        opti, _ = _entry(f"NMPC Opti + ipopt (baseline), {problem}", problem, "opti")
        converged, rms_conv = _entry(f"NMPC converged ipopt, {problem}", problem, "converged", opti)
        rti, rms_rti = _entry(f"NMPC RTI ({NmpcSettings().qp_solver.upper()}), {problem}", problem, "rti", opti)
        rti = BenchResult(
            rti.name, rti.median_ms, rti.p95_ms, rti.runs, rti.baseline, rti.ratio,
            rti.note + f"; RMS {100 * (rms_rti / rms_conv - 1):+.1f}% against converged",
        )
        results += [opti, converged, rti]
        if quick:
            continue
        for qp in OTHER_QP_SOLVERS:
            other, rms_other = _entry(f"NMPC RTI ({qp}), {problem}", problem, "rti", opti, NmpcSettings(qp_solver=qp))
            results.append(BenchResult(
                other.name, other.median_ms, other.p95_ms, other.runs, other.baseline, other.ratio,
                other.note + f"; RMS {100 * (rms_other / rms_rti - 1):+.1f}% against the default RTI",
            ))
    return results

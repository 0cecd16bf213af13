"""The mutation check of issue 12: each mutant, applied alone, must make at least one test fail.

Each mutant is one textual change to one file of planmpc (a bug a user would
see). For each, this script copies the committed tree (``git archive HEAD``)
to a scratch directory, applies the change there, runs the tests meant to
catch it (or the whole suite) and reports which tests fail. The working tree is never touched.

Run from the repository root::

    python tests/mutants.py [--only NAME ...] [--jobs 2] [--full]

By default each mutant runs against the test modules named with it (the ones
meant to catch it: a failure there is a failure of the whole suite, and the
check takes minutes instead of a whole-suite run per mutant, about 8 min
each on two cores); ``--full`` runs the whole suite for each. It prints
``mutant -> failing tests`` and exits 1 if a mutant survives.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Mutant:
    """``old`` replaced by ``new`` (exactly once) in ``file``; ``tests``: the test modules meant to catch it."""

    name: str
    file: str
    old: str
    new: str
    tests: tuple[str, ...] = ()


MUTANTS = (
    Mutant(
        "plan --json peak.omega 1.5x too large",
        "planmpc/report/summary.py",
        '"peak": {k: peak[k] for k in ("v", "a", "omega", "alpha", "jerk")},',
        '"peak": {k: peak[k] * (1.5 if k == "omega" else 1.0) for k in ("v", "a", "omega", "alpha", "jerk")},',
        ("tests/test_cli_values.py",),
    ),
    Mutant(
        "omega_steps lose their sign",
        "planmpc/report/summary.py",
        '"omega_steps": [float(x) for x in traj.omega_steps()],',
        '"omega_steps": [abs(float(x)) for x in traj.omega_steps()],',
        ("tests/test_cli_values.py",),
    ),
    Mutant(
        "check --json drops the friction patches",
        "planmpc/report/summary.py",
        '"patches": [{"s": [p.s_start, p.s_end], "mu": p.mu} for p in problem.surface.patches],',
        '"patches": [],',
        ("tests/test_cli_values.py",),
    ),
    Mutant(
        "motor_check.ok inverted",
        "planmpc/report/summary.py",
        '"ok": check.ok,',
        '"ok": not check.ok,',
        ("tests/test_cli_values.py",),
    ),
    Mutant(
        "problems --json reports every length as 0",
        "planmpc/commands/problem_cmds.py",
        'rows.append({"name": name, "description": problem.description, "length": problem.path.length})',
        'rows.append({"name": name, "description": problem.description, "length": 0.0})',
        ("tests/test_cli_values.py",),
    ),
    Mutant(
        "experiment low_over_combined_max_error inverted",
        "planmpc/experiment.py",
        'out["low_over_combined_max_error"] = low.error_max / max(comb.error_max, 1e-9)',
        'out["low_over_combined_max_error"] = comb.error_max / max(low.error_max, 1e-9)',
        ("tests/test_cli_values.py", "tests/test_experiment.py"),
    ),
    Mutant(
        "heuristic infeasible unless v_end is reachable with a 5% margin",
        "planmpc/planning/heuristic.py",
        "if b_end_reach < v_end * v_end - _FEAS_TOL * scale:",
        "if b_end_reach < (1.05 * v_end) ** 2 - _FEAS_TOL * scale:",
        ("tests/test_heuristic.py",),
    ),
    Mutant(
        "pose noise doubled",
        "planmpc/sim/sensors.py",
        "float(state[_X]) + s.pose_noise * noise[0],\n                float(state[_Y]) + s.pose_noise * noise[1],",
        "float(state[_X]) + 2 * s.pose_noise * noise[0],\n                float(state[_Y]) + 2 * s.pose_noise * noise[1],",
        ("tests/test_sensors.py",),
    ),
    Mutant(
        "heading noise never applied",
        "planmpc/sim/sensors.py",
        "float(state[_HEADING]) + s.heading_noise * noise[2],",
        "float(state[_HEADING]),",
        ("tests/test_sensors.py",),
    ),
)


def run_mutant(m: Mutant, full: bool = False) -> tuple[Mutant, list[str], str]:
    """Apply ``m`` in a scratch copy of HEAD and run its test modules (``full``: the whole suite);
    (mutant, failing test ids, pytest's summary line)."""
    with tempfile.TemporaryDirectory(prefix="planmpc-mutant-") as tmp:
        archive = subprocess.run(["git", "archive", "HEAD"], cwd=ROOT, capture_output=True, check=True).stdout
        subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
        target = Path(tmp, m.file)
        text = target.read_text()
        if text.count(m.old) != 1:
            raise SystemExit(f"{m.name}: the text to mutate occurs {text.count(m.old)} times in {m.file}")
        target.write_text(text.replace(m.old, m.new))
        proc = subprocess.run(
            [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rf", "--tb=no", *([] if full or not m.tests else m.tests)],
            cwd=tmp, capture_output=True, text=True,
        )
        failed = sorted(set(re.findall(r"^FAILED (.+?)(?: - .*)?$", proc.stdout, flags=re.M)))
        summary = proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else proc.stderr[-300:]
        shutil.rmtree(Path(tmp, ".pytest_cache"), ignore_errors=True)
        return m, failed, summary


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", help="run only the mutants whose name contains one of these words")
    ap.add_argument("--jobs", type=int, default=1, help="mutants run at once (default 1)")
    ap.add_argument("--full", action="store_true", help="run the whole suite for each mutant, not only its test modules")
    args = ap.parse_args()
    chosen = [m for m in MUTANTS if not args.only or any(w in m.name for w in args.only)]
    survived = 0
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        for m, failed, summary in pool.map(lambda m: run_mutant(m, args.full), chosen):
            print(f"{m.name} -> {len(failed)} failing: {summary}")
            for test in failed:
                print(f"    {test}")
            survived += not failed
            sys.stdout.flush()
    print(f"{len(chosen) - survived} of {len(chosen)} mutants killed")
    return 1 if survived else 0


if __name__ == "__main__":
    raise SystemExit(main())

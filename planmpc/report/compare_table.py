"""The ``compare --json`` object and its markdown table (no matplotlib here)."""

from __future__ import annotations

import math
from typing import Any

from ..planning.comparison import Comparison
from ..planning.constraints import CONSTRAINT_NAMES


def compare_summary(cmp: Comparison) -> dict[str, Any]:
    """``problem`` and ``methods``: per method ``total_time`` (s), ``solve_ms``, ``friction_use_max``, ``violations``.

    Also ``status`` and ``info`` per method (non-finite numbers in ``info``,
    such as an infinite jerk limit, as null). Only for a comparison whose
    methods all found a profile (the command exits 3 otherwise).
    """
    methods: dict[str, Any] = {}
    for name, r in cmp.methods.items():
        assert r.check is not None, f"{name} has no profile"
        methods[name] = {
            "total_time": r.plan.total_time,
            "solve_ms": r.plan.solve_ms,
            "friction_use_max": r.check.friction_use_max,
            "violations": {k: r.check.violations[k] for k in CONSTRAINT_NAMES},
            "status": r.plan.status.value,
            "info": _finite(r.plan.info),
        }
    return {"problem": cmp.problem.name, "length": cmp.problem.path.length, "methods": methods}


def format_compare_table(summary: dict[str, Any]) -> str:
    """A markdown table: one row per method, time, solve time, friction use and every violation."""
    names = list(CONSTRAINT_NAMES)
    head = ["method", "total time s", "solve ms", "friction use max", *(f"{n} excess" for n in names)]
    lines = [
        f"{summary['problem']} ({summary['length']:.2f} m)",
        "",
        "| " + " | ".join(head) + " |",
        "|---|" + "---:|" * (len(head) - 1),
    ]
    for method, m in summary["methods"].items():
        cells = [method, f"{m['total_time']:.3f}", f"{m['solve_ms']:.3g}", f"{m['friction_use_max']:.3f}"]
        cells += [_excess(m["violations"][n]) for n in names]
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    lines.append("friction use above 1: the quasi-static model predicts slip; excess = largest (demand / limit) - 1")
    return "\n".join(lines)


def _finite(value: Any) -> Any:
    """``value`` with non-finite floats as None (JSON has no inf), dicts and lists recursively."""
    if isinstance(value, dict):
        return {str(k): _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    return value if isinstance(value, (int, str, bool)) or value is None else str(value)


def _excess(x: float) -> str:
    return "0" if x <= 1e-9 else f"{x:.3g}"

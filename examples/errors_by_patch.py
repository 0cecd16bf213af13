"""Split a sweep's errors by where its patches are: which kind of slippery patch costs the tail.

Run: ``python examples/errors_by_patch.py STORE FAMILY`` on a sweep's output directory
(``planmpc sweep FAMILY --out STORE ...``; a bundled family's name or a family file). Each
generated scenario records where its patches were placed (``params["patches"][i]["where"]``:
``before_curve``, ``curve_entry``, ``inside_curve``, ...); the scenarios are grouped by that set of
labels and each controller's median max error and excess over its bound (p50 / p90, m) is printed
per group, with combined's median detection delay (s from the wheels reaching the first patch to
the detector saying so). Without arguments: one scenario of each kind of ``ice-on-curves``,
simulated here with ``combined`` and ``perfect-detection`` (about 20 s; no bounds).
"""

from __future__ import annotations

import json
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

import planmpc
from planmpc.scenarios.family import load_family


def kind(params: dict[str, Any]) -> str:
    """The scenario's patch labels, joined (``"none"`` without a patch)."""
    return "+".join(sorted({p["where"] for p in params.get("patches", [])})) or "none"


def summarise(store: Path, family_name: str) -> None:
    family = load_family(family_name)
    rows = [json.loads(line) for line in (store / "results.jsonl").read_text().splitlines() if line.strip()]
    groups: dict[str, dict[str, list[dict[str, Any]]]] = defaultdict(lambda: defaultdict(list))
    for row in rows:
        if row.get("family") != family.name or row.get("result") is None:
            continue
        label = kind(family.scenario(int(row["index"])).params)
        groups[label][row["controller"]].append(row)
    print(f"{store}: {family.name}, max error p50 (m); excess over the bound p50 / p90 (m)")
    for label, by_controller in sorted(groups.items(), key=lambda kv: -max(len(v) for v in kv[1].values())):
        parts = []
        for controller, runs in sorted(by_controller.items()):
            err = np.array([r["result"]["error"]["max"] for r in runs])
            excess = np.array([r["excess"] for r in runs if r.get("excess") is not None])
            ex = f"{np.percentile(excess, 50):.3f} / {np.percentile(excess, 90):.3f}" if len(excess) else "-"
            parts.append(f"{controller} {np.median(err):.3f}; {ex}")
        delays = [
            p["t_detect"] - p["t_enter"]
            for r in by_controller.get("combined", [])
            for p in r["result"].get("mu_patches", [])[:1]
            if p.get("detected")
        ]
        delay = f"; combined's detection delay median {np.median(delays):.2f} s ({len(delays)} detected)" if delays else ""
        runs_in = max(len(v) for v in by_controller.values())
        print(f"  {label} ({runs_in} scenarios): " + " | ".join(parts) + delay)


def demonstrate() -> None:
    family = load_family("ice-on-curves")
    seen: dict[str, int] = {}
    for index in range(1000, 1100):
        label = kind(family.scenario(index).params)
        seen.setdefault(label, index)
        if len(seen) == 3:
            break
    print("ice-on-curves, one scenario of each kind: max error (m) combined / perfect-detection")
    for label, index in sorted(seen.items()):
        problem = family.scenario(index).problem
        errors = [planmpc.simulate(problem, controller=controller).error_max for controller in ("combined", "perfect-detection")]
        print(f"  {label} (ice-on-curves-{index}): {errors[0]:.3f} / {errors[1]:.3f}")


if __name__ == "__main__":
    if len(sys.argv) == 3:
        summarise(Path(sys.argv[1]), sys.argv[2])
    else:
        demonstrate()

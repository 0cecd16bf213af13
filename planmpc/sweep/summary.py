"""The summary of a sweep: per family and controller, the distribution of outcomes; per pair, who wins.

Everything here is computed from the results lines alone (so a summary can be
rebuilt from ``results.jsonl`` at any time) and is JSON-ready. Percentiles are
numpy's linear interpolation over runs. For the NMPC timings the runs' own
medians and 95th percentiles are summarised (their median and their 95th
percentile over runs), since the lines keep each run's statistics, not every
solve.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from ..report.words import share_worse

#: Percentiles reported for every distribution.
PERCENTILES = (("p50", 50.0), ("p90", 90.0), ("p99", 99.0))
#: A controller "wins" a scenario when its max error is lower by more than this (m).
WIN_MARGIN = 0.01
#: A run below its own bound by more than this (m) beats it (a bug in the bound, reported).
BOUND_TOLERANCE = 0.001
#: At most this many runs (or cases) are listed by name per controller (or pair); the counts cover all.
LISTED = 50
#: At most this many of them in ``summary.md``.
MD_LISTED = 12


def distribution(values: Sequence[float]) -> dict[str, float | None]:
    """``p50``, ``p90``, ``p99`` and ``max`` of ``values`` (None for each when there are none)."""
    arr = np.asarray([v for v in values if v is not None], dtype=float)
    if arr.size == 0:
        empty: dict[str, float | None] = {name: None for name, _ in PERCENTILES}
        return empty | {"max": None}
    out: dict[str, float | None] = {name: float(np.percentile(arr, q)) for name, q in PERCENTILES}
    out["max"] = float(np.max(arr))
    return out


def _ok(record: dict[str, Any]) -> bool:
    return record.get("result") is not None


def _named(problem: str, seed: int) -> str:
    """``<scenario>`` for seed 0, ``<scenario> s<seed>`` otherwise."""
    return problem if seed == 0 else f"{problem} s{seed}"


def _case_name(record: dict[str, Any]) -> str:
    return _named(record["problem"], int(record["seed"]))


def _won(cases: Sequence[tuple[tuple[str, int], float, float]]) -> list[dict[str, Any]]:
    """Of ``(case, winner's max error, other's)``, the cases won by more than :data:`WIN_MARGIN`, the largest
    margin first (up to :data:`LISTED`): ``run`` and ``by`` (m)."""
    won = sorted(((case, lose - win) for case, win, lose in cases if win < lose - WIN_MARGIN), key=lambda c: (-c[1], c[0]))
    return [{"run": _named(*case), "by": by} for case, by in won[:LISTED]]


def incomplete_runs(records: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """The runs that did not complete (or raised), by scenario: what each ended as, and how far from the goal.

    Each: ``run`` (scenario, and seed when not 0), ``status`` (the simulation's, or ``raised``), ``message``,
    ``time`` and ``plan_time`` (s; null when the run raised or has no plan time), ``error_final`` and
    ``error_max`` (m; null when it raised).
    """
    out = []
    for r in sorted(records, key=lambda r: (r["problem"], int(r["seed"]))):
        res = r.get("result")
        if res is not None and res["completed"]:
            continue
        out.append({
            "run": _case_name(r),
            "status": res["status"] if res is not None else "raised",
            "message": res["message"] if res is not None else r.get("error"),
            "time": res["time"] if res is not None else None,
            "plan_time": res.get("plan_time") if res is not None else None,
            "error_final": res["error"]["final"] if res is not None else None,
            "error_max": res["error"]["max"] if res is not None else None,
        })
    return out


def controller_summary(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The distribution of one controller's runs (of one family); ``incomplete`` names up to :data:`LISTED` of
    the runs that did not complete (:func:`incomplete_runs`)."""
    done = [r for r in records if _ok(r)]
    res = [r["result"] for r in done]
    mpc = [x["mpc"] for x in res if x["mpc"]["solves"] > 0]
    return {
        "runs": len(records),
        "errors": len(records) - len(done),
        "completed_rate": (sum(1 for x in res if x["completed"]) / len(records)) if records else None,
        "incomplete": incomplete_runs(records)[:LISTED],
        "max_error": distribution([x["error"]["max"] for x in res]),
        "excess": distribution([r["excess"] for r in done if r.get("excess") is not None]),
        "rms_error": distribution([x["error"]["rms"] for x in res]),
        "final_error": distribution([x["error"]["final"] for x in res]),
        "wheel_error_rms": distribution([x.get("wheel_error_rms") for x in res]),
        "run_time": distribution([x["time"] for x in res if x["completed"]]),
        "time_over_plan": distribution([x["time"] / x["plan_time"] - 1.0 for x in res if x["completed"] and x.get("plan_time")]),
        "mpc": {
            "runs": len(mpc),
            "median_ms": float(np.median([m["median_ms"] for m in mpc])) if mpc else None,
            "p95_ms": float(np.percentile([m["p95_ms"] for m in mpc], 95)) if mpc else None,
            "max_ms": float(max(m["max_ms"] for m in mpc)) if mpc else None,
            "failures": int(sum(m["failures"] for m in mpc)),
            "fallbacks": int(sum(m["fallbacks"] for m in mpc)),
            "runs_with_failures": int(sum(1 for m in mpc if m["failures"] > 0)),
        },
    }


def pair_wins(records: Sequence[dict[str, Any]], controllers: Sequence[str]) -> list[dict[str, Any]]:
    """For each pair (a, b): the share of (scenario, seed) cases where each has the lower max error by > 1 cm,
    ``a_better_cases`` and ``b_better_cases`` (up to :data:`LISTED` of those cases, the largest margin first:
    ``run`` and ``by``, the other's max error minus the winner's, m), and ``a_extra_time``: the distribution
    (and mean) of a's run time minus b's (s) where both completed."""
    by_case: dict[tuple[str, int], dict[str, float]] = defaultdict(dict)
    wheel: dict[tuple[str, int], dict[str, float]] = defaultdict(dict)
    finished: dict[tuple[str, int], dict[str, float]] = defaultdict(dict)
    for r in records:
        if _ok(r):
            case = (r["problem"], int(r["seed"]))
            by_case[case][r["controller"]] = r["result"]["error"]["max"]
            if r["result"]["completed"]:
                finished[case][r["controller"]] = r["result"]["time"]
            if r["result"].get("wheel_error_rms") is not None:
                wheel[case][r["controller"]] = r["result"]["wheel_error_rms"]
    out = []
    for i, a in enumerate(controllers):
        for b in controllers[i + 1 :]:
            both = sorted((case, c[a], c[b]) for case, c in by_case.items() if a in c and b in c)
            pairs = [(ea, eb) for _, ea, eb in both]
            n = len(pairs)
            a_wins = sum(1 for ea, eb in pairs if ea < eb - WIN_MARGIN)
            b_wins = sum(1 for ea, eb in pairs if eb < ea - WIN_MARGIN)
            wheels = [(c[a], c[b]) for c in wheel.values() if a in c and b in c]
            extra = [c[a] - c[b] for c in finished.values() if a in c and b in c]
            out.append({
                "a": a,
                "b": b,
                "cases": n,
                "a_wins": a_wins / n if n else None,
                "b_wins": b_wins / n if n else None,
                "ties": (n - a_wins - b_wins) / n if n else None,
                "a_better_cases": _won([(case, ea, eb) for case, ea, eb in both]),
                "b_better_cases": _won([(case, eb, ea) for case, ea, eb in both]),
                "a_tracks_wheels_better": sum(1 for wa, wb in wheels if wa < wb) / len(wheels) if wheels else None,
                "a_extra_time": distribution(extra) | {"mean": float(np.mean(extra)) if extra else None},
            })
    return out


def bound_summary(records: Iterable[dict[str, Any]]) -> dict[str, Any]:
    """The runs' bounds: how many have one, their distribution, failures, and runs that beat their bound.

    A run that beats its own bound (max error below the bound by more than
    :data:`BOUND_TOLERANCE`) would be a bug in the bound: they are counted, not hidden.
    """
    rows = [r for r in records if r.get("result") is not None]
    with_bound = [r for r in rows if r.get("bound") is not None]
    beaten = [r for r in with_bound if r["result"]["error"]["max"] < r["bound"] - BOUND_TOLERANCE]
    return {
        "runs": len(rows),
        "with_bound": len(with_bound),
        "failed": sum(1 for r in rows if r.get("bound_status") == "failed"),
        "offset_only": sum(1 for r in rows if r.get("bound_status") == "offset"),
        "beaten": len(beaten),
        "beaten_runs": [f"{r['problem']} {r['controller']} s{r['seed']}" for r in beaten[:20]],
        "bound": distribution([r["bound"] for r in with_bound]),
        "pointmass": distribution([r["bound_pointmass"] for r in with_bound if r.get("bound_pointmass") is not None]),
    }


def summarise(records: Sequence[dict[str, Any]], controllers: Sequence[str], families: Sequence[str]) -> dict[str, Any]:
    """The ``summary.json`` object: per family, per controller and per pair of controllers.

    Parameters
    ----------
    records
        The results lines of the requested runs.
    controllers, families
        Their order in the summary.
    """
    by_family: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for r in records:
        by_family[r["family"]].append(r)
    out: dict[str, Any] = {"controllers": list(controllers), "families": {}}
    for fam in families:
        rec = by_family.get(fam, [])
        out["families"][fam] = {
            "scenarios": len({r["problem"] for r in rec}),
            "bounds": bound_summary(rec),
            "controllers": {c: controller_summary([r for r in rec if r["controller"] == c]) for c in controllers},
            "pairs": pair_wins(rec, controllers),
        }
    return out


def _oriented(pairs: Sequence[dict[str, Any]], name: str) -> list[dict[str, Any]]:
    """The pairs that hold controller ``name``, with it as ``a``, ``a_loses`` the share where the other wins and
    ``a_worse_cases`` those cases."""
    out = []
    for p in pairs:
        if not p["cases"] or name not in (p["a"], p["b"]):
            continue
        if p["a"] == name:
            out.append({**p, "a_loses": p["b_wins"], "a_worse_cases": p["b_better_cases"]})
        else:
            out.append({
                **p, "a": name, "b": p["a"], "a_wins": p["b_wins"], "a_loses": p["a_wins"],
                "a_worse_cases": p["a_better_cases"], "a_extra_time": None,
            })
    return out


def _fmt(x: float | None, spec: str = ".3f") -> str:
    return "" if x is None else format(x, spec)


def summary_markdown(summary: dict[str, Any], command: str | None = None) -> str:
    """``summary.md``: one table of outcomes and one of wins per family."""
    lines = ["# Sweep summary", ""]
    if command:
        lines += [f"Reproduce: `{command}`", ""]
    for fam, s in summary["families"].items():
        b = s["bounds"]
        lines += [
            f"## {fam}",
            "",
            f"{s['scenarios']} scenarios; {b['with_bound']} of {b['runs']} runs with a clairvoyant bound from their own "
            f"state at the patch (median {_fmt(b['bound']['p50'])} m, max {_fmt(b['bound']['max'])} m)"
            f"{'; ' + str(b['failed']) + ' bounds failed' if b['failed'] else ''}"
            f"{'; ' + str(b['offset_only']) + ' only the offset at the patch (no program solved)' if b.get('offset_only') else ''}; "
            f"{b['beaten']} runs beat their bound by more than {1000 * BOUND_TOLERANCE:g} mm.",
            "",
            "| controller | runs | completed | max error p50 / p90 / p99 / max (m) | excess over bound p50 / p90 / max (m) "
            "| RMS p50 / p90 (m) | final p50 / p90 (m) | time p50 / p90 (s) | time over plan p50 / p90 | MPC median / p95 ms "
            "| failures | fallbacks |",
            "|---|---:|---:|---|---|---|---|---|---|---|---:|---:|",
        ]
        for c, cs in s["controllers"].items():
            if not cs["runs"]:
                continue
            me, ex, rms, fin, mpc = cs["max_error"], cs["excess"], cs["rms_error"], cs["final_error"], cs["mpc"]
            rt, over = cs["run_time"], cs["time_over_plan"]
            rate = cs["completed_rate"]
            lines.append(
                f"| {c} | {cs['runs']} | {_fmt(rate, '.1%') if rate is not None else ''} | "
                f"{_fmt(me['p50'])} / {_fmt(me['p90'])} / {_fmt(me['p99'])} / {_fmt(me['max'])} | "
                f"{_fmt(ex['p50'])} / {_fmt(ex['p90'])} / {_fmt(ex['max'])} | {_fmt(rms['p50'])} / {_fmt(rms['p90'])} | "
                f"{_fmt(fin['p50'])} / {_fmt(fin['p90'])} | {_fmt(rt['p50'], '.2f')} / {_fmt(rt['p90'], '.2f')} | "
                f"{_fmt(over['p50'], '+.0%')} / {_fmt(over['p90'], '+.0%')} | "
                f"{_fmt(mpc['median_ms'], '.2f')}{' / ' + _fmt(mpc['p95_ms'], '.2f') if mpc['runs'] else ''} | "
                f"{mpc['failures'] if mpc['runs'] else ''} | {mpc['fallbacks'] if mpc['runs'] else ''} |"
            )
        if s["pairs"]:
            lines += [
                "",
                "| a | b | cases | a better by > 1 cm | b better by > 1 cm | within 1 cm | a's extra time mean / p50 / p90 (s) |",
                "|---|---|---:|---:|---:|---:|---|",
            ]
            for p in s["pairs"]:
                if p["cases"]:
                    xt = p.get("a_extra_time") or {}
                    lines.append(
                        f"| {p['a']} | {p['b']} | {p['cases']} | {_fmt(p['a_wins'], '.1%')} | {_fmt(p['b_wins'], '.1%')} | "
                        f"{_fmt(p['ties'], '.1%')} | {_fmt(xt.get('mean'), '+.2f')} / {_fmt(xt.get('p50'), '+.2f')} / "
                        f"{_fmt(xt.get('p90'), '+.2f')} |"
                    )
            for p in s["pairs"]:
                if {p["a"], p["b"]} == {"low", "fixed"} and p.get("a_tracks_wheels_better") is not None:
                    adaptive = p["a_tracks_wheels_better"] if p["a"] == "low" else 1.0 - p["a_tracks_wheels_better"]
                    lines += ["", f"The adaptive low level (low) tracks its wheel speeds better (lower RMS) than the fixed PID "
                              f"(fixed) on {adaptive:.1%} of the {p['cases']} cases."]
            for p in _oriented(s["pairs"], "combined"):
                words = share_worse(p["a"], p["b"], p["a_loses"], p["a_wins"], p["cases"], 100 * WIN_MARGIN)
                worse = p["a_worse_cases"]
                if worse:
                    shown = ", ".join(f"{c['run']} (+{c['by']:.3f} m)" for c in worse[:MD_LISTED])
                    more = round(p["a_loses"] * p["cases"]) - min(len(worse), MD_LISTED)
                    words += f" Worst first: {shown}{f', and {more} more' if more > 0 else ''}."
                lines += ["", words]
        lines += _incomplete_table(s["controllers"])
        lines.append("")
    return "\n".join(lines)


def _incomplete_table(controllers: dict[str, Any]) -> list[str]:
    """``summary.md``'s table of the runs that did not complete (up to :data:`MD_LISTED` per controller)."""
    rows = []
    for c, cs in controllers.items():
        listed = cs["incomplete"]
        for run in listed[:MD_LISTED]:
            time = f"{_fmt(run['time'], '.2f')} / {_fmt(run['plan_time'], '.2f')}" if run["time"] is not None else ""
            rows.append(
                f"| {c} | {run['run']} | {run['status']} | {time} | {_fmt(run['error_final'])} | {_fmt(run['error_max'])} | "
                f"{(run['message'] or '').replace('|', '/')} |"
            )
        left = cs["runs"] - round((cs["completed_rate"] or 0.0) * cs["runs"]) - min(len(listed), MD_LISTED)
        if left > 0:
            rows.append(f"| {c} | and {left} more | | | | | |")
    if not rows:
        return []
    return [
        "",
        "Runs that did not complete (reproduce one: `planmpc sweep FAMILY --scenarios I:I+1 --emit DIR`, then "
        "`planmpc simulate DIR/<run>.toml --controller C`):",
        "",
        "| controller | run | status | time / plan (s) | final distance (m) | max error (m) | message |",
        "|---|---|---|---|---:|---:|---|",
        *rows,
    ]

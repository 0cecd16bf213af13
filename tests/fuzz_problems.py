"""Fuzz the command line with mutated problem files: the exit-status contract on every input.

Each case takes a bundled problem, applies one to three seeded mutations (a
value's type, sign or magnitude, 1e-300 and 1e300, nan and inf; a missing,
extra or misspelt key; deep nesting; huge arrays; a body that is a special,
huge or missing file; garbled TOML text) and runs ``check``, ``plan`` with
every profile and ``compare`` on it in-process through :func:`planmpc.cli.main`
with a timeout guard. It counts exit statuses and message lines and checks the
contract (docs/cli.md): never exit 1, one line on stderr for exit 2 and 3,
every exit-2 message names the file, no run beyond the timeout.

Run it from the repository root::

    python tests/fuzz_problems.py --cases 1000 --seed 0 [--out DIR] [--json]

It prints a table of counts (``--json``: one JSON object) and exits 1 when
the contract broke; ``--out DIR`` keeps the files of the cases that broke it.
A small seeded slice runs in the test suite (tests/test_fuzz.py).
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import io
import json
import math
import os
import random
import resource
import signal
import sys
import tempfile
import time
import tomllib
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from planmpc.cli import main  # noqa: E402
from planmpc.loader import PROBLEMS_DIR, bundled_problems  # noqa: E402

#: The commands each case runs, as argv after the problem file.
COMMANDS: tuple[tuple[str, ...], ...] = (
    ("check",),
    ("plan", "--profile", "heuristic"),
    ("plan", "--profile", "ruckig"),
    ("plan", "--profile", "optimal"),
    ("compare",),
)

#: Seconds one run may take before it counts as a runaway.
DEFAULT_TIMEOUT = 30.0


class Runaway(BaseException):
    """Raised by the timeout guard (a BaseException, so the CLI's handlers do not swallow it)."""


@dataclass(frozen=True)
class Nested:
    """A value written as ``depth`` nested arrays around 1."""

    depth: int


@dataclass
class Outcome:
    """One run: the command, its exit status, stderr lines, and what broke the contract."""

    command: str
    code: int | str
    lines: int
    stderr: str
    seconds: float
    broken: list[str] = field(default_factory=list)


# -- TOML writing --------------------------------------------------------------
def _key(k: str) -> str:
    return k if k and all(c.isalnum() or c in "_-" for c in k) else json.dumps(k)


def toml_value(v: Any) -> str:
    """One TOML value, inline (tables as inline tables)."""
    if isinstance(v, Nested):
        return "[" * v.depth + "1" + "]" * v.depth
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def toml_text(doc: dict[str, Any]) -> str:
    """A document whose top-level keys are each one line (tables inline)."""
    return "".join(f"{_key(k)} = {toml_value(v)}\n" for k, v in doc.items())


# -- mutations -----------------------------------------------------------------
def _leaves(doc: Any, path: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Paths to every value of the tree (tables and arrays included, the root excluded)."""
    out: list[tuple[Any, ...]] = []
    items = doc.items() if isinstance(doc, dict) else enumerate(doc) if isinstance(doc, list) else ()
    for k, v in items:
        out.append((*path, k))
        out.extend(_leaves(v, (*path, k)))
    return out


def _get(doc: Any, path: tuple[Any, ...]) -> Any:
    for k in path:
        doc = doc[k]
    return doc


def _set(doc: Any, path: tuple[Any, ...], value: Any) -> None:
    _get(doc, path[:-1])[path[-1]] = value


MAGNITUDES = (1e-300, -1e-300, 1e300, -1e300, 1e-12, 1e12, 0.0, -0.0, 0, -1, 1, 2**62, float("nan"), float("inf"), float("-inf"))


def _replacement(rng: random.Random, old: Any) -> Any:
    numeric = isinstance(old, (int, float)) and not isinstance(old, bool)
    if numeric and rng.random() < 0.5:  # plausible values, so that the planners run on them too
        return old * 10.0 ** rng.uniform(-3, 3) if rng.random() < 0.7 else -old
    choice = rng.randrange(10)
    if choice == 0:
        return rng.choice(["", "x", "line", "arc", "moving", "at_rest", "paper", "1.0", "\u00e9\u00e8"])
    if choice == 1:
        return rng.choice([True, False])
    if choice == 2:
        return rng.choice([[], [1.0], [1.0, 2.0], [1.0, 2.0, 3.0], [[0.0, 0.0]], ["a"]])
    if choice == 3:
        return rng.choice([{}, {"x": 1}, {"type": "line"}])
    if choice in (4, 5, 6):
        return rng.choice(MAGNITUDES)
    if isinstance(old, (int, float)) and not isinstance(old, bool):
        if choice == 7:
            return -old
        return old * 10.0 ** rng.randint(-300, 300) if choice == 8 else old * rng.uniform(-3, 3)
    return rng.choice(MAGNITUDES)


def _misspell(rng: random.Random, key: str) -> str:
    if len(key) < 2:
        return key + "x"
    i = rng.randrange(len(key))
    how = rng.randrange(3)
    if how == 0:
        return key[:i] + key[i + 1 :]
    if how == 1 and i < len(key) - 1:
        return key[:i] + key[i + 1] + key[i] + key[i + 2 :]
    return key[:i] + rng.choice("abcdefghijklmnopqrstuvwxyz_") + key[i:]


def _tables(doc: Any) -> list[tuple[Any, ...]]:
    return [()] + [p for p in _leaves(doc) if isinstance(_get(doc, p), dict)]


def mutate(rng: random.Random, doc: dict[str, Any], workdir: Path) -> tuple[dict[str, Any], str]:
    """One mutation of ``doc`` (in place); returns the document and what was done."""
    kind = rng.choices(
        ["tweak", "value", "delete", "extra", "misspell", "nest", "huge", "body", "sections", "patches", "loads"],
        weights=[40, 20, 6, 4, 6, 3, 5, 3, 8, 5, 4],
    )[0]
    leaves = _leaves(doc)
    if kind == "tweak":  # a plausible number: the planners and the checker run on it
        numbers = [p for p in leaves if isinstance(_get(doc, p), (int, float)) and not isinstance(_get(doc, p), bool)]
        if numbers:
            path = rng.choice(numbers)
            old = _get(doc, path)
            new = old * 10.0 ** rng.uniform(-1.5, 1.5) if old else rng.uniform(0, 3)
            if isinstance(old, int) and rng.random() < 0.5:
                new = int(new)
            _set(doc, path, new)
            return doc, f"tweak {path} = {new!r}"
        kind = "value"
    if kind == "value" and leaves:
        path = rng.choice(leaves)
        new = _replacement(rng, _get(doc, path))
        _set(doc, path, new)
        return doc, f"value {path} = {new!r}"
    if kind == "delete" and leaves:
        path = rng.choice(leaves)
        parent = _get(doc, path[:-1])
        del parent[path[-1]]
        return doc, f"delete {path}"
    if kind == "extra":
        path = rng.choice(_tables(doc))
        name = rng.choice(["extra", "v_maxx", "lenght", "radious", "muu", "speed", "notes", "sections2"])
        _get(doc, path)[name] = rng.choice(MAGNITUDES[:6] + ("s",))
        return doc, f"extra {path}.{name}"
    if kind == "misspell":
        tables = [p for p in _tables(doc) if _get(doc, p)]
        path = rng.choice(tables)
        table = _get(doc, path)
        key = rng.choice(list(table))
        table[_misspell(rng, key)] = table.pop(key)
        return doc, f"misspell {path}.{key}"
    if kind == "nest" and leaves:
        path = rng.choice(leaves)
        depth = rng.choice([10, 100, 500, 1000, 3000])
        _set(doc, path, Nested(depth))
        return doc, f"nest {path} depth {depth}"
    if kind == "huge":
        lists = [p for p in leaves if isinstance(_get(doc, p), list) and _get(doc, p)]
        count = rng.choice([1000, 3000, 20_000, 200_000])
        if lists:
            path = rng.choice(lists)
            items = _get(doc, path)
            _set(doc, path, [copy.deepcopy(items[i % len(items)]) for i in range(count)])
            return doc, f"huge {path} x{count}"
        doc["description"] = "x" * count
        return doc, f"huge description {count}"
    if kind == "body":
        target = rng.choice(["/dev/zero", "/dev/null", "/", "missing.toml", str(workdir / "huge.toml"), str(workdir / "body.toml")])
        doc.setdefault("robot", {})
        if isinstance(doc["robot"], dict):
            for k in ("mass", "yaw_inertia", "lr", "lf", "cg_height"):
                doc["robot"].pop(k, None)
            doc["robot"]["body"] = target
        return doc, f"robot.body = {target}"
    if kind == "sections":
        path_t = doc.get("path")
        if isinstance(path_t, dict) and isinstance(path_t.get("sections"), list):
            sec = {"type": "arc", "radius": rng.choice([1e-300, 1e-12, 1e-6, 1e-3, 1e300, 1e6]), "turn_deg": rng.choice([1e-300, 1e-12, 45.0, 359.9999])}
            if rng.random() < 0.5:
                sec = {"type": "line", "length": rng.choice([1e-300, 1e-12, 1e-6, 1e-3, 1e300, 1e6])}
            path_t["sections"].insert(rng.randrange(len(path_t["sections"]) + 1), sec)
            return doc, f"section {sec}"
        if isinstance(path_t, dict):
            path_t[rng.choice(["v_start", "v_end"])] = rng.choice([1e300, 1e-300, 50.0, 2.0])
            return doc, "end speed"
    if kind == "patches":
        surface = doc.setdefault("surface", {})
        if isinstance(surface, dict):
            n = rng.choice([1, 5, 2000])
            surface["patches"] = [
                {"s": [rng.uniform(0, 5), rng.uniform(5, 10)], "mu": rng.choice([1e-300, 0.01, 0.1, 0.5, 1e300])} for _ in range(n)
            ]
            return doc, f"patches x{n}"
    if kind == "loads":
        loads = doc.setdefault("loads", [])
        if isinstance(loads, list):
            load = {
                "mass": rng.choice([1.0, 40.0, 400.0, 4000.0]),
                "position": [rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6), rng.uniform(0, 1)],
                "at_s": rng.choice([0.0, 1e-9, 1.0, 3.0]),
            }
            loads.append(load)
            doc.setdefault("sim", {})
            if isinstance(doc["sim"], dict) and rng.random() < 0.5:
                doc["sim"]["load_pickup"] = "at_rest"
            return doc, f"load {load}"
    return doc, "none"


def make_case(rng: random.Random, sources: dict[str, dict[str, Any]], workdir: Path, index: int) -> tuple[Path, list[str]]:
    """Write one mutated problem file; returns it and the mutations applied."""
    name = rng.choice(sorted(sources))
    doc = copy.deepcopy(sources[name])
    done = [f"from {name}"]
    for _ in range(rng.choice([1, 1, 2, 3])):
        doc, what = mutate(rng, doc, workdir)
        done.append(what)
    try:
        text = toml_text(doc)
    except RecursionError:
        text = "x = 1\n"
    if rng.random() < 0.05:  # garbled text: truncated, or a byte changed
        cut = rng.randrange(max(1, len(text)))
        text = text[:cut] if rng.random() < 0.5 else text[:cut] + rng.choice("[]{}=\"'#\x00\n") + text[cut + 1 :]
        done.append(f"garbled at {cut}")
    file = workdir / f"case{index:05d}.toml"
    file.write_text(text, encoding="utf-8")
    return file, done


# -- running -------------------------------------------------------------------
def run_one(argv: list[str], timeout: float) -> tuple[int | str, str, float]:
    """``main(argv)`` with stdout and stderr captured and a timeout; (code, stderr, seconds)."""

    def alarm(signum: int, frame: Any) -> None:
        raise Runaway()

    old = signal.signal(signal.SIGALRM, alarm)
    out, err = io.StringIO(), io.StringIO()
    t0 = time.perf_counter()
    try:
        signal.setitimer(signal.ITIMER_REAL, timeout)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code: int | str = main(argv)
    except Runaway:
        code = "timeout"
    except SystemExit as exc:  # argparse
        code = exc.code if isinstance(exc.code, int) else 1
    except MemoryError:
        code = "memory"
    except BaseException as exc:  # noqa: BLE001 - anything that escaped main is a contract break
        code = f"escaped {type(exc).__name__}"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    return code, err.getvalue(), time.perf_counter() - t0


def judge(command: str, file: Path, code: int | str, stderr: str) -> list[str]:
    """What broke the contract in one run (empty: nothing)."""
    broken = []
    lines = stderr.splitlines()
    if code not in (0, 2, 3):
        broken.append(f"exit {code}")
    if code in (2, 3) and len(lines) != 1:
        broken.append(f"{len(lines)} stderr lines")
    if code == 2 and lines and file.name not in lines[-1]:
        broken.append("message does not name the file")
    if code == 2 and lines and not lines[-1].startswith("planmpc: error: "):
        broken.append("not a 'planmpc: error:' line")
    if code == 3 and lines and not lines[-1].startswith("planmpc: infeasible: "):
        broken.append("not a 'planmpc: infeasible:' line")
    if code == 0 and any(not ln.startswith("planmpc: warning:") for ln in lines):
        broken.append("stderr on success")
    return broken


def fuzz(cases: int, seed: int, timeout: float = DEFAULT_TIMEOUT, keep: Path | None = None, progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run ``cases`` mutated problems through :data:`COMMANDS`; a summary dict of counts and broken runs."""
    rng = random.Random(seed)
    sources = {name: tomllib.loads(path.read_text()) for name, path in bundled_problems().items()}
    codes: dict[str, Counter[str]] = {" ".join(c): Counter() for c in COMMANDS}
    lines: Counter[int] = Counter()
    broken: list[dict[str, Any]] = []
    slowest = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        workdir = Path(tmp)
        (workdir / "body.toml").write_text((PROBLEMS_DIR / "bodies" / "paper-cart.toml").read_text())
        with (workdir / "huge.toml").open("wb") as fh:  # sparse: 64 MiB of zeros on no disk
            fh.truncate(64 * 2**20)
        t_start = time.perf_counter()
        for index in range(cases):
            file, mutations = make_case(rng, sources, workdir, index)
            for command in COMMANDS:
                argv = [command[0], str(file), *command[1:]]
                code, stderr, seconds = run_one(argv, timeout)
                slowest = max(slowest, seconds)
                key = " ".join(command)
                codes[key][str(code)] += 1
                lines[len(stderr.splitlines())] += 1
                problems = judge(key, file, code, stderr)
                if problems:
                    broken.append({"case": index, "command": key, "code": code, "broken": problems, "mutations": mutations, "stderr": stderr[-2000:]})
                    if keep is not None:
                        keep.mkdir(parents=True, exist_ok=True)
                        (keep / file.name).write_text(file.read_text())
            file.unlink()
            if progress and (index + 1) % 50 == 0:
                progress(f"{index + 1} of {cases} cases, {len(broken)} broken runs, {time.perf_counter() - t_start:.0f} s")
    return {
        "cases": cases,
        "seed": seed,
        "runs": cases * len(COMMANDS),
        "exit_codes": {k: dict(sorted(v.items())) for k, v in codes.items()},
        "stderr_lines": dict(sorted(lines.items())),
        "broken_runs": len(broken),
        "broken": broken,
        "slowest_run_s": slowest,
    }


def format_summary(summary: dict[str, Any]) -> str:
    """A plain-text table of the counts."""
    all_codes = sorted({c for v in summary["exit_codes"].values() for c in v})
    out = [f"{summary['cases']} cases (seed {summary['seed']}), {summary['runs']} runs", ""]
    out.append(f"{'command':<24}" + "".join(f"{'exit ' + c:>12}" for c in all_codes))
    for cmd, counts in summary["exit_codes"].items():
        out.append(f"{cmd:<24}" + "".join(f"{counts.get(c, 0):>12}" for c in all_codes))
    out.append("")
    out.append("stderr lines per run: " + ", ".join(f"{k}: {v}" for k, v in summary["stderr_lines"].items()))
    out.append(f"slowest run: {summary['slowest_run_s']:.2f} s")
    out.append(f"runs that broke the contract: {summary['broken_runs']}")
    for b in summary["broken"][:40]:
        out.append(f"  case {b['case']} {b['command']}: {', '.join(b['broken'])}; {'; '.join(b['mutations'])}")
        out.append(f"    {b['stderr'].strip().splitlines()[-1] if b['stderr'].strip() else ''}"[:300])
    return "\n".join(out)


def _cli() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT, help="seconds per run (default 30)")
    ap.add_argument("--out", type=Path, help="keep the files of the cases that broke the contract here")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    # A runaway allocation must fail in this process, not take the machine down.
    resource.setrlimit(resource.RLIMIT_AS, (8 * 2**30, resource.getrlimit(resource.RLIMIT_AS)[1]))
    os.environ.setdefault("MPLBACKEND", "Agg")
    summary = fuzz(args.cases, args.seed, args.timeout, args.out, progress=lambda m: print(f"[fuzz] {m}", file=sys.stderr, flush=True))
    print(json.dumps(summary, indent=2) if args.json else format_summary(summary))
    return 1 if summary["broken_runs"] else 0


if __name__ == "__main__":
    raise SystemExit(_cli())

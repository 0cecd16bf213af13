"""docs/cli.md is the contract: the JSON keys and CSV columns it documents are exactly the ones the commands write.

Data-driven: :data:`CASES` maps each documented section (the heading
"### `COMMAND --json`" or "### `COMMAND --csv`" of docs/cli.md) to the
command lines that exercise it. For every section, each run writes only
documented names, and the runs together write every documented name. To add
a command: document its section in docs/cli.md and add its command lines
here (and, if its objects are keyed by names, the placeholder to
:data:`PLACEHOLDERS`; if it embeds another command's object, an entry in
:data:`EMBEDS`).
"""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import pytest

from planmpc.cli import main
from planmpc.loader import PROBLEMS_DIR

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "cli.md"
BODY = str(PROBLEMS_DIR / "bodies" / "paper-cart.toml")
ROBOT_WITH_BODY = """
[robot]
body = "{body}"
[path]
[[path.sections]]
type = "line"
length = 3.0
"""

#: Documented section -> command lines (argv without --json / --csv FILE) that write it.
CASES: dict[str, list[list[str]]] = {
    "problems --json": [["problems"]],
    "check --json": [["check", "paper-course"], ["check", "payload"]],
    "body --json": [["body", BODY], ["body", "payload"], ["body", "{robot_with_body}"]],
    "plan --json": [
        ["plan", "paper-course"],
        ["plan", "paper-course", "--profile", "ruckig"],
        ["plan", "paper-course", "--profile", "optimal"],
        ["plan", "paper-fig4", "--profile", "optimal", "--solver", "exact", "--grid", "200"],
    ],
    "plan --csv": [["plan", "paper-fig4"]],
    "compare --json": [["compare", "paper-fig4"], ["compare", "hairpin", "--solver", "exact", "--grid", "200"]],
    "simulate --json": [["simulate", "paper-fig4", "--controller", "low"], ["simulate", "{fig4_patch}", "--controller", "combined"]],
    "simulate --csv": [["simulate", "paper-fig4", "--controller", name] for name in ("low", "fixed", "nmpc", "combined")],
    "experiment --json": [["experiment", "{fig4_patch}", "--out", "{tmp}/exp"]],
    "bench --json": [
        ["bench", "--quick", "--only", "planning"],
        # the comparison's names: a saved run judged against the committed baseline (a factor no ratio exceeds)
        ["bench", "--results", "{bench_json}", "--compare", str(ROOT / "benchmarks" / "baseline.json"), "--only", "planning",
         "--max-slowdown", "1e9"],
    ],
    "bound --json": [["bound", "{fig4_ice}"]],
    "sweep --json": [
        ["sweep", "paper-fig4", "--controllers", "low,nmpc", "--out", "{tmp}/sweep", "--no-figures"],
        # ice across the arc: the low level is lost (a run that did not complete), nmpc the better of the pair
        ["sweep", "{fig4_ice}", "--controllers", "nmpc,low", "--out", "{tmp}/sweep-ice", "--no-figures", "--workers", "1"],
    ],
    # Not a --json or --csv section: checked against the lines a sweep writes in tests/test_sweep_cli.py.
    "sweep results.jsonl": [],
}

#: Objects keyed by names: the key under which they sit -> the placeholder docs/cli.md writes for their keys.
PLACEHOLDERS = {
    "methods": "<method>",
    "violations": "<constraint>",
    "controllers": "<controller>",
    "families": "<family>",
    "capacity": "<mu>",
}
#: Sections whose top-level objects are keyed by names: the key -> its placeholder.
ROOT_PLACEHOLDERS = {"bound --json": {"robot": "<bound>", "pointmass": "<bound>"}}
#: (section, documented key) -> the section whose object is embedded there.
EMBEDS = {("experiment --json", "controllers.<controller>"): "simulate --json"}


def documented(section: str) -> list[str]:
    """The names in the first column of the table under the heading "### `section`" of docs/cli.md."""
    text = DOC.read_text(encoding="utf-8")
    m = re.search(rf"^### `{re.escape(section)}`\n(.*?)(?=^#|\Z)", text, flags=re.S | re.M)
    assert m, f"docs/cli.md has no section ### `{section}`"
    names = re.findall(r"^\| `([^`]+)` \|", m.group(1), flags=re.M)
    assert names, f"docs/cli.md: no table under ### `{section}`"
    return names


#: (section, documented key suffix) -> the keys of the object it names (a distribution: docs/cli.md says so once).
DISTRIBUTIONS = {
    "sweep --json": (
        ".max_error", ".excess", ".rms_error", ".final_error", ".wheel_error_rms", ".run_time", ".time_over_plan", ".a_extra_time", ".bounds.bound",
        ".bounds.pointmass",
    ),
}
DISTRIBUTION_KEYS = ("p50", "p90", "p99", "max")


def documented_expanded(section: str) -> set[str]:
    """:func:`documented`, with embedded objects replaced by the embedded section's names, distributions by theirs."""
    out = set()
    for name in documented(section):
        out.add(name)
        embedded = EMBEDS.get((section, name))
        if embedded:
            out |= {f"{name}.{k}" for k in documented(embedded)}
        if name.endswith(DISTRIBUTIONS.get(section, ())):
            out |= {f"{name}.{k}" for k in DISTRIBUTION_KEYS}
    return out


def key_paths(obj: object, prefix: str = "", parent: str = "") -> set[str]:
    """Every key path of a JSON object: ``a.b``, ``a[].b``; keys of name-keyed objects as their placeholder."""
    out: set[str] = set()
    if isinstance(obj, dict):
        for k, v in obj.items():
            key = PLACEHOLDERS.get(parent, k)
            path = f"{prefix}.{key}" if prefix else key
            out.add(path)
            out |= key_paths(v, path, k)
    elif isinstance(obj, list):
        for v in obj:
            out |= key_paths(v, prefix + "[]", parent)
    return out


def _argv(argv: list[str], tmp_path: Path) -> list[str]:
    robot = tmp_path / "robot-with-body.toml"
    robot.write_text(ROBOT_WITH_BODY.format(body=BODY))
    patched = tmp_path / "fig4-patch.toml"  # paper-fig4 with a wet patch on its arc: the experiment judges it
    patched.write_text((PROBLEMS_DIR / "paper-fig4.toml").read_text() + "\n[surface]\nmu = 0.8\n[[surface.patches]]\ns = [5.2, 6.0]\nmu = 0.3\n")
    ice = tmp_path / "fig4-ice.toml"  # ice across its arc: a bound that is not zero
    ice.write_text((PROBLEMS_DIR / "paper-fig4.toml").read_text() + "\n[surface]\nmu = 0.8\n[[surface.patches]]\ns = [4.0, 5.0]\nmu = 0.15\n")
    bench = tmp_path / "bench.json"  # a saved 'bench --json' with one entry of the baseline and one new
    entries = [("heuristic two passes, 100 sections", 0.1), ("a new entry", 1.0)]
    bench.write_text(json.dumps({"quick": True, "benchmarks": [
        {"name": n, "median_ms": 1.0, "p95_ms": 1.0, "runs": 3, "baseline": "b", "ratio": r, "note": ""} for n, r in entries]}))
    return [a.format(tmp=tmp_path, robot_with_body=robot, fig4_patch=patched, fig4_ice=ice, bench_json=bench) for a in argv]


def written(section: str, argv: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> set[str]:
    """The names one command line writes for ``section``."""
    kind = section.rsplit(" ", 1)[1]
    args = _argv(argv, tmp_path)
    if kind == "--json":
        code = main([*args, "--json", "-q"])
        out = capsys.readouterr()
        assert code == 0, out.err
        obj = json.loads(out.out)
        renames = ROOT_PLACEHOLDERS.get(section, {})
        return {".".join([renames.get(p.split(".")[0], p.split(".")[0]), *p.split(".")[1:]]) for p in key_paths(obj)}
    file = tmp_path / "out.csv"
    code = main([*args, "--csv", str(file), "-q"])
    assert code == 0, capsys.readouterr().err
    capsys.readouterr()
    with file.open(newline="") as fh:
        header = next(csv.reader(fh))
    assert len(header) == len(set(header)), "duplicate CSV columns"
    return set(header)


@pytest.mark.parametrize("section", sorted(k for k, v in CASES.items() if v))
def test_documented_names_are_the_names_written(section, tmp_path, capsys):
    doc = documented_expanded(section)
    union: set[str] = set()
    for argv in CASES[section]:
        names = written(section, argv, tmp_path, capsys)
        undocumented = names - doc
        assert not undocumented, f"{' '.join(argv)} writes names docs/cli.md does not document under {section}: {sorted(undocumented)}"
        union |= names
    missing = doc - union
    assert not missing, f"docs/cli.md documents names no run of {section} wrote: {sorted(missing)}"


def test_simulate_csv_starts_with_the_fixed_columns_in_their_order(tmp_path, capsys):
    file = tmp_path / "run.csv"
    assert main(["simulate", "paper-fig4", "--controller", "low", "--csv", str(file), "-q"]) == 0
    header = file.read_text().splitlines()[0].split(",")
    assert header[:14] == "t,x,y,heading,u,v,r,omega_r,omega_l,s_ref,error,mu,slip_r,slip_l".split(",")
    assert header == [c for c in documented("simulate --csv") if c in header]  # the documented order


def test_every_section_of_the_doc_has_cases_and_every_command_is_documented():
    text = DOC.read_text(encoding="utf-8")
    sections = set(re.findall(r"^### `([^`]+)`", text, flags=re.M))
    assert sections == set(CASES), "every documented --json / --csv section needs its command lines in CASES"
    from planmpc.cli import build_parser

    commands = set(build_parser()._subparsers._group_actions[0].choices)  # type: ignore[union-attr]
    table = text.split("## Commands", 1)[1].split("\n## ", 1)[0]
    for command in commands:
        assert f"`planmpc {command}" in table or "planmpc demo" in table and command == "demo", command


def test_no_doc_points_outside_the_repository():
    files = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), *sorted((ROOT / "planmpc").rglob("*.py"))]
    files += sorted((ROOT / "examples").glob("*.py"))
    for file in files:
        text = file.read_text(encoding="utf-8")
        assert "../shared" not in text and "shared/spec" not in text, file
        assert "NOTES.md" not in text, f"{file} names NOTES.md, which is not in the repository"
        links = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text) if file.suffix == ".md" else []
        for target in links:  # markdown links to files
            if "://" in target:
                continue
            assert (file.parent / target).exists(), f"{file}: link to {target}, which is not in the repository"

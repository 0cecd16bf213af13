"""Scenario family files: TOML -> validated :class:`Family`.

A family file describes how to draw seeded scenarios, each an ordinary problem
file: the courses (random line-arc courses, random waypoint routes with
fillets, or a list of problem files), the floor (a nominal mu and friction
patches placed relative to course features), loads, start and end speeds, the
default sensor-noise seeds, and tables copied into every scenario. Every key,
its unit and its default are documented in docs/families.md; errors are
:class:`~planmpc.errors.InputError` naming the file and the dotted key, and
unknown keys get a did-you-mean hint, as in problem files.

Bundled families (``problems/families/*.toml``, installed with the package) can be named without
the path.
"""

from __future__ import annotations

import copy
import difflib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from .._tables import TableReader, _describe
from ..errors import InputError
from ..loader import PROBLEMS_DIR, load_problem, read_toml, resolve_problem
from .draws import Choice, IntRange, Range, read_choice, read_int_range, read_probability, read_range

if TYPE_CHECKING:
    from .scenario import Scenario

#: Directory of the bundled family files (package data).
FAMILIES_DIR = PROBLEMS_DIR / "families"

Placement = Literal["straight", "before_curve", "curve_entry", "inside_curve", "braking_zone", "after_curve"]
PLACEMENTS: tuple[Placement, ...] = (
    "straight", "before_curve", "curve_entry", "inside_curve", "braking_zone", "after_curve"
)
#: How a curve is picked among those where a placement fits.
CurvePick = Literal["any", "first", "last", "sharpest", "widest"]
CURVE_PICKS: tuple[CurvePick, ...] = ("any", "first", "last", "sharpest", "widest")
TurnMode = Literal["alternate", "random", "left", "right"]
TURN_MODES: tuple[TurnMode, ...] = ("alternate", "random", "left", "right")
LoadAt = Literal["start", "along", "curve_entry"]
LOAD_ATS: tuple[LoadAt, ...] = ("start", "along", "curve_entry")
COURSE_KINDS = ("line-arc", "waypoints", "problems")
#: Problem-file tables a family copies into every scenario.
PASS_THROUGH = ("robot", "limits", "sim", "sensors")

#: The placement keys of a patch and the placements that use each.
_PATCH_KEYS_USED_BY: dict[str, tuple[Placement, ...]] = {
    "length": ("straight", "before_curve", "curve_entry", "inside_curve", "after_curve"),
    "gap": ("before_curve", "after_curve"),
    "shift": ("curve_entry",),
    "fraction": ("inside_curve",),
    "extend": ("braking_zone",),
    "margin": ("braking_zone",),
    "curve": ("before_curve", "curve_entry", "inside_curve", "braking_zone", "after_curve"),
}


@dataclass(frozen=True)
class LineArcCourse:
    """A random line-arc course: lead-in line, then curves joined by lines, then a lead-out line.

    Attributes
    ----------
    weight : relative probability of this course among the family's courses
    curves : number of arcs
    radius : arc radius (m)
    turn_deg : magnitude of each arc's turn (deg)
    turns : turn directions: "alternate" (first random, then alternating:
        S-curves), "random" (each random), "left", "right"
    line : length of the lines between arcs (m)
    lead_in, lead_out : first and last line (m)
    arc_to_arc : probability that an arc follows the previous one without a line
    heading_deg : start heading (deg); the course starts at (0, 0)
    clearance : a course whose parts more than pi * clearance apart along it
        come within clearance (m) of each other is re-drawn; 0: no check
    """

    weight: float = 1.0
    curves: IntRange = IntRange(2, 4)
    radius: Range = Range(0.8, 3.0)
    turn_deg: Range = Range(45.0, 150.0)
    turns: Choice = Choice(("alternate",))
    line: Range = Range(1.5, 5.0)
    lead_in: Range = Range(3.0, 5.0)
    lead_out: Range = Range(2.0, 4.0)
    arc_to_arc: float = 0.0
    heading_deg: Range = Range(0.0, 0.0)
    clearance: float = 0.0
    kind: Literal["line-arc"] = field(default="line-arc", init=False)


@dataclass(frozen=True)
class WaypointCourse:
    """A random waypoint route with filleted corners (a depot-like route).

    Attributes
    ----------
    weight : relative probability of this course among the family's courses
    legs : number of straight legs (>= 2; corners = legs - 1)
    leg_length : waypoint-to-waypoint distance (m)
    turn_deg : magnitude of the turn at each corner (deg, < 180)
    turns : turn directions, as for :class:`LineArcCourse`
    corner_radius : fillet radius of each corner (m); a draw whose fillets do
        not fit on their legs is re-drawn
    heading_deg : direction of the first leg (deg); the route starts at (0, 0)
    clearance : as for :class:`LineArcCourse`
    """

    weight: float = 1.0
    legs: IntRange = IntRange(3, 6)
    leg_length: Range = Range(3.0, 10.0)
    turn_deg: Range = Range(90.0, 90.0)
    turns: Choice = Choice(("random",))
    corner_radius: Range = Range(0.5, 1.5)
    heading_deg: Range = Range(0.0, 0.0)
    clearance: float = 0.0
    kind: Literal["waypoints"] = field(default="waypoints", init=False)


@dataclass(frozen=True)
class ProblemCourse:
    """Courses taken from problem files: one file drawn uniformly per scenario.

    Only each file's ``[path]`` table is used (its sections or waypoints and
    section velocities); its speeds are replaced by the family's, and its
    surface, loads, robot and other tables are not used.

    Attributes
    ----------
    weight : relative probability of this course among the family's courses
    files : the problem files (absolute paths)
    paths : each file's ``[path]`` table as parsed, without ``v_start``/``v_end``
    """

    files: tuple[str, ...]
    paths: tuple[Mapping[str, Any], ...] = field(hash=False)
    weight: float = 1.0
    kind: Literal["problems"] = field(default="problems", init=False)


CourseSpec = LineArcCourse | WaypointCourse | ProblemCourse


@dataclass(frozen=True)
class PatchSpec:
    """A friction patch placed relative to a course feature.

    Attributes
    ----------
    where : the placements to draw from (see docs/families.md)
    mu : friction on the patch (-)
    length : patch length (m), all placements but braking_zone
    gap : before_curve: the patch ends this far before the curve's entry;
        after_curve: it starts this far after the curve's exit (m, >= 0)
    shift : curve_entry: the patch starts at the entry plus this (m, may be negative)
    fraction : inside_curve: the patch starts at this fraction of the curve's length
    extend : braking_zone: the patch starts this far before the braking stretch (m; negative: later)
    margin : braking_zone: the patch ends this far before the corner's entry (m, >= 0)
    curve : which curve, among those where the placement fits
    min_length : a placement that leaves less than this of the patch on the path (m) does not fit
    probability : probability that the scenario has this patch
    """

    where: Choice
    mu: Range
    length: Range = Range(1.0, 3.0)
    gap: Range = Range(1.0, 1.0)
    shift: Range = Range(0.0, 0.0)
    fraction: Range = Range(0.25, 0.75)
    extend: Range = Range(0.0, 0.0)
    margin: Range = Range(0.0, 0.0)
    curve: Choice = Choice(("any",))
    min_length: float = 0.5
    probability: float = 1.0


@dataclass(frozen=True)
class LoadSpec:
    """A carried load put on somewhere along the course and perhaps taken off later.

    Attributes
    ----------
    mass : kg
    x, y, z : position on the robot, body frame (m)
    at : where it goes on: "start" (s = 0), "along" (at a fraction of the
        path length), "curve_entry" (at the entry of a curve)
    at_fraction : "along": fraction of the path length where it goes on
    curve : "curve_entry": which curve
    off_probability : probability that it is taken off before the end
    off_fraction : where it is taken off, as a fraction of the path left after at_s
    probability : probability that the scenario has this load
    """

    mass: Range
    x: Range = Range(-0.05, 0.25)
    y: Range = Range(-0.1, 0.1)
    z: Range = Range(0.2, 0.45)
    at: Choice = Choice(("along",))
    at_fraction: Range = Range(0.0, 0.5)
    curve: Choice = Choice(("any",))
    off_probability: float = 0.0
    off_fraction: Range = Range(0.3, 0.9)
    probability: float = 1.0


@dataclass(frozen=True)
class SpeedSpec:
    """Start and end path speeds (m/s); each is drawn with its probability, else 0."""

    v_start: Range = Range(0.0, 0.0)
    v_start_probability: float = 1.0
    v_end: Range = Range(0.0, 0.0)
    v_end_probability: float = 1.0


@dataclass(frozen=True)
class Family:
    """A scenario family: how to draw seeded problems.

    Attributes
    ----------
    name, description : identification; ``description`` says what the family exercises
    count : number of scenarios a sweep runs by default (indices 0 .. count - 1)
    seed : the family's seed; scenario i is drawn from ``default_rng([seed, i])``
    seeds : default sensor-noise seeds of a run of each scenario
    courses : the course generators, one drawn per scenario by weight
    mu : nominal (dry) friction coefficient of the floor (-)
    patches : friction patches, placed in order (later ones override earlier ones)
    loads : carried loads
    speeds : start and end speeds
    tables : problem-file tables copied into every scenario (robot, limits,
        sim, sensors; ``robot.body`` already absolute; ``sim.lost_distance``
        defaults to 3 m)
    path : the family file, if any
    """

    name: str
    count: int
    courses: tuple[CourseSpec, ...]
    description: str = ""
    seed: int = 0
    seeds: tuple[int, ...] = (0,)
    mu: Range = Range(0.8, 0.8)
    patches: tuple[PatchSpec, ...] = ()
    loads: tuple[LoadSpec, ...] = ()
    speeds: SpeedSpec = SpeedSpec()
    tables: Mapping[str, Mapping[str, Any]] = field(default_factory=dict, hash=False)
    path: Path | None = field(default=None, compare=False)

    def scenario(self, index: int) -> Scenario:
        """Scenario ``index`` (>= 0) of this family: the same in every process.

        Raises
        ------
        InputError
            When no valid scenario is drawn within the bounded number of re-draws.
        """
        from .generate import generate_scenario

        return generate_scenario(self, index)

    def scenarios(self, indices: range | list[int] | None = None) -> list[Scenario]:
        """Scenarios at ``indices`` (default: 0 .. count - 1)."""
        return [self.scenario(i) for i in (range(self.count) if indices is None else indices)]


# -- loading -----------------------------------------------------------------
def bundled_families() -> dict[str, Path]:
    """Bundled families: name -> file, sorted by name."""
    return {p.stem: p for p in sorted(FAMILIES_DIR.glob("*.toml"))}


def resolve_family(name_or_path: str | Path) -> Path:
    """The file of a family given as a path or as a bundled family's name."""
    candidate = Path(name_or_path)
    if candidate.is_file():
        return candidate
    bundled = bundled_families()
    if str(name_or_path) in bundled:
        return bundled[str(name_or_path)]
    if candidate.suffix == ".toml" or candidate.parent != Path("."):
        raise InputError("no such file", file=candidate)
    hint = difflib.get_close_matches(str(name_or_path), list(bundled), n=1)
    extra = f" (did you mean {hint[0]!r}?)" if hint else f" (bundled: {', '.join(bundled)})"
    raise InputError(f"no such file or bundled family{extra}", file=str(name_or_path))


def load_family(name_or_path: str | Path) -> Family:
    """Load and validate a family file, or a bundled family by name."""
    path = resolve_family(name_or_path)
    return parse_family(read_toml(path), path)


def parse_family(data: dict[str, Any], path: Path) -> Family:
    """Validate parsed TOML ``data`` read from ``path`` into a :class:`Family`.

    The pass-through tables and the generators are checked by drawing scenario
    0 and parsing it as a problem, so a family that cannot generate a valid
    scenario fails here, with the key that stopped it.
    """
    root = TableReader(data, path)
    name = root.string("name", path.stem)
    description = root.string("description", "")
    count = _whole(root, "count", None, minimum=1)
    seed = _whole(root, "seed", 0, minimum=0)
    seeds = _seeds(root)
    courses = tuple(_course(t, path) for t in root.tables("courses"))
    if not courses:
        raise root.error("courses", "expected at least one [[courses]] table, got none")
    surface = root.table("surface")
    mu = Range(0.8, 0.8)
    patches: tuple[PatchSpec, ...] = ()
    if surface is not None:
        mu = read_range(surface, "mu", 0.8, exclusive_minimum=0.0)
        patches = tuple(_patch(p) for p in surface.tables("patches"))
        surface.finish()
    loads = tuple(_load(t) for t in root.tables("loads"))
    speeds = _speeds(root.table("speeds"))
    tables: dict[str, dict[str, Any]] = {}
    for key in PASS_THROUGH:
        t = root.table(key)
        if t is not None:
            tables[key] = copy.deepcopy(data[key])
    if "robot" in tables and "body" in tables["robot"]:
        body = tables["robot"]["body"]
        if not isinstance(body, str):
            raise InputError(f"expected a path string, got {_describe(body)}", file=path, key="robot.body")
        tables["robot"]["body"] = str((path.parent / body).resolve())
    tables["sim"] = {"lost_distance": 3.0, **tables.get("sim", {})}
    root.finish()
    family = Family(
        name=name, description=description, count=count, seed=seed, seeds=seeds, courses=courses, mu=mu,
        patches=patches, loads=loads, speeds=speeds, tables=tables, path=path,
    )
    family.scenario(0)
    return family


def _whole(t: TableReader, name: str, default: int | None, *, minimum: int) -> int:
    value = t.raw(name) if default is None else t.raw(name, default)
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise t.error(name, f"expected a whole number >= {minimum}, got {_describe(value)}")
    return int(value)


def _seeds(t: TableReader) -> tuple[int, ...]:
    value = t.raw("seeds", [0])
    if isinstance(value, int) and not isinstance(value, bool):
        if value < 1:
            raise t.error("seeds", f"expected a count >= 1 or a list of whole numbers >= 0, got {value}")
        return tuple(range(value))
    if not isinstance(value, list) or not value or not all(
        isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in value
    ):
        raise t.error("seeds", f"expected a count >= 1 or a non-empty list of whole numbers >= 0, got {_describe(value)}")
    return tuple(int(v) for v in value)


def _weight(t: TableReader) -> float:
    return t.number("weight", 1.0, positive=True)


def _course(t: TableReader, path: Path) -> CourseSpec:
    kind = t.string("kind", choices=COURSE_KINDS)
    course: CourseSpec
    if kind == "line-arc":
        d = LineArcCourse()
        course = LineArcCourse(
            weight=_weight(t),
            curves=read_int_range(t, "curves", d.curves, minimum=1),
            radius=read_range(t, "radius", d.radius, exclusive_minimum=0.0),
            turn_deg=read_range(t, "turn_deg", d.turn_deg, exclusive_minimum=0.0, exclusive_maximum=360.0),
            turns=read_choice(t, "turns", TURN_MODES, d.turns),
            line=read_range(t, "line", d.line, exclusive_minimum=0.0),
            lead_in=read_range(t, "lead_in", d.lead_in, exclusive_minimum=0.0),
            lead_out=read_range(t, "lead_out", d.lead_out, exclusive_minimum=0.0),
            arc_to_arc=read_probability(t, "arc_to_arc", d.arc_to_arc),
            heading_deg=read_range(t, "heading_deg", d.heading_deg),
            clearance=t.number("clearance", d.clearance, nonnegative=True),
        )
    elif kind == "waypoints":
        d2 = WaypointCourse()
        course = WaypointCourse(
            weight=_weight(t),
            legs=read_int_range(t, "legs", d2.legs, minimum=2),
            leg_length=read_range(t, "leg_length", d2.leg_length, exclusive_minimum=0.0),
            turn_deg=read_range(t, "turn_deg", d2.turn_deg, exclusive_minimum=0.0, exclusive_maximum=180.0),
            turns=read_choice(t, "turns", TURN_MODES, d2.turns),
            corner_radius=read_range(t, "corner_radius", d2.corner_radius, exclusive_minimum=0.0),
            heading_deg=read_range(t, "heading_deg", d2.heading_deg),
            clearance=t.number("clearance", d2.clearance, nonnegative=True),
        )
        _check_fillets_can_fit(t, course)
    else:
        weight = _weight(t)
        raw = t.raw("files")
        names = [raw] if isinstance(raw, str) else raw
        if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
            raise t.error("files", f"expected a problem name or file, or a non-empty list of them, got {_describe(raw)}")
        files, paths = [], []
        for j, name in enumerate(names):
            # A path is relative to the family file; a bare name is a bundled problem.
            local = path.parent / name
            is_path = local.is_file() or Path(name).suffix == ".toml" or "/" in name
            try:
                file = resolve_problem(local if is_path else name)
            except InputError as exc:
                raise InputError(exc.message, file=path, key=f"{t.key('files')}[{j}] ({name})") from None
            load_problem(file)  # a bad problem file fails here, named as itself
            table = read_toml(file).get("path")
            if not isinstance(table, dict):
                raise InputError(f"expected a problem file with a [path] table, got {file}", file=path, key=t.key("files"))
            files.append(str(file.resolve()))
            paths.append({k: v for k, v in table.items() if k not in ("v_start", "v_end")})
        course = ProblemCourse(files=tuple(files), paths=tuple(paths), weight=weight)
    t.finish()
    return course


def _check_fillets_can_fit(t: TableReader, course: WaypointCourse) -> None:
    """Fail when even the smallest corner never fits on the longest leg (re-drawing would never succeed)."""
    import math

    tangent = course.corner_radius.lo * math.tan(math.radians(course.turn_deg.lo) / 2.0)
    # Two legs: one corner per leg. Three or more: the middle legs carry two corners.
    need = tangent if course.legs.lo == 2 else 2.0 * tangent
    if need > course.leg_length.hi:
        raise t.error(
            "corner_radius",
            f"expected fillets that fit: a corner of radius >= {course.corner_radius.lo:g} m turning >= "
            f"{course.turn_deg.lo:g} deg needs {need:.4g} m of a leg, got legs of at most {course.leg_length.hi:g} m",
        )


def _patch(t: TableReader) -> PatchSpec:
    d = PatchSpec(where=Choice(("straight",)), mu=Range(0.8, 0.8))
    where = read_choice(t, "where", PLACEMENTS)
    for key, used_by in _PATCH_KEYS_USED_BY.items():
        if t.has(key) and not set(where.options) & set(used_by):
            t.raw(key)
            raise t.error(key, f"not used by where = {list(where.options)}; it is used by {', '.join(used_by)}")
    patch = PatchSpec(
        where=where,
        mu=read_range(t, "mu", exclusive_minimum=0.0),
        length=read_range(t, "length", d.length, exclusive_minimum=0.0),
        gap=read_range(t, "gap", d.gap, minimum=0.0),
        shift=read_range(t, "shift", d.shift),
        fraction=read_range(t, "fraction", d.fraction, minimum=0.0, exclusive_maximum=1.0),
        extend=read_range(t, "extend", d.extend),
        margin=read_range(t, "margin", d.margin, minimum=0.0),
        curve=read_choice(t, "curve", CURVE_PICKS, d.curve),
        min_length=t.number("min_length", d.min_length, positive=True),
        probability=read_probability(t, "probability", d.probability),
    )
    t.finish()
    return patch


def _load(t: TableReader) -> LoadSpec:
    d = LoadSpec(mass=Range(1.0, 1.0))
    at = read_choice(t, "at", LOAD_ATS, d.at)
    for key, used_by in (("at_fraction", "along"), ("curve", "curve_entry")):
        if t.has(key) and used_by not in at.options:
            t.raw(key)
            raise t.error(key, f"not used by at = {list(at.options)}; it is used by {used_by}")
    load = LoadSpec(
        mass=read_range(t, "mass", exclusive_minimum=0.0),
        x=read_range(t, "x", d.x),
        y=read_range(t, "y", d.y),
        z=read_range(t, "z", d.z),
        at=at,
        at_fraction=read_range(t, "at_fraction", d.at_fraction, minimum=0.0, exclusive_maximum=1.0),
        curve=read_choice(t, "curve", CURVE_PICKS, d.curve),
        off_probability=read_probability(t, "off_probability", d.off_probability),
        off_fraction=read_range(t, "off_fraction", d.off_fraction, exclusive_minimum=0.0, maximum=1.0),
        probability=read_probability(t, "probability", d.probability),
    )
    t.finish()
    return load


def _speeds(t: TableReader | None) -> SpeedSpec:
    if t is None:
        return SpeedSpec()
    d = SpeedSpec()
    speeds = SpeedSpec(
        v_start=read_range(t, "v_start", d.v_start, minimum=0.0),
        v_start_probability=read_probability(t, "v_start_probability", d.v_start_probability),
        v_end=read_range(t, "v_end", d.v_end, minimum=0.0),
        v_end_probability=read_probability(t, "v_end_probability", d.v_end_probability),
    )
    t.finish()
    return speeds

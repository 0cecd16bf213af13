"""Scenario families: generation, determinism, placements where their definitions say, emitted files."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from planmpc.loader import load_problem, read_toml, resolve_problem
from planmpc.planning.heuristic import plan_heuristic
from planmpc.scenarios import (
    bundled_families,
    emit,
    fingerprint,
    load_family,
    parse_family,
    scenario_from_problem,
    write_scenario,
)
from planmpc.scenarios.family import PatchSpec

S_CURVES = """
[[courses]]
kind = "line-arc"
curves = [2, 4]
radius = [0.5, 3.0]
turn_deg = [45.0, 150.0]
turns = ["alternate", "random"]
line = [1.5, 5.0]
lead_in = [3.0, 5.0]
lead_out = [2.0, 4.0]
arc_to_arc = 0.2
"""

DEPOT = """
[[courses]]
kind = "waypoints"
legs = [3, 6]
leg_length = [3.0, 10.0]
turn_deg = [60.0, 120.0]
corner_radius = [0.3, 0.9]
"""

N_INDICES = 30


def family_from_text(tmp_path, body: str, name: str = "fam"):
    """A family parsed from TOML text written to ``<tmp_path>/<name>.toml``."""
    import tomllib

    file = tmp_path / f"{name}.toml"
    file.write_text(textwrap.dedent(body))
    return parse_family(tomllib.loads(file.read_text()), file)


def one_patch(where: str, extra: str = "", course: str = S_CURVES) -> str:
    return f"""
count = 50
seed = 7
{course}
[[surface.patches]]
where = "{where}"
mu = [0.1, 0.3]
{extra}
"""


# -- placements --------------------------------------------------------------
def _patches(family, indices=range(N_INDICES)):
    for i in indices:
        scenario = family.scenario(i)
        problem = scenario.problem
        (patch,) = scenario.params["patches"]
        (given,) = problem.surface.patches
        assert (given.s_start, given.s_end, given.mu) == (patch["s_start"], patch["s_end"], patch["mu"])
        assert 0.0 <= patch["s_start"] < patch["s_end"] <= problem.path.length
        yield scenario, problem, patch


def test_before_curve_ends_gap_before_the_arc(tmp_path):
    family = family_from_text(tmp_path, one_patch("before_curve", "length = [1.0, 4.0]\ngap = [0.5, 1.5]"))
    for _, problem, p in _patches(family):
        assert problem.path.sections[p["feature"]].kind == "arc"
        entry = problem.path.boundaries[p["feature"]]
        assert 0.5 <= p["gap"] <= 1.5 and 1.0 <= p["length"] <= 4.0
        assert p["s_end"] == pytest.approx(entry - p["gap"], abs=1e-9)
        assert p["s_start"] == pytest.approx(max(0.0, entry - p["gap"] - p["length"]), abs=1e-9)
        assert p["rel_s"] == pytest.approx(p["s_start"] - entry, abs=1e-9) and p["rel_s"] < 0
        assert p["radius"] == problem.path.sections[p["feature"]].radius


def test_curve_entry_starts_at_entry_plus_shift(tmp_path):
    family = family_from_text(tmp_path, one_patch("curve_entry", "shift = [-1.0, 0.5]"))
    for _, problem, p in _patches(family):
        entry = problem.path.boundaries[p["feature"]]
        assert -1.0 <= p["shift"] <= 0.5
        assert p["s_start"] == pytest.approx(max(0.0, entry + p["shift"]), abs=1e-9)
        assert p["s_end"] == pytest.approx(min(problem.path.length, entry + p["shift"] + p["length"]), abs=1e-9)
        assert p["rel_s"] == pytest.approx(p["shift"], abs=1e-9)


def test_inside_curve_starts_at_the_fraction(tmp_path):
    family = family_from_text(tmp_path, one_patch("inside_curve", "fraction = [0.1, 0.9]"))
    for _, problem, p in _patches(family):
        entry, exit_ = problem.path.boundaries[p["feature"]], problem.path.boundaries[p["feature"] + 1]
        assert 0.1 <= p["fraction"] <= 0.9
        assert p["s_start"] == pytest.approx(entry + p["fraction"] * (exit_ - entry), abs=1e-9)
        assert entry < p["s_start"] < exit_


def test_after_curve_starts_gap_after_the_exit(tmp_path):
    family = family_from_text(tmp_path, one_patch("after_curve", "gap = [0.0, 1.0]"))
    for _, problem, p in _patches(family):
        exit_ = problem.path.boundaries[p["feature"] + 1]
        assert p["s_start"] == pytest.approx(exit_ + p["gap"], abs=1e-9)


def test_straight_lies_inside_a_line(tmp_path):
    family = family_from_text(tmp_path, one_patch("straight", "length = [1.0, 8.0]", course=DEPOT))
    for _, problem, p in _patches(family):
        assert problem.path.sections[p["feature"]].kind == "line" and p["feature_kind"] == "line"
        entry, exit_ = problem.path.boundaries[p["feature"]], problem.path.boundaries[p["feature"] + 1]
        assert entry - 1e-9 <= p["s_start"] < p["s_end"] <= exit_ + 1e-9
        assert p["s_end"] - p["s_start"] == pytest.approx(min(p["length"], exit_ - entry), abs=1e-9)
        assert p["radius"] is None


@pytest.mark.parametrize("course", [S_CURVES, DEPOT])
def test_braking_zone_lies_in_the_heuristic_braking_and_the_corner_stays_dry(tmp_path, course):
    family = family_from_text(
        tmp_path, one_patch("braking_zone", "extend = [-0.2, 0.0]\nmargin = [0.0, 0.1]\nmin_length = 0.2", course=course)
    )
    for _, problem, p in _patches(family):
        plan = plan_heuristic(problem)
        assert plan.ok
        entry, exit_ = problem.path.boundaries[p["feature"]], problem.path.boundaries[p["feature"] + 1]
        assert problem.path.sections[p["feature"]].kind == "arc"
        assert p["s_end"] == pytest.approx(entry - p["margin"], abs=1e-9) and p["s_end"] <= entry
        # The profile decelerates all along the patch (an independent look at the braking stretch).
        s = np.linspace(p["s_start"], p["s_end"], 41)[1:-1]
        assert np.all(plan.trajectory.at_s(s).a < 0), (p, plan.trajectory.at_s(s).a)
        # The corner is dry.
        corner = np.linspace(entry, exit_, 50, endpoint=False)
        assert np.all(problem.surface.mu_at_s(corner) == problem.surface.mu)


def test_wet_braking_zones_brake_on_the_patch_before_a_dry_corner():
    family = load_family("wet-braking-zones")
    for i in range(20):
        scenario = family.scenario(i)
        problem = scenario.problem
        (p,) = scenario.params["patches"]
        plan = plan_heuristic(problem)
        entry, exit_ = problem.path.boundaries[p["feature"]], problem.path.boundaries[p["feature"] + 1]
        assert p["s_end"] <= entry
        assert plan.trajectory.at_s(p["s_end"] - 1e-6).a < 0
        corner = np.linspace(entry, exit_, 50, endpoint=False)
        assert np.all(problem.surface.mu_at_s(corner) == 0.8)


@pytest.mark.parametrize("pick", ["first", "last", "sharpest", "widest"])
def test_curve_pick(tmp_path, pick):
    family = family_from_text(tmp_path, one_patch("curve_entry", f'curve = "{pick}"\nmin_length = 0.1'))
    for _, problem, p in _patches(family, range(10)):
        arcs = [i for i, sec in enumerate(problem.path.sections) if sec.kind == "arc"]
        radii = [problem.path.sections[i].radius for i in arcs]
        expected = {
            "first": arcs[0], "last": arcs[-1], "sharpest": arcs[int(np.argmin(radii))], "widest": arcs[int(np.argmax(radii))]
        }[pick]
        assert p["feature"] == expected


# -- loads and speeds ----------------------------------------------------------
def test_loads_at_curve_entry_and_taken_off(tmp_path):
    family = family_from_text(tmp_path, f"""
        count = 10
        {S_CURVES}
        [[loads]]
        mass = 41.0
        x = 0.1
        y = 0.0
        z = 0.3
        at = "curve_entry"
        off_probability = 1.0
        off_fraction = [0.5, 1.0]
        """)
    for i in range(N_INDICES):
        scenario = family.scenario(i)
        problem = scenario.problem
        (load,) = problem.loads
        (drawn,) = scenario.params["loads"]
        assert load.at_s == problem.path.boundaries[drawn["feature"]] and problem.path.sections[drawn["feature"]].kind == "arc"
        assert load.mass == 41.0 and load.position == (0.1, 0.0, 0.3)
        remaining = problem.path.length - load.at_s
        assert load.at_s + 0.5 * remaining - 1e-3 <= load.until_s <= problem.path.length


def test_loads_that_tip_the_robot_are_redrawn(tmp_path):
    # 60 kg at x = -0.1 puts the CoG behind the driven axle: (40 * 0.1 - 60 * 0.1) / 100 < 0.
    family = family_from_text(tmp_path, f"""
        count = 10
        {S_CURVES}
        [[loads]]
        mass = [10.0, 60.0]
        x = [-0.1, 0.0]
        """)
    redrawn = 0
    for i in range(N_INDICES):
        scenario = family.scenario(i)
        problem = scenario.problem
        redrawn += scenario.params["attempt"] > 0
        for load in problem.loads:
            assert 0.0 < problem.mass_properties_at(load.at_s).cog[0] < problem.robot.wheelbase
    assert redrawn > 0


def test_speeds_drawn_with_their_probability(tmp_path):
    family = family_from_text(tmp_path, f"""
        count = 10
        {S_CURVES}
        [speeds]
        v_start = [0.5, 1.0]
        v_start_probability = 0.5
        v_end = 0.4
        v_end_probability = 0.0
        """)
    starts = [family.scenario(i).problem.v_start for i in range(N_INDICES)]
    assert any(v == 0.0 for v in starts) and any(0.5 <= v <= 1.0 for v in starts)
    assert all(v == 0.0 or 0.5 <= v <= 1.0 for v in starts)
    assert all(family.scenario(i).problem.v_end == 0.0 for i in range(5))


# -- determinism -------------------------------------------------------------
def test_same_index_same_scenario_different_indices_differ():
    family = load_family("mixed")
    again = load_family("mixed")
    a = [family.scenario(i) for i in range(10)]
    assert [again.scenario(i) for i in range(10)] == a
    assert len({s.fingerprint for s in a}) == 10
    assert [s.name for s in a] == [f"mixed-{i:04d}" for i in range(10)]


def test_same_scenario_in_another_process():
    code = (
        "import json; from planmpc.scenarios import load_family; f = load_family('mixed'); "
        "print(json.dumps([[f.scenario(i).fingerprint, f.scenario(i).data] for i in (0, 7, 123)]))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    family = load_family("mixed")
    assert json.loads(out) == [[family.scenario(i).fingerprint, family.scenario(i).data] for i in (0, 7, 123)]


def test_seed_changes_the_scenarios(tmp_path):
    a = family_from_text(tmp_path, f"count = 3\nseed = 1\n{S_CURVES}", "a")
    b = family_from_text(tmp_path, f"count = 3\nseed = 2\n{S_CURVES}", "b")
    assert a.scenario(0).data["path"] != b.scenario(0).data["path"]


# -- bundled families --------------------------------------------------------
def _check_range(value, rng, tol=1e-9):
    assert rng.lo - tol <= value <= rng.hi + tol, (value, rng)


@pytest.mark.parametrize("name", ["ice-on-curves", "wet-braking-zones", "loads", "mixed"])
def test_bundled_family(name):
    family = load_family(name)
    assert family.count == 200 and family.description
    assert name in bundled_families()
    for i in range(20):
        scenario = family.scenario(i)
        problem = scenario.problem
        assert plan_heuristic(problem).ok
        assert problem.sim.lost_distance == 3.0
        json.dumps(scenario.params, allow_nan=False)
        params = scenario.params
        assert params["family"] == name and params["index"] == i and params["seeds"] == list(family.seeds)
        _check_range(problem.surface.mu, family.mu)
        assert params["mu_nominal"] == problem.surface.mu
        assert params["course"]["length"] == problem.path.length
        assert params["course"]["sections"] == len(problem.path)
        for patch in params["patches"]:
            specs = [s for s in family.patches if patch["where"] in s.where.options]
            assert any(_patch_fits(patch, s) for s in specs), patch
        for load, drawn in zip(problem.loads, params["loads"]):
            spec = family.loads[0]
            _check_range(load.mass, spec.mass)
            for x, r in zip(load.position, (spec.x, spec.y, spec.z)):
                _check_range(x, r)
            assert drawn["mass"] == load.mass and drawn["at_s"] == load.at_s and drawn["until_s"] == load.until_s


def _patch_fits(patch: dict, spec: PatchSpec) -> bool:
    if not spec.mu.contains(patch["mu"]):
        return False
    if patch["where"] != "braking_zone":
        length = patch["s_end"] - patch["s_start"]
        if not (length <= spec.length.hi + 1e-9 and spec.length.contains(patch["length"])):
            return False
    return all(getattr(spec, k).contains(patch[k]) for k in ("gap", "shift", "fraction", "extend", "margin") if k in patch)


def test_ice_on_curves_is_icy_near_curves():
    family = load_family("ice-on-curves")
    for i in range(20):
        (p,) = family.scenario(i).params["patches"]
        assert 0.15 <= p["mu"] <= 0.30 and p["feature_kind"] == "arc"
        assert p["where"] in ("before_curve", "curve_entry", "inside_curve")
        assert -1.2 - 4.0 - 1e-9 <= p["rel_s"]


def test_loads_family_is_dry_and_carries_one_load():
    family = load_family("loads")
    kinds = set()
    for i in range(40):
        scenario = family.scenario(i)
        assert not scenario.problem.surface.patches and scenario.problem.surface.mu == 0.8
        (load,) = scenario.params["loads"]
        kinds.add(load["at"])
        assert 10.0 <= load["mass"] <= 60.0
    assert kinds == {"start", "along", "curve_entry"}


# -- emitted files -----------------------------------------------------------
@pytest.mark.parametrize("name", ["mixed", "wet-braking-zones"])
def test_emit_round_trip(tmp_path, name):
    family = load_family(name)
    files = emit(family, range(12), tmp_path / "out")
    assert [f.name for f in files] == [f"{name}-{i:04d}.toml" for i in range(12)]
    for i, file in enumerate(files):
        scenario = family.scenario(i)
        assert load_problem(file) == scenario.problem
        assert read_toml(file) == scenario.data
        assert fingerprint(read_toml(file)) == scenario.fingerprint
        text = file.read_text()
        assert f"index {i}" in text and scenario.fingerprint in text
    assert not list((tmp_path / "out").glob(".*"))  # no temporary files left


def test_emit_defaults_to_count(tmp_path):
    family = family_from_text(tmp_path, f"count = 3\n{S_CURVES}")
    assert len(emit(family, None, tmp_path / "all")) == 3


def test_pass_through_tables_and_body_path(tmp_path):
    (tmp_path / "bodies").mkdir()
    from planmpc.loader import PROBLEMS_DIR

    (tmp_path / "bodies" / "cart.toml").write_text((PROBLEMS_DIR / "bodies" / "paper-cart.toml").read_text())
    family = family_from_text(tmp_path, f"""
        count = 2
        {S_CURVES}
        [robot]
        body = "bodies/cart.toml"
        [limits]
        v_max = 1.5
        [sim]
        goal_tolerance = 0.2
        [sensors]
        pose_noise = 0.02
        """)
    scenario = family.scenario(1)
    assert scenario.data["robot"]["body"] == str((tmp_path / "bodies" / "cart.toml").resolve())
    problem = scenario.problem
    assert problem.limits.v_max == 1.5 and problem.sensors.pose_noise == 0.02
    assert problem.sim.goal_tolerance == 0.2 and problem.sim.lost_distance == 3.0
    assert problem.robot.body is not None
    out = write_scenario(scenario, tmp_path / "elsewhere")
    assert load_problem(out) == problem


def test_sim_lost_distance_can_be_set(tmp_path):
    family = family_from_text(tmp_path, f"count = 1\n{S_CURVES}\n[sim]\nlost_distance = 1.5\n")
    assert family.scenario(0).problem.sim.lost_distance == 1.5


def test_problem_courses(tmp_path):
    family = family_from_text(tmp_path, """
        count = 5
        [[courses]]
        kind = "problems"
        files = ["warehouse", "payload"]
        [[surface.patches]]
        where = "braking_zone"
        mu = 0.12
        """)
    warehouse = load_problem("warehouse")
    files = set()
    for i in range(10):
        scenario = family.scenario(i)
        files.add(scenario.params["course"]["file"].rsplit("/", 1)[-1])
        if scenario.params["course"]["file"].endswith("warehouse.toml"):
            assert scenario.problem.path == warehouse.path
            assert scenario.problem.section_v_max == warehouse.section_v_max
            assert scenario.problem.surface.mu == 0.8  # the family's floor, not the file's
    assert files == {"warehouse.toml"}  # payload's arcs (R 1.5 m, cap 2 m/s = v_max) are never braked for: re-drawn


# -- problem files as scenarios ----------------------------------------------
def test_scenario_from_problem():
    scenario = scenario_from_problem("paper-course")
    assert scenario.family == "problems" and scenario.index is None and scenario.name == "paper-course"
    assert scenario.problem == load_problem("paper-course")
    assert [p["where"] for p in scenario.params["patches"]] == ["given", "given"]
    # The wet stretch starts just after the first corner, the oil at the entry of the sweeping arc.
    first, oil = scenario.params["patches"]
    assert first["feature"] == 1 and first["rel_s"] > 0
    assert oil["feature"] == 6 and oil["radius"] == 2.5 and abs(oil["rel_s"]) < 1e-2
    json.dumps(scenario.params, allow_nan=False)
    assert scenario.fingerprint == fingerprint(read_toml(resolve_problem("paper-course")))


def test_scenario_from_problem_with_a_relative_body(tmp_path):
    from planmpc.loader import PROBLEMS_DIR

    (tmp_path / "cart.toml").write_text((PROBLEMS_DIR / "bodies" / "paper-cart.toml").read_text())
    (tmp_path / "p.toml").write_text('[robot]\nbody = "cart.toml"\n[path]\n[[path.sections]]\ntype = "line"\nlength = 3.0\n')
    scenario = scenario_from_problem(tmp_path / "p.toml")
    assert scenario.data["robot"]["body"] == str((tmp_path / "cart.toml").resolve())
    assert scenario.params["patches"] == [] and scenario.params["course"]["curves"] == 0
    out = write_scenario(scenario, tmp_path / "copy")
    assert load_problem(out) == scenario.problem


def test_a_scenario_is_hashable_and_its_problem_cached():
    scenario = load_family("loads").scenario(5)
    assert scenario.problem is scenario.problem
    assert isinstance(hash(scenario), int) and isinstance(hash(load_family("loads")), int)


def test_negative_index_is_an_error():
    with pytest.raises(ValueError):
        load_family("loads").scenario(-1)


def test_clearance_keeps_the_course_apart_from_itself(tmp_path):
    # Random turns of up to 170 deg wind courses back onto themselves; clearance re-draws those.
    body = """
        count = 10
        [[courses]]
        kind = "line-arc"
        curves = 4
        radius = [0.5, 1.5]
        turn_deg = [120.0, 170.0]
        turns = "random"
        line = [1.0, 3.0]
        clearance = {clearance}
        """
    loose = family_from_text(tmp_path, body.format(clearance=0.0), "loose")
    tight = family_from_text(tmp_path, body.format(clearance=1.0), "tight")

    def closest(problem):
        s = np.arange(0.0, problem.path.length, 0.02)
        p = problem.path.at(s)
        d = np.hypot(p.x[:, None] - p.x[None, :], p.y[:, None] - p.y[None, :])
        far = s[None, :] > s[:, None] + math.pi
        return float(d[far].min()) if far.any() else math.inf

    assert min(closest(loose.scenario(i).problem) for i in range(20)) < 1.0  # the check has something to do
    for i in range(20):
        scenario = tight.scenario(i)
        assert closest(scenario.problem) >= 1.0 - 0.05  # sampled every 0.1 m by the generator

"""Family files: every kind of bad input is one InputError line naming the file and the key."""

from __future__ import annotations

import textwrap

import pytest

from planmpc.errors import InputError
from planmpc.scenarios import bundled_families, load_family
from planmpc.scenarios.draws import Range
from planmpc.scenarios.family import LineArcCourse

GOOD = """
name = "t"
count = 3
[[courses]]
kind = "line-arc"
curves = [2, 3]
radius = [0.8, 2.0]
[[surface.patches]]
where = ["before_curve", "inside_curve"]
mu = [0.1, 0.3]
gap = 1.0
fraction = 0.5
"""


def load_text(tmp_path, text: str):
    file = tmp_path / "fam.toml"
    file.write_text(textwrap.dedent(text))
    return load_family(file)


def error_of(tmp_path, text: str) -> InputError:
    with pytest.raises(InputError) as info:
        load_text(tmp_path, text)
    err = info.value
    assert "\n" not in str(err)
    assert err.file == str(tmp_path / "fam.toml") and str(err).startswith(str(tmp_path / "fam.toml"))
    return err


def test_good_family_loads(tmp_path):
    family = load_text(tmp_path, GOOD)
    assert family.name == "t" and family.count == 3 and family.seeds == (0,)
    assert family.courses[0] == LineArcCourse(curves=family.courses[0].curves, radius=Range(0.8, 2.0))
    assert family.patches[0].gap == Range(1.0, 1.0)


@pytest.mark.parametrize(
    ("old", "new", "key", "hint"),
    [
        ("count = 3", "cuont = 3", "cuont", "did you mean 'count'?"),
        ('radius = [0.8, 2.0]', 'raduis = [0.8, 2.0]', "courses[0].raduis", "did you mean 'radius'?"),
        ("gap = 1.0", "gapp = 1.0", "surface.patches[0].gapp", "did you mean 'gap'?"),
        ('where = ["before_curve", "inside_curve"]', 'wher = ["before_curve", "inside_curve"]',
         "surface.patches[0].wher", "did you mean 'where'?"),
        ('kind = "line-arc"', 'kind = "line_arc"', "courses[0].kind", "did you mean 'line-arc'?"),
        ('where = ["before_curve", "inside_curve"]', 'where = ["before_corner", "inside_curve"]',
         "surface.patches[0].where", "did you mean 'before_curve'?"),
    ],
)
def test_misspellings_get_did_you_mean(tmp_path, old, new, key, hint):
    err = error_of(tmp_path, GOOD.replace(old, new))
    assert err.key == key and hint in err.message


@pytest.mark.parametrize(
    ("old", "new", "key", "expected"),
    [
        ("radius = [0.8, 2.0]", "radius = [2.0, 0.8]", "courses[0].radius", "lo <= hi"),
        ("radius = [0.8, 2.0]", "radius = [0.0, 2.0]", "courses[0].radius", "expected a number > 0"),
        ("radius = [0.8, 2.0]", "radius = [0.8, 2.0, 3.0]", "courses[0].radius", "[lo, hi]"),
        ("radius = [0.8, 2.0]", 'radius = "big"', "courses[0].radius", "expected a number"),
        ("curves = [2, 3]", "curves = [3, 2]", "courses[0].curves", "lo <= hi"),
        ("curves = [2, 3]", "curves = 2.5", "courses[0].curves", "whole number"),
        ("curves = [2, 3]", "curves = 0", "courses[0].curves", ">= 1"),
        ("mu = [0.1, 0.3]", "mu = [0.3, 0.1]", "surface.patches[0].mu", "lo <= hi"),
        ("fraction = 0.5", "fraction = 1.0", "surface.patches[0].fraction", "< 1"),
        ("count = 3", "count = 0", "count", ">= 1"),
        ("count = 3", "", "count", "missing"),
        ("count = 3", "count = 3\nseeds = []", "seeds", "non-empty"),
        ("gap = 1.0", "gap = 1.0\nshift = 0.5", "surface.patches[0].shift", "not used by where"),
        ("gap = 1.0", "gap = 1.0\nprobability = 1.5", "surface.patches[0].probability", "<= 1"),
    ],
)
def test_bad_values(tmp_path, old, new, key, expected):
    err = error_of(tmp_path, GOOD.replace(old, new))
    assert err.key == key and expected in err.message


def test_no_courses(tmp_path):
    err = error_of(tmp_path, "count = 1\n")
    assert err.key == "courses"


def test_impossible_placement_fails_naming_the_key(tmp_path):
    err = error_of(tmp_path, GOOD.replace("gap = 1.0", "gap = 100.0").replace('"inside_curve"', '"after_curve"').replace("fraction = 0.5", ""))
    assert err.key == "surface.patches[0].where" and "no valid scenario" in err.message


def test_braking_zone_on_courses_never_braked_for(tmp_path):
    # Radii >= 1 m: the caps omega_max R >= 2 m/s = v_max, so the profile never brakes for a curve.
    err = error_of(tmp_path, """
        count = 1
        [[courses]]
        kind = "line-arc"
        radius = [1.0, 3.0]
        [[surface.patches]]
        where = "braking_zone"
        mu = 0.1
        """)
    assert err.key == "surface.patches[0].where" and "braking" in err.message


def test_corner_radius_that_never_fits(tmp_path):
    err = error_of(tmp_path, """
        count = 1
        [[courses]]
        kind = "waypoints"
        legs = 4
        leg_length = [1.0, 2.0]
        turn_deg = 90
        corner_radius = [1.5, 3.0]
        """)
    assert err.key == "courses[0].corner_radius" and "fit" in err.message


def test_corner_radius_that_rarely_fits_gives_up_after_bounded_draws(tmp_path):
    # Tangents of 0.95-1 m at each end of legs of 1.9-1.95 m: a middle leg fits only when its leg is long and both
    # radii small, so eight legs almost never fit.
    err = error_of(tmp_path, """
        count = 1
        [[courses]]
        kind = "waypoints"
        legs = 8
        leg_length = [1.9, 1.95]
        turn_deg = 90
        corner_radius = [0.95, 1.0]
        """)
    assert err.key == "courses[0].corner_radius" and "50 draws" in err.message


def test_bad_pass_through_table_names_the_family_file(tmp_path):
    err = error_of(tmp_path, GOOD + "\n[robot]\nmass = -1.0\n")
    assert err.key == "robot.mass"
    err = error_of(tmp_path, GOOD + "\n[limits]\nv_maxx = 1.0\n")
    assert err.key == "limits.v_maxx" and "did you mean 'v_max'?" in err.message


def test_missing_problem_course_file(tmp_path):
    err = error_of(tmp_path, 'count = 1\n[[courses]]\nkind = "problems"\nfiles = ["nowhere.toml"]\n')
    assert err.key.startswith("courses[0].files[0]")
    err = error_of(tmp_path, 'count = 1\n[[courses]]\nkind = "problems"\nfiles = ["paper-corse"]\n')
    assert "did you mean 'paper-course'?" in err.message


def test_unknown_family_name():
    with pytest.raises(InputError, match="did you mean 'mixed'"):
        load_family("mixd")


def test_bundled_families_listed():
    assert set(bundled_families()) == {"ice-on-curves", "wet-braking-zones", "loads", "mixed"}

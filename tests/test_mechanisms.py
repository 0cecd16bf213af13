"""Every mechanism of the combined controller has a closed-loop bound that fails without it.

The cases are the bundled experiment problems, eight generated scenarios
of the training range (family indices 1000 and up; the sweep reports 0-199)
and three of the validation range (2600-2799) where a mechanism was found.
Each bound sits between the shipped controller's error and the error of the
controller with one mechanism removed (measured with the ``slip_overrides``,
``replan``, ``nmpc_settings`` and ``belief_settings`` options of
:func:`planmpc.control.registry.build_controller`), so the test of each
removal below fails if the mechanism stops mattering, and the case test fails
if the shipped controller loses what the mechanism gives.
"""

from __future__ import annotations

import dataclasses
import math
from functools import cache

import pytest

from planmpc.control.friction_belief import BeliefSettings
from planmpc.control.nmpc.settings import NmpcSettings
from planmpc.loader import load_problem
from planmpc.problem import Problem
from planmpc.scenarios.family import load_family
from planmpc.sim.result import SimResult
from planmpc.sim.simulator import simulate

#: Case -> bound (m) on combined's max error, seed 0. Measured (HPIPM at tolerance 1e-3, after 6854195):
#: paper-course 0.037, icy-arcs 0.019, ice-on-curves-1003 0.014, -1004 0.098, -1054 0.018, -1097 0.020,
#: wet-braking-zones-1000 0.023, mixed-1040 0.157, mixed-1047 0.016, mixed-1049 0.093, mixed-1053 0.261.
BOUNDS = {
    "paper-course": 0.05,
    "icy-arcs": 0.04,
    "ice-on-curves-1003": 0.02,
    "ice-on-curves-1004": 0.11,
    "ice-on-curves-1054": 0.04,
    "ice-on-curves-1097": 0.03,
    "wet-braking-zones-1000": 0.03,
    "mixed-1040": 0.20,
    "mixed-1047": 0.04,
    "mixed-1049": 0.10,
    "mixed-1053": 0.30,
    # The end of a run (771d533, d8d5fb0; tracker unit tests in test_nmpc): the robot comes to rest 0.18 m
    # past the goal after ice on the last metres (stopped short without the back-up; 0.178 m with it), and
    # 5 cm beside the goal (timed out shuffling there without the hold; 0.101 m with it).
    "mixed-2665": 0.21,
    "mixed-2603": 0.13,
}

#: Mechanism -> (case whose bound it holds, the options that remove it). Measured without it:
REMOVALS = {
    "slip-growth window test": ("icy-arcs", {"slip_overrides": {"window_floor": 1e9}}),  # timeout (0.177)
    "lateral-acceleration residual test": ("ice-on-curves-1004", {"slip_overrides": {"residual_floor": 1e9}}),  # 0.126
    "replanning": ("icy-arcs", {"replan": False}),  # 0.063
    "the belief's caution": ("icy-arcs", {"belief_settings": BeliefSettings(caution=0.0)}),  # 0.205
    "the NMPC's friction rows": ("icy-arcs", {"nmpc_settings": NmpcSettings(mu_margin=100.0)}),  # 0.687
    "the NMPC's sideslip prediction": ("ice-on-curves-1003", {"nmpc_settings": NmpcSettings(sideslip=False)}),  # 0.027
    "slip-compensated wheel references": ("ice-on-curves-1003", {"nmpc_settings": NmpcSettings(slip_compensation=False)}),  # 0.031
    "nominal friction in the first stages": ("ice-on-curves-1054", {"nmpc_settings": NmpcSettings(belief_stage=0)}),  # 0.087
    "caution in the curves after a patch": ("mixed-1040", {"hazard": False}),  # 0.732
    "caution in the curves while the floor is unproven": ("ice-on-curves-1097", {"hazard": {"unproven": None}}),  # 0.250
    "caution graded to the time left": ("mixed-1047", {"hazard": {"grade_steps": 0}}),  # 0.127
    "the nominal first stages only just after the belief changed": (
        "mixed-1049", {"nmpc_settings": NmpcSettings(belief_stage_hold=math.inf)}),  # 0.155
    "the offset's linear cost far from the path": ("mixed-1053", {"nmpc_settings": NmpcSettings(offset_scale=0.0)}),  # timeout (0.194)
}


@cache
def case(name: str) -> Problem:
    """A bundled problem, or a generated scenario ``<family>-<index>``."""
    if name in ("paper-course", "icy-arcs"):
        return load_problem(name)
    family, index = name.rsplit("-", 1)
    return load_family(family).scenario(int(index)).problem


@cache
def run(name: str, removal: str | None = None) -> SimResult:
    options = dict(REMOVALS[removal][1]) if removal else {}
    return simulate(case(name), "combined", seed=0, controller_options=options)


@pytest.mark.parametrize("name", sorted(BOUNDS))
def test_combined_holds_its_bound(name):
    r = run(name)
    assert r.completed, r.message
    assert r.error_max < BOUNDS[name], f"{name}: {r.error_max:.3f} m"
    assert r.mpc.failures == 0 or r.mpc.fallbacks == 0  # a failed solve now and then is handled; no fallback


@pytest.mark.parametrize("mechanism", sorted(REMOVALS))
def test_without_the_mechanism_the_bound_fails(mechanism):
    name = REMOVALS[mechanism][0]
    r = run(name, mechanism)
    assert not r.completed or r.error_max >= BOUNDS[name], f"{name} without {mechanism}: {r.error_max:.3f} m"


def test_a_belief_that_never_forgets_does_not_finish():
    # no fixed memory: a patch's belief kept for 100 m drives the rest of the course as ice, and too slowly
    r = simulate(case("paper-course"), "combined", seed=0, controller_options={"belief_settings": BeliefSettings(relaxation_length=100.0)})
    assert not r.completed and r.status.value == "timeout"
    assert dataclasses.replace(BeliefSettings(), relaxation_length=3.0) == BeliefSettings()  # the shipped default


def test_a_robot_that_slid_far_past_the_goal_backs_up_in_time():
    # mixed-2741: ice on the path's last metre; nmpc, braking for the goal at the nominal floor's rate, slides
    # 0.5 m past it. Backing up at v_min (-0.1 m/s) runs into the time limit; at up to v_reverse it completes.
    problem = case("mixed-2741")
    r = simulate(problem, "nmpc", seed=0)
    assert r.completed, r.message
    assert r.mpc.failures == 0
    slow = simulate(problem, "nmpc", seed=0, controller_options={"nmpc_settings": NmpcSettings(v_reverse=0.1)})
    assert not slow.completed and slow.status.value == "timeout"


@pytest.mark.parametrize("name", ["mixed-2866", "loads-2931"])
def test_an_initial_state_outside_the_bounds_never_makes_a_solve_infeasible(name):
    # mixed-2866: back within the goal's tolerance while still reversing faster than v_min (4 failed solves);
    # loads-2931: a slide under a load spins the robot past omega_max (3 failed solves). Now none.
    r = simulate(case(name), "nmpc", seed=0)
    assert r.completed and r.mpc.failures == 0, (r.message, r.mpc.failures)

"""The unit of work of a sweep: the bound a run is judged against (sweep/tasks.py, ``bound_record``)."""

from __future__ import annotations

from planmpc.clairvoyant import BoundOptions, EntryState, clairvoyant_bound
from planmpc.scenarios import load_family
from planmpc.sweep.tasks import bound_record


def test_the_sweeps_bound_holds_where_the_no_slip_model_is_beaten():
    # ice-on-curves-0145: nmpc and combined both erred 0.03685 m (seed 0, commit 1bbc382), from the entry
    # state below; the planners' no-slip model bounded them by 0.0398 m (a bound a sliding plant beats),
    # the free-sliding relaxation the sweep now uses must not be above the run
    problem = load_family("ice-on-curves").scenario(145).problem
    entry = EntryState(
        speed=1.7575554038900278,
        yaw_rate=0.992987809953771,
        offset=0.03535792649783788,
        heading_error=0.05389442638768038,
        lateral_velocity=-0.03677022237270785,
    )
    record = bound_record(problem, entry)
    assert record["status"] == "solved" and record["model"] == "free"
    assert 0.0 < record["bound"] <= 0.03685 + 1e-3
    no_slip = clairvoyant_bound(problem, entry=entry, options=BoundOptions(sideslip="none", motion_limits=True))
    assert no_slip.value > 0.03685 + 1e-3  # what the sweep's bound used to be


def test_a_run_at_rest_on_a_patch_is_bounded_by_its_offset():
    # ice-on-curves-0042's patch starts where the path does: the robot touches it at rest, where the
    # programs along s (ds/dt >= v_min) cannot start; the bound is then what no controller can undo
    problem = load_family("ice-on-curves").scenario(42).problem
    assert problem.surface.patches[0].s_start == 0.0
    record = bound_record(problem, EntryState(speed=1e-3, yaw_rate=0.0, offset=-0.004))
    assert record["status"] == "offset" and record["model"] == "entry-offset"
    assert record["bound"] == 0.004 and "v_min" in record["message"]

"""Loads put on a moving robot: the inelastic impact of a load that arrives at rest.

By default (``[sim] load_pickup = "moving"``) a load arrives moving with the
robot, so that only the mass properties change: that is what the planners
assume, who plan no speed change at a load's at_s. With ``load_pickup =
"at_rest"`` it arrives without horizontal velocity (dropped on by a loader, or placed by a
person standing still) and sticks at once: an inelastic impact, short
against every other time scale, so no contact force of the floor (bounded by
mu N) transmits an impulse during it. Robot plus load then keep their linear
momentum and their angular momentum about any fixed point. The wheels'
rotation, the armature currents and the tyres' slip states are internal to
the robot and do not jump; the wheels then slip until the tyres have brought
the body back to their speed. A load lifted off keeps the robot's velocity:
no impulse. With ``load_pickup = "moving"`` the load arrives moving with the
robot (matched velocity), and only the mass properties change.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..body import Load, MassProperties


def pickup_velocity(
    u: float, v: float, r: float, before: MassProperties, added: Sequence[Load]
) -> tuple[float, float, float]:
    """Body-frame velocity (u, v, r) of the reference point right after ``added`` loads (at rest) stick.

    Parameters
    ----------
    u, v
        Velocity of the reference point (body origin) before, body frame (m/s).
    r
        Yaw rate before (rad/s).
    before
        Mass properties before the pickup (robot and the loads already on board).
    added
        The loads that arrive, at rest.

    Returns
    -------
    (u, v, r)
        After the impact: linear momentum ``m v_G`` and the angular momentum
        about the new CoG are those of the robot before (the loads bring none).
    """
    if not added:
        return u, v, r
    after = before.combine([load.mass_properties for load in added])
    m0, (cx, cy, _) = before.mass, before.cog
    nx, ny = after.cog[0], after.cog[1]
    vgx, vgy = u - r * cy, v + r * cx  # CoG velocity before
    h = before.yaw_inertia * r + m0 * ((cx - nx) * vgy - (cy - ny) * vgx)
    r1 = h / after.yaw_inertia
    wx, wy = m0 * vgx / after.mass, m0 * vgy / after.mass
    return wx + r1 * ny, wy - r1 * nx, r1

"""Run planmpc's controllers in your own loop, on your own plant.

Here "your plant" is a deliberately simple model written in a few lines: each
driven wheel a first-order DC motor (speed follows voltage with a 0.14 s time
constant, 0.7 V per rad/s of back-EMF), the body rolling without slip, a pose
fix at 20 Hz, a gyro and an accelerometer. Replace ``SimplePlant`` by your
robot's driver and sensors: the loop stays the same.

It prints, for the low level and the combined controller, the largest
distance to the path and the final distance to the goal. The low level has
no position feedback: on a plant whose wheels respond unlike the model it
was built for, its error grows; the combined controller closes the loop on
the pose and stays on the path.

Run: ``python examples/own_loop.py`` (about 10 s: the first NMPC of a
process is built, and compiled once if a C compiler is there).
"""

from __future__ import annotations

import math

import planmpc
from planmpc.api import ControllerName


class SimplePlant:
    """A differential-drive robot without slip whose wheels follow their motor voltages (first order)."""

    def __init__(self, problem: planmpc.Problem, period: float) -> None:
        robot = problem.robot
        self.radius, self.track = robot.wheel_radius, robot.track
        self.gain = 1.0 / robot.motor.emf_constant_wheel  # rad/s per V at steady state
        self.tau = 0.14  # s
        self.period = period
        start = problem.path.start
        self.x, self.y, self.heading = start.x, start.y, start.heading
        self.omega_r = self.omega_l = 0.0
        self.u = self.r = self.du = 0.0

    def advance(self, volt_r: float, volt_l: float) -> None:
        """Hold the voltages for one period (exact first-order step, then the kinematics)."""
        decay = math.exp(-self.period / self.tau)
        target_r, target_l = self.gain * volt_r, self.gain * volt_l
        self.omega_r = target_r + (self.omega_r - target_r) * decay
        self.omega_l = target_l + (self.omega_l - target_l) * decay
        self.u = self.radius * (self.omega_r + self.omega_l) / 2
        # the acceleration at this instant, as an accelerometer reads it (the voltages still applied)
        self.du = self.radius * ((target_r - self.omega_r) + (target_l - self.omega_l)) / (2 * self.tau)
        r_new = self.radius * (self.omega_r - self.omega_l) / self.track
        self.heading += 0.5 * (self.r + r_new) * self.period
        self.r = r_new
        self.x += self.u * math.cos(self.heading) * self.period
        self.y += self.u * math.sin(self.heading) * self.period

    def read(self, t: float, with_pose: bool) -> planmpc.Reading:
        """What the sensors read now (noise-free here)."""
        return planmpc.Reading(
            t=t,
            omega_right=self.omega_r,
            omega_left=self.omega_l,
            gyro=self.r,
            accel_x=self.du,
            accel_y=self.u * self.r,
            pose=(self.x, self.y, self.heading) if with_pose else None,
        )


def run(problem: planmpc.Problem, name: ControllerName) -> tuple[float, float]:
    """Drive ``problem`` with controller ``name``; the largest distance to the path and the final one to the goal (m)."""
    controller = planmpc.RobotController(problem, controller=name)
    plant = SimplePlant(problem, controller.period)
    pose_every = round(1.0 / (20.0 * controller.period))  # a 20 Hz position fix
    worst = 0.0
    steps = int(controller.horizon / controller.period)
    for k in range(steps):
        t = k * controller.period
        command = controller.step(plant.read(t, with_pose=k % pose_every == 0))
        plant.advance(command.voltage_right, command.voltage_left)
        offset = float(problem.path.project([[plant.x, plant.y]]).distance[0])
        worst = max(worst, offset)
        if controller.finished:
            break
    goal = problem.path.end
    return worst, math.hypot(plant.x - goal.x, plant.y - goal.y)


def main() -> None:
    problem = planmpc.load_problem("paper-fig4")
    names: tuple[ControllerName, ...] = ("low", "combined")
    for name in names:
        worst, final = run(problem, name)
        print(f"{name:>8}: largest distance to the path {worst:.3f} m, {final:.3f} m from the goal at the end")


if __name__ == "__main__":
    main()

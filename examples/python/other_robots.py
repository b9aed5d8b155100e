"""Walk every shipped robot under the paper's three controllers, and design a gait for one.

Each shipped robot (bp.robots(): a three-link walker, RABBIT, a seven-link robot with a tarsus)
has a shipped gait; bp.make_controller on its RobotModel gives a RobotController that bp.simulate
runs on the RobotSimulator, from the case studies' off-orbit start. A robot description file of
your own goes the same way: bp.RobotModel.from_file(path), then gait_design.design_gait.

    python examples/python/other_robots.py
"""
from __future__ import annotations

import bipedpbc as bp
from bipedpbc.gait_design import DesignSpec, design_gait, verify_gait

LAWS = ("ida-pbc", "pbc", "io-lin")


def walk(name: str) -> None:
    gait = bp.Gait.default(name)
    if isinstance(gait, bp.RobotGait):  # the others than RABBIT
        robot = bp.RobotModel(gait.robot)
        for law in LAWS:
            r = bp.simulate(bp.make_controller(law, robot, gait), steps=20)
            last = r.steps[-1]
            print(f"{name:10s} {law:7s}: {r.status}, last step T = {last['period']:.4f} s "
                  f"(gait {gait.period:.4f}), S = {last['length']:.4f} m (gait {gait.step_length:.4f})")
    elif isinstance(gait, bp.Gait):  # RABBIT, on its hand-tuned Model and Simulator
        model = bp.Model(gait.parameters)
        for law in LAWS:
            r = bp.simulate(bp.make_controller(law, model, gait), steps=20)
            print(f"{name:10s} {law:7s}: {r.status}, last step T = {r.steps[-1]['period']:.4f} s")


def design_three_link() -> None:
    """The three-link walker's gait at T = 0.6 s, S = 0.6 m (about 2 s), checked on a fine grid."""
    model = bp.RobotModel.from_file(bp.robots()["three_link"])
    spec = DesignSpec(period=0.6, step_length=0.6, torque_limits=(150.0, 150.0))
    gait = design_gait(model, spec, progress=lambda line: None)
    bad = [check for check, c in verify_gait(model, gait, spec).items() if not c["ok"]]
    print(f"three_link gait designed: T = {gait.period:.6f} s, S = {gait.step_length:.6f} m, "
          + ("every check passes" if not bad else f"failing: {', '.join(bad)}"))


if __name__ == "__main__":
    for robot_name in bp.robots():
        walk(robot_name)
    design_three_link()

"""A control law written in Python: a PD on the virtual constraints, in numpy.

Subclass bp.Controller, call super().__init__(model, gait, name) and define torque(self, q, dq);
bp.simulate (and the command line's studies) run it like the built-in laws. The C++ registry has
the same law as "pd" (controllers.cpp, OutputPd): this file checks that both give the same walk.

    python examples/python/python_controller.py
"""
from __future__ import annotations

import numpy as np

import bipedpbc as bp


class NumpyPd(bp.Controller):
    """u = -Kp y - Kd dy with y = q_a - h_d(theta(q)): no model, no feedforward."""

    def __init__(self, model: bp.Model, gait: bp.Gait, kp: np.ndarray, kd: np.ndarray) -> None:
        super().__init__(model, gait, "numpy-pd")
        self.kp, self.kd = np.asarray(kp, float), np.asarray(kd, float)

    def torque(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        theta = self.model.theta(q)
        dtheta = float(self.model.theta_gradient(q) @ dq)
        hd, dhd, _ = self.gait.desired(theta)
        y = q[:4] - hd
        dy = dq[:4] - dhd * dtheta
        u: np.ndarray = -self.kp @ y - self.kd @ dy  # named: mypy --strict reads the product as Any
        return u


def main() -> None:
    gait = bp.Gait.default()
    model = bp.Model(gait.parameters)
    gains = bp.controller_gains("pd", gait)  # the registry's default gains of its own PD
    mine = bp.simulate(NumpyPd(model, gait, gains["Kp"], gains["Kd"]), steps=10)
    builtin = bp.simulate(bp.make_controller("pd", model, gait), steps=10)
    for name, r in (("numpy-pd", mine), ("pd (C++)", builtin)):
        print(f"{name:9s} {r.status}: last period {r.steps[-1]['period']:.6f} s, length {r.steps[-1]['length']:.6f} m")


if __name__ == "__main__":
    main()

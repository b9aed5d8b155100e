"""Full-order stability of the closed-loop walker: the Poincare map on the post-impact section,
its fixed point (Newton) and the eigenvalues of its Jacobian (central finite differences).

The section is the set of states right after an impact, {swing foot on the ground}: 9-dimensional
in the 10-dimensional state. Perturbations are taken along a basis of its tangent space (joint
velocities, and configuration changes that keep the swing foot on the ground to first order), so
the Jacobian is 9 x 9 and has no artificial zero eigenvalue. The map is evaluated with continuous
control by default: with a zero-order hold the map also depends on the phase of the sampling clock.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from ._core import Controller, Model, SimulationOptions, Simulator, ZeroDynamics


class PoincareError(RuntimeError):
    """A step from the section did not end in a valid impact."""


@dataclass
class PoincareAnalysis:
    fixed_point: np.ndarray      # (10,) post-impact state (q, dq)
    residual: float              # |P(x*) - x*|
    jacobian: np.ndarray         # (9, 9) in section coordinates
    eigenvalues: np.ndarray      # sorted by modulus, largest first
    spectral_radius: float
    newton_iterations: int


def poincare_map(controller: Controller, x: np.ndarray, plant: Optional[Model] = None,
                 control_period: float = 0.0, rtol: float = 1e-11) -> np.ndarray:
    """The post-impact state after one step from the post-impact state x = (q, dq)."""
    plant = plant or Model(controller.gait.parameters)
    opt = SimulationOptions()
    opt.steps, opt.control_period, opt.record = 1, control_period, False
    opt.rtol = opt.atol = rtol
    sim = Simulator(plant, controller, opt)
    sim.reset(x[:5], x[5:])
    sim.run()
    if sim.outcome.name != "completed":
        raise PoincareError(f"step from the section ended: {sim.outcome.name} ({sim.reason})")
    s = sim.steps[0]
    return np.concatenate([s.q_plus, s.dq_plus])


def orbit_post_impact_state(model: Model, gait) -> np.ndarray:
    """The hybrid zero dynamics' post-impact state: the fixed point for the nominal model."""
    a = ZeroDynamics(model, gait, 64).analysis
    return np.concatenate([a.impact.q_plus, a.impact.dq_plus])


def _section_basis(model: Model, q: np.ndarray) -> np.ndarray:
    """10 x 9 basis of the section's tangent space at configuration q."""
    jz = model.swing_foot_jacobian(q)[1]            # d(swing-foot height)/dq
    _, _, vt = np.linalg.svd(jz[None, :])
    null_q = vt[1:].T                               # 5 x 4, orthonormal, jz . null_q = 0
    basis = np.zeros((10, 9))
    basis[:5, :4] = null_q
    basis[5:, 4:] = np.eye(5)
    return basis


def analyse_poincare(controller: Controller, plant: Optional[Model] = None, x0: Optional[np.ndarray] = None,
                     control_period: float = 0.0, eps: float = 1e-6, newton_steps: int = 8,
                     tol: float = 1e-10) -> PoincareAnalysis:
    """Fixed point of the closed-loop Poincare map (Newton from x0, default the HZD orbit's
    post-impact state) and the eigenvalues of its Jacobian."""
    plant = plant or Model(controller.gait.parameters)
    x = orbit_post_impact_state(plant, controller.gait) if x0 is None else np.asarray(x0, float).copy()
    P = lambda y: poincare_map(controller, y, plant, control_period)  # noqa: E731

    def jacobian(xs):
        B = _section_basis(plant, xs[:5])
        cols = [(P(xs + eps * B[:, i]) - P(xs - eps * B[:, i])) / (2 * eps) for i in range(9)]
        return np.linalg.lstsq(B, np.array(cols).T, rcond=None)[0], B

    it = 0
    r = P(x) - x
    while np.linalg.norm(r) > tol and it < newton_steps:
        J, B = jacobian(x)
        # Newton on the section coordinates: (J - I) d = -B^+ r
        d = np.linalg.solve(J - np.eye(9), -np.linalg.lstsq(B, r, rcond=None)[0])
        x = x + B @ d
        r = P(x) - x
        it += 1
    J, _ = jacobian(x)
    ev = np.linalg.eigvals(J)
    ev = ev[np.argsort(-np.abs(ev))]
    return PoincareAnalysis(x, float(np.linalg.norm(r)), J, ev, float(np.abs(ev[0])), it)

"""Closed-loop simulation from Python: controller construction by name, initial states, and
`simulate`, which runs the C++ hybrid simulator (CVODE, impacts by root-finding) and returns
numpy arrays plus per-step records. `SimulationResult.save` writes the files of DESIGN §6:
summary.json and trajectory.npz."""
from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import numpy as np

from . import _core
from ._core import (Controller, Gait, IdaPbc, IoLinearization, Model, Outcome, PassivityHzd,
                    SimulationOptions, Simulator, ZeroDynamics)

CONTROLLERS = ("ida-pbc", "pbc", "io-lin")

# Default gains. IDA-PBC: the paper's R1 = R2 = 200 I. The two reference controllers are tuned
# for nominal behaviour similar to IDA-PBC: the output error falls 100x in the same ~35 ms of the
# first step (docs/controllers.md). IO-lin: double pole at -200 (Kp = 200^2, Kd = 2*200).
# [6]: Kp = w^2 Mbar*, Kd = 2 w Mbar* with w = 200 rad/s and Mbar* the reduced inertia at the
# gait's mid-step on the nominal robot, so that Mbar ddy + Kd dy + Kp y = 0 has the same poles.
PBC_OMEGA = _core.PBC_OMEGA
DEFAULT_GAINS: Dict[str, Dict[str, object]] = {
    "ida-pbc": {"R1": 200.0, "R2": 200.0},
    "pbc": {"Kp": None, "Kd": None},   # None: from PBC_OMEGA and the gait (pbc_gains)
    "io-lin": {"Kp": 40000.0, "Kd": 400.0},
}


def pbc_gains(gait: Gait, omega: float = PBC_OMEGA):
    """(Kp, Kd) = (w^2 Mbar*, 2 w Mbar*), Mbar* = M_aa - M_au M_ua / M_uu at the gait's mid-step
    configuration of the robot the gait was designed for (the library's bipedpbc::pbc_gains)."""
    return _core.pbc_gains(gait, omega)


# Case study I initial condition (docs/case_study_1.md): start right after an impact at theta+,
# joints off the gait by Q_OFFSET (rad) and the velocity at VELOCITY_SCALE times the orbit's.
Q_OFFSET = (0.02, -0.02, 0.03, 0.05)
VELOCITY_SCALE = 0.9


def make_controller(name: str, model: Model, gait: Gait, **gains) -> Controller:
    """Builds a controller by its command-line name with DEFAULT_GAINS, overridden by `gains`."""
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}; choose one of {', '.join(CONTROLLERS)}")
    unknown = set(gains) - set(DEFAULT_GAINS[name])
    if unknown:
        raise ValueError(f"controller {name} has no gain(s) {sorted(unknown)}; its gains are {sorted(DEFAULT_GAINS[name])}")
    g = {**DEFAULT_GAINS[name], **gains}
    if name == "ida-pbc":
        return IdaPbc(model, gait, g["R1"], g["R2"])
    if name == "pbc":
        if g["Kp"] is None or g["Kd"] is None:
            kp, kd = pbc_gains(gait)
            g["Kp"] = kp if g["Kp"] is None else g["Kp"]
            g["Kd"] = kd if g["Kd"] is None else g["Kd"]
        return PassivityHzd(model, gait, g["Kp"], g["Kd"])
    return IoLinearization(model, gait, g["Kp"], g["Kd"])


def orbit_state(model: Model, gait: Gait, theta: Optional[float] = None):
    """(q, dq) on the gait's periodic orbit at theta (default theta+, right after an impact)."""
    s = ZeroDynamics(model, gait).sample_at_thetas([gait.theta_plus if theta is None else theta])
    return s["q"][0].copy(), s["dq"][0].copy()


def off_orbit_state(model: Model, gait: Gait, q_offset: Sequence[float] = Q_OFFSET,
                    velocity_scale: float = VELOCITY_SCALE):
    """The documented off-orbit initial condition of the case studies."""
    q, dq = orbit_state(model, gait)
    q[:4] += np.asarray(q_offset, dtype=float)
    return q, dq * velocity_scale


@dataclass
class SimulationResult:
    status: str                  # completed, fell, invalid_impact, solver_failure
    reason: str
    controller: str
    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    u: np.ndarray
    step: np.ndarray
    lyapunov: np.ndarray
    hip_x: np.ndarray
    steps: List[dict] = field(default_factory=list)
    solver_flag: int = 0
    solver_steps: int = 0
    rhs_evaluations: int = 0
    solver_restarts: int = 0
    wall_time: float = 0.0
    settings: dict = field(default_factory=dict)

    def summary(self) -> dict:
        """The content of summary.json."""
        return {
            "status": self.status, "reason": self.reason, "controller": self.controller,
            "steps_completed": len(self.steps),
            "steps": [{k: s[k] for k in ("index", "period", "length", "lyapunov_at_impact", "lyapunov_before_impact",
                                        "t_impact", "impulse", "liftoff_velocity")} for s in self.steps],
            "solver": {"flag": self.solver_flag, "steps": self.solver_steps, "rhs_evaluations": self.rhs_evaluations,
                       "restarts": self.solver_restarts, "wall_time_s": self.wall_time},
            "settings": self.settings,
        }

    def save(self, out_dir) -> Path:
        """Writes out_dir/summary.json and out_dir/trajectory.npz."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "summary.json").write_text(json.dumps(self.summary(), indent=2) + "\n")
        np.savez(out / "trajectory.npz", t=self.t, q=self.q, dq=self.dq, u=self.u, step=self.step,
                 lyapunov=self.lyapunov, hip_x=self.hip_x)
        return out


def simulate(controller: Controller, q0=None, dq0=None, *, plant: Optional[Model] = None, steps: int = 20,
             control_period: float = 1e-3, rtol: float = 1e-8, atol: float = 1e-8,
             enforce_friction: bool = False, friction: float = 0.6, unilateral_contact: bool = True,
             record: bool = True, restart_at_samples: bool = False) -> SimulationResult:
    """Simulates the closed loop for `steps` steps. The plant defaults to the gait's own robot
    (nominal); the controller keeps its own model. (q0, dq0) default to the off-orbit initial
    condition of the case studies. control_period = 0 means continuous control. With
    unilateral_contact=False a stance foot that would have to pull on the ground is not a fall
    (the paper's simulations do not check it). restart_at_samples=True restarts CVODE at every
    control instant instead of carrying its history across (slower; docs/simulation.md)."""
    gait = controller.gait
    plant = plant or Model(gait.parameters)
    if q0 is None or dq0 is None:
        q_init, dq_init = off_orbit_state(plant, gait)
        q0 = q_init if q0 is None else q0
        dq0 = dq_init if dq0 is None else dq0
    opt = SimulationOptions()
    opt.steps, opt.control_period, opt.rtol, opt.atol = steps, control_period, rtol, atol
    opt.enforce_friction, opt.friction, opt.record = enforce_friction, friction, record
    opt.unilateral_contact = unilateral_contact
    opt.restart_at_samples = restart_at_samples
    sim = Simulator(plant, controller, opt)
    sim.reset(q0, dq0)
    started = time.perf_counter()
    sim.run()
    wall = time.perf_counter() - started
    tr = sim.trajectory()
    records = [{
        "index": s.index, "t_start": s.t_start, "t_impact": s.t_impact, "period": s.period, "length": s.length,
        "lyapunov_at_impact": s.lyapunov_after, "lyapunov_before_impact": s.lyapunov_before,
        "impulse": s.impulse.tolist(), "liftoff_velocity": s.liftoff_velocity.tolist(),
        "q_minus": s.q_minus.tolist(), "dq_minus": s.dq_minus.tolist(),
    } for s in sim.steps]
    return SimulationResult(
        status=sim.outcome.name, reason=sim.reason, controller=controller.name,
        t=tr["t"], q=tr["q"], dq=tr["dq"], u=tr["u"], step=tr["step"], lyapunov=tr["lyapunov"], hip_x=tr["hip_x"],
        steps=records, solver_flag=sim.solver_flag, solver_steps=sim.solver_steps,
        rhs_evaluations=sim.rhs_evaluations, solver_restarts=sim.solver_restarts, wall_time=wall,
        settings={"steps": steps, "control_period": control_period, "rtol": rtol, "atol": atol,
                  "enforce_friction": enforce_friction, "friction": friction, "unilateral_contact": unilateral_contact,
                  "restart_at_samples": restart_at_samples,
                  "q0": np.asarray(q0, float).tolist(), "dq0": np.asarray(dq0, float).tolist()})

"""Closed-loop simulation from Python: `simulate` runs the C++ hybrid simulator (CVODE, impacts by
root-finding) and returns numpy arrays plus per-step records; `SimulationResult.save` writes
summary.json and trajectory.npz (docs/files.md). Controllers by name, their default gains and the
case-study start come from the library's setup layer (bipedpbc/setup.hpp), the simulation defaults
from its SimulationOptions: nothing here restates them."""
from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional, Union, overload

import numpy as np

from . import _core
from .files import json_text, run_folder, write_text, write_with
from ._core import (CASE_STUDY_Q_OFFSET, CASE_STUDY_VELOCITY_SCALE, DEFAULT_RATE, PBC_OMEGA, Controller, Error, Gait,
                    Model, RobotGait, RobotLaw, RobotModel, RobotSimulator, SimulationOptions, Simulator,
                    controller_gains, gait_file_dof, off_orbit_state, orbit_state, pbc_gains)

#: The built-in laws, in the registry's order: name, summary, gain names, what the tuning rate sets.
REGISTRY: List[dict] = _core.controller_registry()
CONTROLLERS = tuple(spec["name"] for spec in REGISTRY)
SIMULATORS = ("rigid", "mujoco")
VELOCITIES = ("exact", "difference", "filtered")  # SensingOptions.velocity (hardware.hpp)
# Per step in summary.json; the MuJoCo plant adds the soft contact's peak stance force (N), the
# stance foot's slip (m) and the time both feet were off the ground (s).
STEP_KEYS = ("index", "period", "length", "lyapunov_at_impact", "lyapunov_before_impact", "t_impact", "impulse",
             "liftoff_velocity", "peak_stance_force", "stance_slip", "airborne")
_DEFAULTS = SimulationOptions()
_ACT, _SENSE = _DEFAULTS.actuators, _DEFAULTS.sensing

__all__ = ["CASE_STUDY_Q_OFFSET", "CASE_STUDY_VELOCITY_SCALE", "CONTROLLERS", "DEFAULT_RATE", "Interrupted", "PBC_OMEGA",
           "REGISTRY", "RobotController", "SimulationResult", "controller_gains", "load_gait", "make_controller", "off_orbit_state",
           "orbit_state", "pbc_gains", "simulate"]


class RobotController:
    """A law of the registry on any robot: a RobotLaw with the RobotGait it tracks, its gains by the
    registry's rules (RABBIT's Model takes bp.Controller instead). `simulate` runs it on the
    RobotSimulator."""

    def __init__(self, name: str, model: RobotModel, gait: RobotGait, gains: Optional[dict] = None):
        if not isinstance(model, RobotModel) or not isinstance(gait, RobotGait):
            raise TypeError("RobotController: model must be a bp.RobotModel and gait a bp.RobotGait")
        k1, k2 = _core.robot_gains(name, model, gait)  # an unknown name: the registry's error
        names = next(spec["gains"] for spec in REGISTRY if spec["name"] == name)
        given = dict(zip(names, (k1, k2)))
        for key, value in (gains or {}).items():
            if key not in given:
                raise Error(f"controller {name} has no gain '{key}'; its gains are {', '.join(names)}")
            v = np.asarray(value, dtype=float)
            given[key] = v * np.eye(model.dof - 1) if v.ndim == 0 else v
        self.name, self.model, self.gait, self.gains = name, model, gait, given
        self.law = RobotLaw(model, name, gait.alpha, gait.theta_plus, gait.theta_minus, *given.values())

    def compute(self, q, dq) -> dict:
        """u, y, dy, lyapunov and lyapunov_rate at (q, dq)."""
        return self.law.compute(q, dq)

    def __repr__(self) -> str:
        return f"RobotController({self.name!r}, {self.model.description.name!r})"


@overload
def make_controller(name: str, model: Model, gait: Gait, **gains: Any) -> Controller: ...
@overload
def make_controller(name: str, model: RobotModel, gait: RobotGait, **gains: Any) -> RobotController: ...


def make_controller(name: str, model: Union[Model, RobotModel], gait: Union[Gait, RobotGait],
                    **gains: Any) -> Union[Controller, RobotController]:
    """The law `name` (one of CONTROLLERS) with its default gains, each overridden by a keyword
    (a scalar k means k I, or an (N-1) x (N-1) matrix): make_controller("ida-pbc", model, gait, R1=100).
    On a RobotModel (any robot but RABBIT's Model) it is a RobotController."""
    if isinstance(model, RobotModel):
        return RobotController(name, model, gait, gains)
    return _core.make_controller(name, model, gait, gains)


def load_gait(path) -> Union[Gait, RobotGait]:
    """The gait file at path: a Gait for RABBIT's form ("parameters"), a RobotGait for one with a
    robot description ("robot")."""
    return RobotGait.load(path) if gait_file_dof(path) else Gait.load(path)


@dataclass
class SimulationResult:
    status: str                  # completed, fell, invalid_impact, solver_failure; interrupted (see Interrupted)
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
    peak_torque: float = 0.0          # max |u_i| applied over the control instants, N m
    peak_friction_ratio: float = 0.0  # max |F_t| / F_n of the stance foot at the instants
    saturated_fraction: float = 0.0   # share of the instants with some joint at the torque limit
    settings: dict = field(default_factory=dict)

    def __repr__(self) -> str:
        return (f"SimulationResult({self.status}, {self.controller}, {len(self.steps)} steps, "
                f"{self.t[-1] if len(self.t) else 0.0:.3f} s, {len(self.t)} samples, peak torque {self.peak_torque:.1f} N m)")

    def summary(self) -> dict:
        """The content of summary.json."""
        return {
            "status": self.status, "reason": self.reason, "controller": self.controller,
            "steps_completed": len(self.steps),
            "peak_torque": self.peak_torque, "peak_friction_ratio": self.peak_friction_ratio,
            "saturated_fraction": self.saturated_fraction,
            "steps": [{k: s[k] for k in STEP_KEYS if k in s} for s in self.steps],
            "solver": {"flag": self.solver_flag, "steps": self.solver_steps, "rhs_evaluations": self.rhs_evaluations,
                       "restarts": self.solver_restarts, "wall_time_s": self.wall_time},
            "settings": self.settings,
        }

    def save(self, out_dir) -> Path:
        """Writes out_dir/summary.json and out_dir/trajectory.npz, each whole or not at all, then
        out_dir/manifest.json (files.run_folder; inside a run of that folder, its manifest)."""
        out = Path(out_dir)
        with run_folder(out, self.settings, command="simulate"):
            write_text(out / "summary.json", json_text(self.summary()))
            write_with(out / "trajectory.npz", lambda tmp: np.savez(
                tmp, t=self.t, q=self.q, dq=self.dq, u=self.u, step=self.step, lyapunov=self.lyapunov,
                hip_x=self.hip_x))
        return out


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during `simulate`: still a KeyboardInterrupt (a loop of runs stops), carrying the
    run so far as `.result` (status "interrupted"), as whole as any other result."""

    def __init__(self, result: SimulationResult):
        super().__init__(result.reason)
        self.result = result


def simulate(controller: Union[Controller, RobotController], q0=None, dq0=None, *, plant: Optional[Model] = None,
             steps: int = _DEFAULTS.steps, control_period: float = _DEFAULTS.control_period,
             rtol: float = _DEFAULTS.rtol, atol: float = _DEFAULTS.atol,
             enforce_friction: bool = _DEFAULTS.enforce_friction, friction: float = _DEFAULTS.friction,
             unilateral_contact: bool = _DEFAULTS.unilateral_contact, record: bool = _DEFAULTS.record,
             restart_at_samples: bool = _DEFAULTS.restart_at_samples,
             torque_limit: float = _ACT.torque_limit, rate_limit: float = _ACT.rate_limit,
             motor_time_constant: float = _ACT.time_constant, mu: Optional[float] = None,
             encoder_resolution: float = _SENSE.encoder_resolution, noise_std: float = _SENSE.noise_std,
             noise_seed: int = _SENSE.noise_seed, delay_samples: int = _SENSE.delay_samples,
             velocity: str = _SENSE.velocity, velocity_cutoff: float = _SENSE.velocity_cutoff,
             simulator: str = "rigid", contact=None, record_every: int = _DEFAULTS.record_every,
             stream=None) -> SimulationResult:
    """Simulates the closed loop for `steps` steps. The plant defaults to the gait's own robot
    (nominal); the controller keeps its own model. (q0, dq0) default to the off-orbit initial
    condition of the case studies. control_period = 0 means continuous control. With
    unilateral_contact=False a stance foot that would have to pull on the ground is not a fall
    (the paper's simulations do not check it). restart_at_samples=True restarts CVODE at every
    control instant instead of carrying its history across (slower; docs/simulation.md). A
    controller written in Python (a bp.Controller subclass) runs the same way; an exception in
    its torque() ends the run and is raised here.

    Real-robot conditions (docs/hardware.md; all off by default, 0 = off): the motors'
    torque_limit (N m), rate_limit (N m/s) and motor_time_constant (s); mu enforces the friction
    cone with that coefficient (as enforce_friction=True, friction=mu); the sensors'
    encoder_resolution (rad), noise_std (rad, seeded by noise_seed), delay_samples and the
    velocity the controller sees ("exact", "difference" or "filtered" at velocity_cutoff rad/s).

    simulator="mujoco" runs the same closed loop on MuJoCo's soft contact instead of the rigid
    impacts (docs/mujoco.md; `contact` a bipedpbc.mujoco_plant.MujocoContact, default the
    measured closest to the rigid model).

    record_every=k keeps every k-th sample (the start, the impacts and a fall always). stream=DIR
    writes the samples to DIR/<t, q, dq, u, step, lyapunov, hip_x>.npy as the run goes, a second of
    simulated time at a time, and the result's arrays are those files memory-mapped: a run of any
    length in little memory. Otherwise the arrays are the simulator's own buffers (no copy).

    Ctrl-C stops the run within one control instant and raises Interrupted, whose .result holds
    the trajectory and steps up to there."""
    if simulator not in SIMULATORS:
        raise ValueError(f"simulator must be one of {', '.join(SIMULATORS)}, got {simulator!r}")
    if not isinstance(controller, (Controller, RobotController)):
        raise TypeError(f"simulate: controller must be a bp.Controller or RobotController, got {type(controller).__name__}")
    for name, value, lo, hi in (("steps", steps, 1, _core.MAX_STEPS),
                                ("delay_samples", delay_samples, 0, _core.MAX_DELAY_SAMPLES),
                                ("noise_seed", noise_seed, 0, 2**64 - 1), ("record_every", record_every, 1, 2**31 - 1)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise TypeError(f"simulate: {name} must be an integer, got {value!r}")
        if not lo <= value <= hi:
            raise Error(f"simulate: {name} must be {lo} to {hi}, got {value}")
    # enforce_friction, unilateral_contact, record, restart_at_samples: their SimulationOptions
    # setters take only True or False (_arguments.py).
    if mu is not None and (isinstance(mu, bool) or not isinstance(mu, (int, float, np.number))
                           or not np.isfinite(mu) or mu <= 0):
        raise ValueError(f"simulate: mu must be a positive number (or None: not enforced), got {mu!r}")
    if not isinstance(velocity, str) or velocity not in VELOCITIES:
        raise ValueError(f"simulate: velocity must be one of {', '.join(VELOCITIES)}, got {velocity!r}")
    if contact is not None:
        from .mujoco_plant import MujocoContact
        if not isinstance(contact, MujocoContact):
            raise TypeError(f"simulate: contact must be a bipedpbc.mujoco_plant.MujocoContact, got {contact!r}")
        if simulator != "mujoco":
            raise ValueError("simulate: contact= sets the MuJoCo plant's contact: it needs simulator='mujoco'")
        contact.validate()
    if plant is not None and not isinstance(plant, (Model, RobotModel)):
        raise TypeError(f"simulate: plant must be a bp.Model (or the RobotModel of the controller's robot), "
                        f"got {plant!r}")
    for name, value in (("control_period", control_period), ("rtol", rtol), ("atol", atol), ("friction", friction),
                        ("torque_limit", torque_limit), ("rate_limit", rate_limit),
                        ("motor_time_constant", motor_time_constant), ("encoder_resolution", encoder_resolution),
                        ("noise_std", noise_std), ("velocity_cutoff", velocity_cutoff)):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
            raise TypeError(f"simulate: {name} must be a number, got {value!r}")
    if isinstance(controller, RobotController):
        extras = {k: v for k, v in (("simulator", simulator != "rigid"), ("stream", stream is not None),
                                    ("restart_at_samples", restart_at_samples), ("torque_limit", torque_limit),
                                    ("rate_limit", rate_limit), ("motor_time_constant", motor_time_constant),
                                    ("encoder_resolution", encoder_resolution), ("noise_std", noise_std),
                                    ("delay_samples", delay_samples), ("velocity", velocity != "exact"),
                                    ("contact", contact is not None)) if v}
        if extras:
            raise ValueError(f"simulate: {', '.join(extras)} not available for {controller.model.description.name}: "
                             "real-robot conditions, streaming and MuJoCo run RABBIT's five-link Model only")
        return _simulate_robot(controller, q0, dq0, plant, steps=steps, control_period=control_period, rtol=rtol,
                               atol=atol, enforce_friction=enforce_friction if mu is None else True,
                               friction=friction if mu is None else mu, unilateral_contact=unilateral_contact,
                               record=record, record_every=record_every)
    gait = controller.gait
    plant = plant or Model(gait.parameters)
    if q0 is None or dq0 is None:
        q_init, dq_init = _default_start(plant, gait)
        q0 = q_init if q0 is None else q0
        dq0 = dq_init if dq0 is None else dq0
    opt = SimulationOptions()
    opt.steps, opt.control_period, opt.rtol, opt.atol = steps, control_period, rtol, atol
    opt.enforce_friction, opt.friction, opt.record = enforce_friction, friction, record
    opt.unilateral_contact = unilateral_contact
    opt.restart_at_samples = restart_at_samples
    opt.record_every = record_every
    if stream is not None and (simulator != "rigid" or not record):
        raise ValueError("simulate: stream= writes the rigid simulator's record: it needs simulator='rigid' and record=True")
    if mu is not None:
        opt.enforce_friction, opt.friction = True, mu
    act, sense = opt.actuators, opt.sensing
    act.torque_limit, act.rate_limit, act.time_constant = torque_limit, rate_limit, motor_time_constant
    sense.encoder_resolution, sense.noise_std, sense.noise_seed = encoder_resolution, noise_std, noise_seed
    sense.delay_samples, sense.velocity, sense.velocity_cutoff = delay_samples, velocity, velocity_cutoff
    settings = {"simulator": simulator, "steps": steps, "control_period": control_period, "rtol": rtol, "atol": atol,
                "enforce_friction": opt.enforce_friction, "friction": opt.friction,
                "unilateral_contact": unilateral_contact, "restart_at_samples": restart_at_samples,
                "torque_limit": torque_limit, "rate_limit": rate_limit, "motor_time_constant": motor_time_constant,
                "encoder_resolution": encoder_resolution, "noise_std": noise_std, "noise_seed": noise_seed,
                "delay_samples": delay_samples, "velocity": velocity, "velocity_cutoff": velocity_cutoff,
                "record_every": record_every,
                "q0": np.asarray(q0, float).tolist(), "dq0": np.asarray(dq0, float).tolist()}
    if simulator == "mujoco":
        opt.validate()
        from .mujoco_plant import MujocoContact, simulate_mujoco
        run = simulate_mujoco(controller, q0, dq0, plant, steps=steps, control_period=control_period,
                              contact=contact or MujocoContact(), record=record, options=opt)
        settings["contact"] = run.pop("contact")
        return _finished(SimulationResult(controller=controller.name, settings=settings, **run))
    sim = Simulator(plant, controller, opt)
    files = _TrajectoryFiles(stream) if stream is not None else None
    started = time.perf_counter()
    try:
        try:
            sim.reset(q0, dq0)  # a Python law's first torque() runs here: Ctrl-C in it is an interrupt too
            if files is None:
                sim.run()
            else:
                while sim.outcome.name == "running":
                    sim.advance_to(sim.time + 1.0)
                    files.append(sim.take_trajectory())
            status, reason = sim.outcome.name, sim.reason
        except KeyboardInterrupt:  # the Simulator stopped between two samples; its state is whole
            status, reason = "interrupted", f"interrupted (Ctrl-C) at t = {sim.time:.4f} s in step {sim.steps_completed}"
        wall = time.perf_counter() - started
        if files is None:
            tr = sim.take_trajectory()
        else:
            files.append(sim.take_trajectory())
            tr = files.close()
    except BaseException:  # the law raised, the disk is full, a second Ctrl-C: no half-written stream
        if files is not None:
            files.discard()
        raise
    records = [{
        "index": s.index, "t_start": s.t_start, "t_impact": s.t_impact, "period": s.period, "length": s.length,
        "lyapunov_at_impact": s.lyapunov_after, "lyapunov_before_impact": s.lyapunov_before,
        "impulse": s.impulse.tolist(), "liftoff_velocity": s.liftoff_velocity.tolist(),
        "q_minus": s.q_minus.tolist(), "dq_minus": s.dq_minus.tolist(),
    } for s in sim.steps]
    return _finished(SimulationResult(
        status=status, reason=reason, controller=controller.name,
        t=tr["t"], q=tr["q"], dq=tr["dq"], u=tr["u"], step=tr["step"], lyapunov=tr["lyapunov"], hip_x=tr["hip_x"],
        steps=records, solver_flag=sim.solver_flag, solver_steps=sim.solver_steps,
        rhs_evaluations=sim.rhs_evaluations, solver_restarts=sim.solver_restarts, wall_time=wall,
        peak_torque=sim.stats.peak_torque, peak_friction_ratio=sim.stats.peak_friction_ratio,
        saturated_fraction=sim.stats.saturated_fraction,
        settings=settings))


def _simulate_robot(controller: RobotController, q0, dq0, plant: Optional[RobotModel], **kw) -> SimulationResult:
    """simulate() on the RobotSimulator: the same result, without the real-robot conditions."""
    gait = controller.gait
    plant = plant or RobotModel(gait.robot)
    if not isinstance(plant, RobotModel):
        raise TypeError(f"simulate: the plant of a RobotController must be a bp.RobotModel, got {type(plant).__name__}")
    if q0 is None or dq0 is None:
        q_init, dq_init = off_orbit_state(plant, gait)
        q0 = q_init if q0 is None else q0
        dq0 = dq_init if dq0 is None else dq0
    opt = SimulationOptions()
    for key, value in kw.items():
        setattr(opt, key, value)
    settings = {"simulator": "rigid", "robot": plant.description.name, **kw,
                "q0": np.asarray(q0, float).tolist(), "dq0": np.asarray(dq0, float).tolist()}
    sim = RobotSimulator(plant, controller.law, gait, opt)
    sim.reset(q0, dq0)
    started = time.perf_counter()
    try:
        sim.run()
        status, reason = sim.outcome.name, sim.reason
    except KeyboardInterrupt:  # between two pieces of the run; its state is whole
        status, reason = "interrupted", f"interrupted (Ctrl-C) at t = {sim.time:.4f} s in step {len(sim.steps)}"
    wall = time.perf_counter() - started
    tr = sim.take_trajectory()
    records = [{
        "index": s["index"], "t_start": s["t_start"], "t_impact": s["t_impact"], "period": s["period"],
        "length": s["length"], "lyapunov_at_impact": s["lyapunov_after"], "lyapunov_before_impact": s["lyapunov_before"],
        "impulse": s["impulse"].tolist(), "liftoff_velocity": s["liftoff_velocity"].tolist(),
        "q_minus": s["q_minus"].tolist(), "dq_minus": s["dq_minus"].tolist(),
    } for s in sim.steps]
    return _finished(SimulationResult(
        status=status, reason=reason, controller=controller.name,
        t=tr["t"], q=tr["q"], dq=tr["dq"], u=tr["u"], step=tr["step"], lyapunov=tr["lyapunov"], hip_x=tr["hip_x"],
        steps=records, solver_steps=sim.solver_steps, rhs_evaluations=sim.rhs_evaluations,
        solver_restarts=sim.solver_restarts, wall_time=wall, peak_torque=sim.stats.peak_torque,
        peak_friction_ratio=sim.stats.peak_friction_ratio, settings=settings))


_STARTS: Dict[tuple, tuple] = {}


def _default_start(plant: Model, gait: Gait) -> tuple:
    """off_orbit_state(plant, gait), kept per robot and gait: finding the orbit costs about a tenth
    of a 20-step walk, and a sweep starts every run there."""
    key = (plant.parameters.to_json(), gait.to_json())
    found = _STARTS.get(key)
    if found is None:  # the value made here is the one returned: a sweep's threads may clear the dict
        found = off_orbit_state(plant, gait)
        if len(_STARTS) >= 16:
            _STARTS.clear()
        _STARTS[key] = found
    q, dq = found
    return q.copy(), dq.copy()


class _TrajectoryFiles:
    """A run's samples appended to DIR/<key>.npy as they come: raw rows first (DIR/.<key>.part),
    each turned into a .npy file (header, then the rows) under a temporary name at close(), and
    all of them renamed into place only when every one is written, so DIR holds the whole set or
    none of it (a full disk, an exception in the law, Ctrl-C); discard() removes what a run that
    did not finish left. close() returns the arrays memory-mapped."""
    KEYS = ("t", "q", "dq", "u", "step", "lyapunov", "hip_x")

    def __init__(self, out_dir):
        if isinstance(out_dir, bytes) or not isinstance(out_dir, (str, os.PathLike)) or not os.fspath(out_dir):
            raise ValueError(f"simulate: stream must name a folder (a non-empty path), got {out_dir!r}")
        self.dir = Path(out_dir)
        if self.dir.exists() and not self.dir.is_dir():
            raise ValueError(f"simulate: stream={str(out_dir)!r} exists and is not a folder")
        self.dir.mkdir(parents=True, exist_ok=True)
        tag = f"{os.getpid()}.{id(self)}"
        self.part_paths = {k: self.dir / f".{k}.part{tag}" for k in self.KEYS}
        self.temp_paths = {k: self.dir / f".{k}.npy.tmp{tag}" for k in self.KEYS}
        self.parts = {}
        try:
            for k in self.KEYS:
                self.parts[k] = open(self.part_paths[k], "wb")
        except BaseException:
            self.discard()
            raise
        self.rows = 0
        self.layout: Dict[str, tuple] = {}

    def append(self, chunk: dict) -> None:
        for k in self.KEYS:
            a = np.ascontiguousarray(chunk[k])
            self.layout.setdefault(k, (a.dtype, a.shape[1:]))
            self.parts[k].write(a.tobytes())
        self.rows += len(chunk["t"])

    def close(self) -> dict:
        try:
            for k in self.KEYS:
                self.parts[k].close()
                dtype, tail = self.layout[k]  # append() ran at least once: simulate() appends the last piece
                with open(self.temp_paths[k], "wb") as f, open(self.part_paths[k], "rb") as raw:
                    np.lib.format.write_array_header_1_0(f, {"descr": np.lib.format.dtype_to_descr(np.dtype(dtype)),
                                                              "fortran_order": False, "shape": (self.rows, *tail)})
                    while block := raw.read(1 << 20):
                        f.write(block)
                    f.flush()
                    os.fsync(f.fileno())
                self.part_paths[k].unlink()
            for k in self.KEYS:
                os.replace(self.temp_paths[k], self.dir / f"{k}.npy")
        except BaseException:
            self.discard()
            raise
        return {k: np.load(self.dir / f"{k}.npy", mmap_mode="r") if self.rows else np.load(self.dir / f"{k}.npy")
                for k in self.KEYS}  # no map of 0 bytes

    def discard(self) -> None:
        """Closes and removes every file of this run that is not yet in place."""
        for f in self.parts.values():
            f.close()
        for path in (*self.part_paths.values(), *self.temp_paths.values()):
            path.unlink(missing_ok=True)


def _finished(result: SimulationResult) -> SimulationResult:
    if result.status == "interrupted":
        raise Interrupted(result)
    return result

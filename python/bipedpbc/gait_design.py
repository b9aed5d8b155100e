"""Offline HZD gait design: optimize the Bezier coefficients of the virtual constraints.

The decision variables are alpha_2..alpha_6 ((N - 1) x 5); hybrid invariance is built in, since
`Gait.from_free_coefficients` derives alpha_0 (relabelling), alpha_1 (impact map), theta+ and
theta- from them. Every evaluation runs the C++ model and zero dynamics through the bindings.
The cost is int |u|^2 dt / S over one step on the periodic orbit; the constraints are listed in
`DesignSpec` and documented in docs/gait.md. The same design runs on RABBIT's `Model` and on the
`RobotModel` of any shipped biped (`_Robot` is what it needs of either).
"""
from __future__ import annotations

import json
import sys
import time
from dataclasses import asdict, dataclass, field
from typing import Callable, Dict, Optional, Sequence, Union

import numpy as np
from scipy.optimize import minimize

from ._core import Gait, Model, RobotGait, RobotModel, RobotZeroDynamics, ZeroDynamics

AnyModel = Union[Model, RobotModel]
AnyGait = Union[Gait, RobotGait]


class GaitDesignError(RuntimeError):
    """The optimizer could not find a gait meeting the constraints."""


@dataclass
class DesignSpec:
    """Targets and constraint limits of a gait design (SI units, rad)."""

    period: float = 0.5             # step period T, s
    step_length: float = 0.4        # step length S, m
    max_torque: float = 150.0       # |u_i| <= max_torque, N m
    friction: float = 0.6           # mu: |F_t| <= mu F_n, during the step and for the impact impulse
    friction_margin: float = 0.9    # the optimizer enforces friction_margin * mu, the check mu
    min_normal_force: float = 0.15  # F_n >= this * m g during the step
    min_clearance: float = 0.05     # swing-foot height at mid-step, m
    min_knee: float = 0.05          # knee angles >= this (knees bend the physical way), rad
    min_dtheta: float = 0.2         # theta strictly increasing: dtheta >= this, rad/s
    min_liftoff_speed: float = 0.02  # the old stance foot leaves the ground upward, m/s
    max_delta2: float = 0.95        # restricted Poincare map derivative (stability margin)
    torque_limits: Optional[Sequence[float]] = None  # per joint, in the order of u; None: max_torque for all
    nodes: int = 41                 # constraint nodes over the step (the check uses a finer grid)
    panels: int = 32                # quadrature panels of the zero dynamics during the search

    def __post_init__(self):
        for name in ("period", "step_length", "max_torque", "friction", "friction_margin"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise ValueError(f"design spec: {name} must be a positive number, got {v!r}")
        if self.nodes < 3 or self.panels < 1:
            raise ValueError("design spec: nodes must be at least 3 and panels at least 1")
        if self.torque_limits is not None:
            limits = np.asarray(self.torque_limits, dtype=float)
            if limits.ndim != 1 or not np.all(np.isfinite(limits)) or not np.all(limits > 0):
                raise ValueError(f"design spec: torque_limits must be positive numbers, got {self.torque_limits!r}")
            self.torque_limits = tuple(float(v) for v in limits)

    def limits(self, joints: int) -> np.ndarray:
        """|u_i| <= limits[i], N m."""
        if self.torque_limits is None:
            return np.full(joints, float(self.max_torque))
        if len(self.torque_limits) != joints:
            raise ValueError(f"design spec: torque_limits has {len(self.torque_limits)} entries, the robot {joints} joints")
        return np.asarray(self.torque_limits)


class _Robot:
    """What the design needs of a robot: RABBIT's Model or the RobotModel of any biped."""

    def __init__(self, model: AnyModel):
        self.model = model
        self.general = isinstance(model, RobotModel)
        if self.general:
            d = model.description
            self.name, self.dof, mass, gravity = d.name, d.dof, d.total_mass, d.gravity
            leg_links = len(d.stance_leg)
        else:
            p = model.parameters
            self.name, self.dof, mass, gravity, leg_links = "RABBIT", 5, p.total_mass, p.gravity, 2
        self.joints = self.dof - 1
        if not gravity > 0:  # a gait is a fall under gravity; the constraints are scaled by its weight
            raise GaitDesignError(f"robot {self.name!r} has gravity = {gravity:g}: a walking gait needs gravity > 0 "
                                  "(the stance force and the energy of the step come from it)")
        self.mg = mass * gravity
        # Joints below the hips (knees, ankles) bend the physical way: q >= min_knee. Rows of q.
        self.bend_rows = list(range(2, self.joints))
        # Rigid legs cannot lift the swing foot over the ground at mid-step: as Grizzle, Abba and
        # Plestan (2001) do for the three-link walker, the scuffing is ignored (docs/gait.md).
        self.scuffs = leg_links == 1

    def gait(self, free: np.ndarray) -> AnyGait:
        return (RobotGait if self.general else Gait).from_free_coefficients(self.model, free)

    def zero_dynamics(self, gait: AnyGait, panels: int):
        return (RobotZeroDynamics if self.general else ZeroDynamics)(self.model, gait, panels)

    def swing_foot_velocity(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        if self.general:
            return self.model.swing_foot_jacobian(q) @ dq
        return np.asarray(self.model.swing_foot_velocity(q, dq))


@dataclass
class Evaluation:
    gait: Optional[Gait]
    feasible_structure: bool        # a periodic orbit exists
    cost: float
    eq: np.ndarray                  # = 0
    ineq: np.ndarray                # >= 0 (scaled)
    details: Dict[str, float] = field(default_factory=dict)


def initial_guess(model: AnyModel, spec: DesignSpec, knee: float = 0.3, torso: float = 0.1,
                  swing_knee_lift: float = 0.7) -> np.ndarray:
    """A symmetric walking posture blended linearly over the step, with the swing knee bent
    mid-step for clearance (every joint below a hip bent by `knee`). Returns alpha_2..alpha_6
    (N - 1, 5)."""
    robot = _Robot(model)
    if robot.general:
        # The virtual leg (stance foot -> hip) of the bent leg, at zero hip angle and torso:
        # its length and its angle beta from the vertical, theta = q_torso - q_hip + beta.
        q0 = np.zeros(robot.dof)
        q0[robot.bend_rows] = knee
        virtual_leg, beta = float(np.linalg.norm(model.hip(q0))), float(model.theta(q0))
    else:
        leg = model.parameters.femur.length + model.parameters.tibia.length
        virtual_leg, beta = leg * np.cos(knee / 2), knee / 2  # equal femur and tibia
    th = np.arcsin(min(0.95, spec.step_length / (2 * virtual_leg)))
    a6 = np.concatenate([[torso + beta - th, torso + beta + th], np.full(robot.joints - 2, knee)])
    a0 = a6[_relabelled(robot.joints)]
    s = np.linspace(0.0, 1.0, 7)
    alpha = np.outer(a0, 1 - s) + np.outer(a6, s)
    if not robot.scuffs:
        alpha[3, 2:5] += swing_knee_lift * np.array([0.7, 1.0, 0.6])  # the swing knee
    return alpha[:, 2:]


def _periodic_guess(model: AnyModel, spec: DesignSpec, say: Callable[[str], None]) -> np.ndarray:
    """initial_guess's default, or, if the robot has no periodic orbit there, the first posture
    with one leaning the torso further forward and bending the knees more: SLSQP needs an orbit
    to start from."""
    default = initial_guess(model, spec)
    if evaluate(model, default, spec).feasible_structure:
        return default
    for knee in (0.3, 0.5):
        for torso in (0.15, 0.2, 0.25, 0.3):
            guess = initial_guess(model, spec, knee=knee, torso=torso)
            if evaluate(model, guess, spec).feasible_structure:
                say(f"  no periodic orbit at the default initial guess; starting from knee {knee}, torso {torso} rad")
                return guess
    return default


def _relabelled(joints: int) -> list:
    """The row order of the relabelled actuated joints: each stance joint with its swing mirror."""
    return [i + 1 if i % 2 == 0 else i - 1 for i in range(joints)]


def _trapezoid(y: np.ndarray, x: np.ndarray) -> float:
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)))


def _node_constraints(robot: _Robot) -> int:
    """Inequality constraints per node: torques both ways, normal force, friction both ways,
    clearance (unless the legs scuff) and the bends."""
    return 2 * robot.joints + 3 + (0 if robot.scuffs else 1) + len(robot.bend_rows)


def evaluate(model: AnyModel, free: np.ndarray, spec: DesignSpec, nodes: Optional[int] = None,
             panels: Optional[int] = None, friction_factor: Optional[float] = None) -> Evaluation:
    """Cost and scaled constraints of the gait with free coefficients `free` (N - 1, 5)."""
    robot = _Robot(model)
    nodes = nodes or spec.nodes
    mu = spec.friction * (spec.friction_margin if friction_factor is None else friction_factor)
    mg = robot.mg
    limits = spec.limits(robot.joints)
    n_ineq = 7 + nodes * _node_constraints(robot)
    try:
        gait = robot.gait(free)
    except ValueError:
        return Evaluation(None, False, 1e3, np.full(2, 1.0), np.full(n_ineq, -1.0))
    zd = robot.zero_dynamics(gait, panels or spec.panels)
    a = zd.analysis
    if not a.periodic:
        # No orbit: steer the search back with the structural quantities only.
        ineq = np.full(n_ineq, -1.0)
        ineq[0] = spec.max_delta2 - a.delta2
        ineq[1] = -a.w_minus / mg if np.isfinite(a.w_minus) else -1.0
        ineq[2] = a.inertia_min
        eq = np.array([1.0, (gait.step_length - spec.step_length) / spec.step_length])
        return Evaluation(gait, False, 1e3, eq, ineq)
    d = zd.sample(nodes)
    s = np.linspace(0.0, 1.0, nodes)
    u, F, foot, q = d["u"], d["stance_force"], d["swing_foot"], d["q"]
    imp, lift = a.impact.impulse, a.impact.liftoff_velocity
    cost = _trapezoid(np.sum(u**2, axis=1) / d["dtheta"], d["theta"]) / a.step_length
    foot_vz_end = float(robot.swing_foot_velocity(a.q_minus, a.dq_minus)[1])
    envelope = spec.min_clearance * np.sin(np.pi * s) ** 2
    scalar = [
        spec.max_delta2 - a.delta2,
        a.delta2,
        (mu * imp[1] - abs(imp[0])) / mg,          # impact impulse inside the friction cone
        imp[1] / mg,                                # normal impulse positive
        (lift[1] - spec.min_liftoff_speed),         # old stance foot lifts off
        -foot_vz_end - 0.05,                        # swing foot strikes from above
        d["dtheta"].min() - spec.min_dtheta,        # theta strictly increasing
    ]
    ineq = np.concatenate([
        scalar,
        ((limits - u) / limits).ravel(),
        ((limits + u) / limits).ravel(),
        (F[:, 1] - spec.min_normal_force * mg) / mg,
        (mu * F[:, 1] - F[:, 0]) / mg,
        (mu * F[:, 1] + F[:, 0]) / mg,
        [] if robot.scuffs else (foot[:, 1] - envelope) * 10.0,
        *[q[:, row] - spec.min_knee for row in robot.bend_rows],
    ])
    eq = np.array([(a.period - spec.period) / spec.period, (a.step_length - spec.step_length) / spec.step_length])
    details = {
        "cost": cost, "period": a.period, "step_length": a.step_length, "delta2": a.delta2,
        "peak_torque": float(np.abs(u).max()), "peak_torque_use": float(np.max(np.abs(u) / limits)),
        "min_normal_force": float(F[:, 1].min()),
        "max_friction_use": float(np.max(np.abs(F[:, 0]) / F[:, 1])),
        "impact_friction_use": float(abs(imp[0]) / imp[1]) if imp[1] > 0 else float("inf"),
        "impact_impulse_normal": float(imp[1]), "liftoff_speed": float(lift[1]),
        "mid_step_clearance": float(np.interp(0.5, s, foot[:, 1])),
        "min_dtheta": float(d["dtheta"].min()),
    }
    if robot.bend_rows:
        details["min_knee"] = float(q[:, robot.bend_rows].min())
    return Evaluation(gait, True, cost, eq, ineq, details)


def design_gait(model: Optional[AnyModel] = None, spec: Optional[DesignSpec] = None,
                initial: Optional[np.ndarray] = None, max_iter: int = 300,
                progress: Optional[Callable[[str], None]] = None) -> AnyGait:
    """Optimizes a gait for `spec` on `model` (RABBIT's Model, or any RobotModel: then a RobotGait)
    and returns it (with the design record in `gait.design_json`). Raises GaitDesignError when the
    optimizer ends infeasible."""
    model = model or Model.rabbit()
    spec = spec or DesignSpec()
    robot = _Robot(model)
    shape = (robot.joints, 5)
    say = progress or (lambda msg: print(msg, file=sys.stderr, flush=True))
    x0 = (initial if initial is not None else _periodic_guess(model, spec, say)).ravel()
    cache: Dict[bytes, Evaluation] = {}
    best = {"x": None, "cost": np.inf}  # best feasible point seen: SLSQP can wander off late
    closest = {"x": None, "violation": np.inf}  # least infeasible, to restart from before any is feasible

    def violation(e: Evaluation) -> float:
        return max(float(np.abs(e.eq).max()), float(-min(e.ineq.min(), 0.0)))

    def ev(x: np.ndarray) -> Evaluation:
        key = x.tobytes()
        if key not in cache:
            if len(cache) > 256:
                cache.clear()
            e = evaluate(model, x.reshape(shape), spec)
            if e.feasible_structure and violation(e) < 1e-7 and e.cost < best["cost"]:
                best.update(x=x.copy(), cost=e.cost)
            if e.feasible_structure and violation(e) < closest["violation"]:
                closest.update(x=x.copy(), violation=violation(e))
            cache[key] = e
        return cache[key]

    started = time.perf_counter()
    iteration = [0]

    def report(x):
        iteration[0] += 1
        if iteration[0] % 10 == 1:
            e = ev(x)
            say(f"  iter {iteration[0]:3d}  cost {e.cost:10.2f}  T {e.details.get('period', float('nan')):.4f} s"
                f"  S {e.details.get('step_length', float('nan')):.4f} m  max violation {violation(e):.1e}"
                f"  best feasible cost {best['cost']:.2f}  ({time.perf_counter() - started:.1f} s)")

    bounds = _bounds(robot)
    say(f"designing a gait: T = {spec.period} s, S = {spec.step_length} m (SLSQP, {x0.size} variables)")
    x = x0
    total_iterations = 0
    for attempt in range(4):
        res = minimize(lambda x: ev(x).cost, x, method="SLSQP", bounds=bounds,
                       constraints=[{"type": "eq", "fun": lambda x: ev(x).eq},
                                    {"type": "ineq", "fun": lambda x: ev(x).ineq}],
                       options={"maxiter": max_iter, "ftol": 1e-9, "eps": 1e-7}, callback=report)
        total_iterations += res.nit
        if res.success and violation(ev(res.x)) < 1e-7:
            break
        if best["x"] is None:
            # Nothing feasible yet: SLSQP's last point can be far off (its line search gives up
            # where the linearized constraints are incompatible); go on from the least infeasible.
            if closest["x"] is not None and not np.allclose(x, closest["x"]):
                say(f"  SLSQP stopped ({res.message}); restarting from the least infeasible point "
                    f"(violation {closest['violation']:.1e})")
                x = closest["x"]
            else:
                x = res.x
            continue
        say(f"  SLSQP stopped ({res.message}); restarting from the best feasible point")
        if attempt > 0 and np.allclose(x, best["x"]):
            break  # no progress from this point
        x = best["x"]
    candidates = [res.x] + ([best["x"]] if best["x"] is not None else [])
    ranked = sorted(candidates, key=lambda x: (violation(ev(x)) > 1e-7, ev(x).cost))
    res.x, res.nit = ranked[0], total_iterations
    final = evaluate(model, res.x.reshape(shape), spec, panels=64)
    viol = max(float(np.abs(final.eq).max()), float(-min(final.ineq.min(), 0.0))) if final.feasible_structure else np.inf
    if not final.feasible_structure or viol > 1e-6:
        worst = "no periodic orbit" if not final.feasible_structure else _worst_constraint(final, robot)
        raise GaitDesignError(f"gait design infeasible after {res.nit} iterations ({res.message}); "
                              f"largest violation {viol:.3g}: {worst}")
    gait = final.gait
    gait.period = final.details["period"]
    gait.step_length = final.details["step_length"]
    gait.description = f"{robot.name} HZD gait, T = {spec.period} s, S = {spec.step_length} m, min int|u|^2 dt / S"
    gait.design_json = json.dumps({"optimizer": "scipy SLSQP", "iterations": int(res.nit),
                                   "seconds": round(time.perf_counter() - started, 2),
                                   "spec": asdict(spec), "result": final.details})
    say(f"done in {time.perf_counter() - started:.1f} s: cost {final.cost:.2f}, T {gait.period:.6f} s, "
        f"S {gait.step_length:.6f} m, delta^2 {final.details['delta2']:.3f}, peak torque {final.details['peak_torque']:.1f} N m")
    return gait


def _bounds(robot: _Robot):
    """Box on alpha_2..alpha_6 (rows: the joints): physically sensible joint ranges, the hips
    [-1, 1.6] and the joints below them [-0.3, 2.4] rad. Besides excluding absurd postures, it
    keeps SLSQP's first steps from leaping far from the initial guess."""
    lo = np.repeat([[-1.0]] * 2 + [[-0.3]] * (robot.joints - 2), 5, axis=1)
    hi = np.repeat([[1.6]] * 2 + [[2.4]] * (robot.joints - 2), 5, axis=1)
    return list(zip(lo.ravel(), hi.ravel()))


def _worst_constraint(e: Evaluation, robot: _Robot) -> str:
    names = ["delta^2 <= max", "delta^2 > 0", "impact impulse friction cone", "normal impulse > 0",
             "old stance foot lift-off", "swing foot strikes from above", "theta increasing"]
    n = (len(e.ineq) - len(names)) // _node_constraints(robot)
    groups = ["torque <= max"] * (robot.joints * n) + ["torque >= -max"] * (robot.joints * n) + \
        ["normal force margin"] * n + ["friction cone"] * (2 * n) + \
        ([] if robot.scuffs else ["swing-foot clearance"] * n)
    for row in robot.bend_rows:
        groups += [f"joint {row + 1} bend"] * n
    all_names = names + groups
    i = int(np.argmin(e.ineq))
    eq_worst = float(np.abs(e.eq).max())
    if eq_worst > -e.ineq[i]:
        return "period target" if abs(e.eq[0]) >= abs(e.eq[1]) else "step-length target"
    return all_names[i] if i < len(all_names) else f"constraint {i}"


def spec_of(gait: AnyGait) -> DesignSpec:
    """The DesignSpec a gait was designed for (its design record's "spec"), or the defaults with the
    gait's own period and step length for a gait without one."""
    try:
        record = json.loads(gait.design_json).get("spec")
    except ValueError:
        record = None
    if isinstance(record, dict):
        known = {f for f in DesignSpec.__dataclass_fields__}
        return DesignSpec(**{k: v for k, v in record.items() if k in known})
    return DesignSpec(period=gait.period, step_length=gait.step_length)


def verify_gait(model: AnyModel, gait: AnyGait, spec: Optional[DesignSpec] = None, n: int = 2001) -> Dict[str, dict]:
    """Checks every design requirement on a fine grid of n points (not only at the optimizer's
    nodes), with the full friction coefficient. Returns {name: {value, limit, ok}}."""
    spec = spec or DesignSpec()
    robot = _Robot(model)
    zd = robot.zero_dynamics(gait, 64)
    a = zd.analysis
    checks: Dict[str, dict] = {}

    def check(name, value, limit, ok):
        checks[name] = {"value": float(value), "limit": float(limit), "ok": bool(ok)}

    check("periodic orbit exists", float(a.periodic), 1.0, a.periodic)
    check("hybrid invariance error", a.invariance_error, 1e-9, a.invariance_error <= 1e-9)
    if not a.periodic:
        return checks
    d = zd.sample(n)
    u, F, foot, q = d["u"], d["stance_force"], d["swing_foot"], d["q"]
    mg = robot.mg
    limits = spec.limits(robot.joints)
    imp, lift = a.impact.impulse, a.impact.liftoff_velocity
    check("period T [s]", a.period, spec.period, abs(a.period - spec.period) <= 1e-6)
    check("step length S [m]", a.step_length, spec.step_length, abs(a.step_length - spec.step_length) <= 1e-6)
    check("Poincare map derivative delta^2", a.delta2, 1.0, 0.0 < a.delta2 < 1.0)
    if spec.torque_limits is None:
        check("peak |torque| [N m]", np.abs(u).max(), spec.max_torque, np.abs(u).max() <= spec.max_torque)
    else:
        use = np.abs(u).max(axis=0) / limits
        check("peak |torque| / joint limit", use.max(), 1.0, use.max() <= 1.0)
    check("min normal force [N]", F[:, 1].min(), spec.min_normal_force * mg * 0.99, F[:, 1].min() > 0)
    fr = np.abs(F[:, 0]) / F[:, 1]
    check("max friction use |F_t|/F_n", fr.max(), spec.friction, fr.max() <= spec.friction)
    check("impact impulse normal [N s]", imp[1], 0.0, imp[1] > 0)
    check("impact friction use |I_t|/I_n", abs(imp[0]) / imp[1], spec.friction, abs(imp[0]) <= spec.friction * imp[1])
    check("old stance foot lift-off speed [m/s]", lift[1], 0.0, lift[1] > 0)
    if not robot.scuffs:  # rigid legs: the scuffing is ignored
        check("min swing-foot height between impacts [m]", foot[1:-1, 1].min(), 0.0, foot[1:-1, 1].min() > 0)
        mid = zd.sample_at_thetas([0.5 * (gait.theta_plus + gait.theta_minus)])["swing_foot"][0, 1]
        check("swing-foot clearance at mid-step [m]", mid, spec.min_clearance, mid >= spec.min_clearance)
    if robot.bend_rows:
        bend = q[:, robot.bend_rows].min()
        check("min knee angle [rad]" if robot.joints == 4 else "min knee and ankle angle [rad]", bend, 0.0, bend > 0)
    check("min dtheta [rad/s] (theta strictly increasing)", d["dtheta"].min(), 0.0, d["dtheta"].min() > 0)
    return checks

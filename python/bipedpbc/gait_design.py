"""Offline HZD gait design: optimize the Bezier coefficients of the virtual constraints.

The decision variables are alpha_2..alpha_6 (4 x 5); hybrid invariance is built in, since
`Gait.from_free_coefficients` derives alpha_0 (relabelling), alpha_1 (impact map), theta+ and
theta- from them. Every evaluation runs the C++ model and zero dynamics through the bindings.
The cost is int |u|^2 dt / S over one step on the periodic orbit; the constraints are listed in
`DesignSpec` and documented in docs/gait.md.
"""
from __future__ import annotations

import json
import sys
import time
from dataclasses import asdict, dataclass, field
from typing import Callable, Dict, Optional

import numpy as np
from scipy.optimize import minimize

from ._core import Gait, Model, ZeroDynamics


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
    nodes: int = 41                 # constraint nodes over the step (the check uses a finer grid)
    panels: int = 32                # quadrature panels of the zero dynamics during the search

    def __post_init__(self):
        for name in ("period", "step_length", "max_torque", "friction", "friction_margin"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise ValueError(f"design spec: {name} must be a positive number, got {v!r}")
        if self.nodes < 3 or self.panels < 1:
            raise ValueError("design spec: nodes must be at least 3 and panels at least 1")


@dataclass
class Evaluation:
    gait: Optional[Gait]
    feasible_structure: bool        # a periodic orbit exists
    cost: float
    eq: np.ndarray                  # = 0
    ineq: np.ndarray                # >= 0 (scaled)
    details: Dict[str, float] = field(default_factory=dict)


def initial_guess(model: Model, spec: DesignSpec, knee: float = 0.3, torso: float = 0.1,
                  swing_knee_lift: float = 0.7) -> np.ndarray:
    """A symmetric walking posture blended linearly over the step, with the swing knee bent
    mid-step for clearance. Returns alpha_2..alpha_6 (4, 5)."""
    leg = model.parameters.femur.length + model.parameters.tibia.length
    virtual_leg = leg * np.cos(knee / 2)  # equal femur and tibia
    th = np.arcsin(min(0.95, spec.step_length / (2 * virtual_leg)))
    a6 = np.array([torso + knee / 2 - th, torso + knee / 2 + th, knee, knee])
    a0 = a6[[1, 0, 3, 2]]
    s = np.linspace(0.0, 1.0, 7)
    alpha = np.outer(a0, 1 - s) + np.outer(a6, s)
    alpha[3, 2:5] += swing_knee_lift * np.array([0.7, 1.0, 0.6])
    return alpha[:, 2:]


def _trapezoid(y: np.ndarray, x: np.ndarray) -> float:
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)))


def evaluate(model: Model, free: np.ndarray, spec: DesignSpec, nodes: Optional[int] = None,
             panels: Optional[int] = None, friction_factor: Optional[float] = None) -> Evaluation:
    """Cost and scaled constraints of the gait with free coefficients `free` (4, 5)."""
    nodes = nodes or spec.nodes
    mu = spec.friction * (spec.friction_margin if friction_factor is None else friction_factor)
    mg = model.parameters.total_mass * model.parameters.gravity
    n_ineq = 7 + nodes * 12
    try:
        gait = Gait.from_free_coefficients(model, free)
    except ValueError:
        return Evaluation(None, False, 1e3, np.full(2, 1.0), np.full(n_ineq, -1.0))
    zd = ZeroDynamics(model, gait, panels or spec.panels)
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
    foot_vz_end = float(model.swing_foot_velocity(a.q_minus, a.dq_minus)[1])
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
        (spec.max_torque - u).ravel() / spec.max_torque,
        (spec.max_torque + u).ravel() / spec.max_torque,
        (F[:, 1] - spec.min_normal_force * mg) / mg,
        (mu * F[:, 1] - F[:, 0]) / mg,
        (mu * F[:, 1] + F[:, 0]) / mg,
        (foot[:, 1] - envelope) * 10.0,
        (q[:, 2] - spec.min_knee),
        (q[:, 3] - spec.min_knee),
    ])
    eq = np.array([(a.period - spec.period) / spec.period, (a.step_length - spec.step_length) / spec.step_length])
    details = {
        "cost": cost, "period": a.period, "step_length": a.step_length, "delta2": a.delta2,
        "peak_torque": float(np.abs(u).max()), "min_normal_force": float(F[:, 1].min()),
        "max_friction_use": float(np.max(np.abs(F[:, 0]) / F[:, 1])),
        "impact_friction_use": float(abs(imp[0]) / imp[1]) if imp[1] > 0 else float("inf"),
        "impact_impulse_normal": float(imp[1]), "liftoff_speed": float(lift[1]),
        "mid_step_clearance": float(np.interp(0.5, s, foot[:, 1])),
        "min_knee": float(q[:, 2:4].min()), "min_dtheta": float(d["dtheta"].min()),
    }
    return Evaluation(gait, True, cost, eq, ineq, details)


def design_gait(model: Optional[Model] = None, spec: Optional[DesignSpec] = None,
                initial: Optional[np.ndarray] = None, max_iter: int = 300,
                progress: Optional[Callable[[str], None]] = None) -> Gait:
    """Optimizes a gait for `spec` on `model` and returns it (with the design record in
    `gait.design_json`). Raises GaitDesignError when the optimizer ends infeasible."""
    model = model or Model.rabbit()
    spec = spec or DesignSpec()
    say = progress or (lambda msg: print(msg, file=sys.stderr, flush=True))
    x0 = (initial if initial is not None else initial_guess(model, spec)).ravel()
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
            e = evaluate(model, x.reshape(4, 5), spec)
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

    bounds = _bounds()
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
    final = evaluate(model, res.x.reshape(4, 5), spec, panels=64)
    viol = max(float(np.abs(final.eq).max()), float(-min(final.ineq.min(), 0.0))) if final.feasible_structure else np.inf
    if not final.feasible_structure or viol > 1e-6:
        worst = "no periodic orbit" if not final.feasible_structure else _worst_constraint(final)
        raise GaitDesignError(f"gait design infeasible after {res.nit} iterations ({res.message}); "
                              f"largest violation {viol:.3g}: {worst}")
    gait = final.gait
    gait.period = final.details["period"]
    gait.step_length = final.details["step_length"]
    gait.description = f"RABBIT HZD gait, T = {spec.period} s, S = {spec.step_length} m, min int|u|^2 dt / S"
    gait.design_json = json.dumps({"optimizer": "scipy SLSQP", "iterations": int(res.nit),
                                   "seconds": round(time.perf_counter() - started, 2),
                                   "spec": asdict(spec), "result": final.details})
    say(f"done in {time.perf_counter() - started:.1f} s: cost {final.cost:.2f}, T {gait.period:.6f} s, "
        f"S {gait.step_length:.6f} m, delta^2 {final.details['delta2']:.3f}, peak torque {final.details['peak_torque']:.1f} N m")
    return gait


def _bounds():
    """Box on alpha_2..alpha_6 (rows q1..q4): physically sensible joint ranges. Besides excluding
    absurd postures, it keeps SLSQP's first steps from leaping far from the initial guess."""
    lo = np.repeat([[-1.0], [-1.0], [-0.3], [-0.3]], 5, axis=1)
    hi = np.repeat([[1.6], [1.6], [2.4], [2.4]], 5, axis=1)
    return list(zip(lo.ravel(), hi.ravel()))


def _worst_constraint(e: Evaluation) -> str:
    names = ["delta^2 <= max", "delta^2 > 0", "impact impulse friction cone", "normal impulse > 0",
             "old stance foot lift-off", "swing foot strikes from above", "theta increasing"]
    n = (len(e.ineq) - len(names)) // 12
    groups = ["torque <= max"] * (4 * n) + ["torque >= -max"] * (4 * n) + ["normal force margin"] * n + \
        ["friction cone"] * (2 * n) + ["swing-foot clearance"] * n + ["stance knee bend"] * n + ["swing knee bend"] * n
    all_names = names + groups
    i = int(np.argmin(e.ineq))
    eq_worst = float(np.abs(e.eq).max())
    if eq_worst > -e.ineq[i]:
        return "period target" if abs(e.eq[0]) >= abs(e.eq[1]) else "step-length target"
    return all_names[i] if i < len(all_names) else f"constraint {i}"


def verify_gait(model: Model, gait: Gait, spec: Optional[DesignSpec] = None, n: int = 2001) -> Dict[str, dict]:
    """Checks every design requirement on a fine grid of n points (not only at the optimizer's
    nodes), with the full friction coefficient. Returns {name: {value, limit, ok}}."""
    spec = spec or DesignSpec()
    zd = ZeroDynamics(model, gait, 64)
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
    mg = model.parameters.total_mass * model.parameters.gravity
    imp, lift = a.impact.impulse, a.impact.liftoff_velocity
    check("period T [s]", a.period, spec.period, abs(a.period - spec.period) <= 1e-6)
    check("step length S [m]", a.step_length, spec.step_length, abs(a.step_length - spec.step_length) <= 1e-6)
    check("Poincare map derivative delta^2", a.delta2, 1.0, 0.0 < a.delta2 < 1.0)
    check("peak |torque| [N m]", np.abs(u).max(), spec.max_torque, np.abs(u).max() <= spec.max_torque)
    check("min normal force [N]", F[:, 1].min(), spec.min_normal_force * mg * 0.99, F[:, 1].min() > 0)
    fr = np.abs(F[:, 0]) / F[:, 1]
    check("max friction use |F_t|/F_n", fr.max(), spec.friction, fr.max() <= spec.friction)
    check("impact impulse normal [N s]", imp[1], 0.0, imp[1] > 0)
    check("impact friction use |I_t|/I_n", abs(imp[0]) / imp[1], spec.friction, abs(imp[0]) <= spec.friction * imp[1])
    check("old stance foot lift-off speed [m/s]", lift[1], 0.0, lift[1] > 0)
    check("min swing-foot height between impacts [m]", foot[1:-1, 1].min(), 0.0, foot[1:-1, 1].min() > 0)
    mid = zd.sample_at_thetas([0.5 * (gait.theta_plus + gait.theta_minus)])["swing_foot"][0, 1]
    check("swing-foot clearance at mid-step [m]", mid, spec.min_clearance, mid >= spec.min_clearance)
    check("min knee angle [rad]", q[:, 2:4].min(), 0.0, q[:, 2:4].min() > 0)
    check("min dtheta [rad/s] (theta strictly increasing)", d["dtheta"].min(), 0.0, d["dtheta"].min() > 0)
    return checks

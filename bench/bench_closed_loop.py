"""Closed-loop speed: bipedpbc (C++ via the bindings) against an independent NumPy/SciPy
implementation of the same IDA-PBC walker, measured in one run.

The NumPy side shares no code with the library: the model is the SymPy reference of the tests
(tests/python/reference_model.py, lambdified to NumPy), the IDA-PBC law and the Bezier
constraints are written here from the paper's equations, and the hybrid loop is scipy's
solve_ivp (DOP853) over each 1 ms hold interval with a terminal event on the swing-foot height.

Run: .venv/bin/python bench/bench_closed_loop.py [--steps N] [--json PATH]
"""
from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

import bipedpbc as bp

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "python"))
from reference_model import Reference, relabel  # noqa: E402


class NumpyIdaPbc:
    """Eqs. (18) and (21) of the paper with the implicit theta'' solved as a 4 x 4 system."""

    def __init__(self, ref: Reference, gait: bp.Gait, r1: float = 200.0, r2: float = 200.0):
        self.ref, self.alpha = ref, np.asarray(gait.alpha)
        self.tp, self.tm = gait.theta_plus, gait.theta_minus
        self.R1, self.R2 = r1 * np.eye(4), r2 * np.eye(4)
        k = np.arange(7)
        self.binom = np.array([math.comb(6, i) for i in k], float)

    def desired(self, theta):
        span = self.tm - self.tp
        s = (theta - self.tp) / span
        k = np.arange(7)
        basis = self.binom * s**k * (1 - s) ** (6 - k)
        d1 = self.binom * (k * s ** np.maximum(k - 1, 0) * (1 - s) ** (6 - k)
                           - (6 - k) * s**k * (1 - s) ** np.maximum(5 - k, 0))
        eps = 1e-6  # second derivative by a central difference of the first (independent of the library)
        sp, sm = s + eps, s - eps
        d1p = self.binom * (k * sp ** np.maximum(k - 1, 0) * (1 - sp) ** (6 - k) - (6 - k) * sp**k * (1 - sp) ** np.maximum(5 - k, 0))
        d1m = self.binom * (k * sm ** np.maximum(k - 1, 0) * (1 - sm) ** (6 - k) - (6 - k) * sm**k * (1 - sm) ** np.maximum(5 - k, 0))
        return self.alpha @ basis, self.alpha @ d1 / span, self.alpha @ (d1p - d1m) / (2 * eps) / span**2

    def torque(self, q, dq):
        ref = self.ref
        M = ref.mass_matrix(q)
        dM = ref.mass_matrix_partials(q)
        T = np.linalg.cholesky(np.linalg.inv(M))             # lower, M^-1 = T T'
        p = np.linalg.solve(T, dq)
        dT, JT = [], np.zeros((5, 5))
        for i in range(5):
            W = -T.T @ dM[i] @ T
            X = np.tril(W, -1) + 0.5 * np.diag(np.diag(W))
            dT.append(T @ X)
            JT += np.outer(X.T @ p, T[i])
        S = JT - JT.T
        G = ref.gravity_vector(q)
        N = ref.coriolis_matrix(q, dq) @ dq + G
        th, grad = ref.theta(q), ref.theta_gradient(q)
        dth = grad @ dq
        h = 1e-6
        curv = (ref.theta_gradient(q + h * dq) - ref.theta_gradient(q - h * dq)) @ dq / (2 * h)
        hd, dhd, ddhd = self.desired(th)
        Taa = T[:4, :4]
        Taa_inv = np.linalg.inv(Taa)
        dqd = dhd * dth
        pd = Taa_inv @ dqd
        qt = q[:4] - hd
        pt = p[:4] - pd
        dTaa = sum(dT[i][:4, :4] * dq[i] for i in range(5))
        dTaa_inv = -Taa_inv @ dTaa @ Taa_inv
        Minv_grad = T @ (T.T @ grad)
        ddth0 = curv - Minv_grad @ N
        g = Minv_grad[:4]
        c = Taa_inv @ dhd
        dpd0 = dTaa_inv @ dqd + Taa_inv @ (ddhd * dth**2) + c * ddth0
        vc = T[4, :4] * G[4] - S[:4, 4] * p[4]
        vt0 = (-dTaa_inv @ self.R1 @ qt + dpd0 - S[:4, :4] @ pd - Taa.T @ (qt - G[:4])
               + (S[:4, :4] - self.R2) @ Taa_inv @ self.R1 @ qt - Taa_inv @ self.R1 @ Taa @ pt - self.R2 @ pt)
        return np.linalg.solve(Taa.T - np.outer(c, g), vc + vt0)


def numpy_walk(ref, ctrl, q0, dq0, steps, dt=1e-3, rtol=1e-8):
    """ZOH hybrid loop with solve_ivp; returns the step periods and lengths."""
    x, t, t_step, periods, lengths = np.concatenate([q0, dq0]), 0.0, 0.0, [], []

    def foot(t, x, u):
        return ref.swing_foot(x[:5])[1]
    foot.terminal, foot.direction = True, -1

    while len(periods) < steps:
        u = ctrl.torque(x[:5], x[5:])
        sol = solve_ivp(lambda t, x, u: np.concatenate([x[5:], ref.forward_dynamics(x[:5], x[5:], u)]),
                        (t, t + dt), x, method="DOP853", rtol=rtol, atol=rtol, events=foot, args=(u,))
        if sol.status == 1 and ref.swing_foot(sol.y_events[0][0][:5])[0] > 0:
            xe = sol.y_events[0][0]
            imp = ref.impact(xe[:5], xe[5:])
            periods.append(sol.t_events[0][0] - t_step)
            lengths.append(ref.swing_foot(xe[:5])[0])
            x, t = np.concatenate([imp["q_plus"], imp["dq_plus"]]), sol.t_events[0][0]
            t_step = t
        else:
            x, t = sol.y[:, -1], sol.t[-1]
            if t - t_step > 1.5:
                raise RuntimeError("NumPy walker fell")
    return np.array(periods), np.array(lengths), t


def timed(f, repeat=3):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--steps", type=int, default=4, help="steps of the NumPy run (it is slow); the library runs 20 too")
    ap.add_argument("--json", help="write the numbers here")
    args = ap.parse_args()
    model, gait = bp.Model.rabbit(), bp.Gait.default()
    ref = Reference(bp.Parameters.rabbit())
    q0, dq0 = bp.off_orbit_state(model, gait)
    lib = bp.IdaPbc(model, gait)
    npc = NumpyIdaPbc(ref, gait)

    # agreement of the two control laws at the start state
    u_lib, u_np = lib.torque(q0, dq0), npc.torque(q0, dq0)
    agree = float(np.max(np.abs(u_lib - u_np)) / np.max(np.abs(u_lib)))

    n = 2000
    t_lib_ctrl, _ = timed(lambda: [lib.torque(q0, dq0) for _ in range(n)])
    t_np_ctrl, _ = timed(lambda: [npc.torque(q0, dq0) for _ in range(200)], repeat=1)
    t_lib_sim, r = timed(lambda: bp.simulate(bp.IdaPbc(model, gait), q0, dq0, steps=args.steps, record=False))
    t_lib_sim20, r20 = timed(lambda: bp.simulate(bp.IdaPbc(model, gait), q0, dq0, steps=20, record=False))
    t0 = time.perf_counter()
    periods, lengths, t_end = numpy_walk(ref, npc, q0, dq0, args.steps)
    t_np_sim = time.perf_counter() - t0
    lib_periods = np.array([s["period"] for s in r.steps])
    out = {
        "machine": f"{platform.machine()} {platform.processor() or ''}".strip(), "python": platform.python_version(),
        "control_law_relative_difference": agree,
        "control_call_us": {"bipedpbc (through Python)": 1e6 * t_lib_ctrl / n, "numpy": 1e6 * t_np_ctrl / 200},
        "simulation_s": {f"bipedpbc, {args.steps} steps": t_lib_sim, "bipedpbc, 20 steps": t_lib_sim20,
                         f"numpy/scipy, {args.steps} steps": t_np_sim},
        "ratio_simulation": t_np_sim / t_lib_sim,
        "ratio_control_call": t_np_ctrl / 200 / (t_lib_ctrl / n),
        "step_period_max_difference": float(np.max(np.abs(periods - lib_periods))),
    }
    print(json.dumps(out, indent=2))
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()

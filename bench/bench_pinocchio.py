#!/usr/bin/env python3
"""bipedpbc against Pinocchio on RABBIT, from Python: mass matrix and forward dynamics.

The same robot is built in Pinocchio as a planar chain rooted at the stance foot: a revolute
joint about y at the foot (the absolute stance-tibia angle), then the stance knee, the stance
hip (the torso hangs off it), and the swing hip and swing knee as children of the torso joint.
With x forward and z up, a positive rotation about +y turns +z toward +x, so Pinocchio's angle
of the first joint is our absolute angle phi_1 and each other joint angle is the difference of
two of our absolute angles: q_pin = P phi = P A q = J q (J constant). Hence

    M_ours = J' M_pin J,   ddq_pin = J ddq_ours,   tau_pin = J^{-T} B u.

The script first checks that the two models agree (points, potential energy, M, forward
dynamics at random states), then times, in the same run and with the same inputs, our
model.mass_matrix / model.forward_dynamics against pinocchio.crba / pinocchio.aba. All times
are per call from Python and include each library's Python call overhead (argument conversion,
result allocation); the "floor" rows time a near-trivial call of each library for scale. The
batches are short and interleaved, so that another process taking the CPU spoils a few batches
of every row alike rather than one row.

    python bench/bench_pinocchio.py [--batches N] [--calls N] [--json PATH]

Pinocchio (pip install pin) is a benchmark-only dependency, not a project dependency.
"""
from __future__ import annotations

import argparse
import gc
import json
import os
import platform
import statistics
import sys
import time

import numpy as np

import bipedpbc as bp

try:
    import pinocchio as pin
except ImportError:  # pragma: no cover
    sys.exit("bench_pinocchio.py needs Pinocchio: pip install pin (benchmark only)")

# Pinocchio joint k is relative to joint k-1's link, in our phi order
# (stance tibia, stance femur, torso, swing femur, swing tibia); the swing femur's parent is the
# torso joint, so each row of P is a difference of consecutive phi.
P = np.array([[1, 0, 0, 0, 0],
              [-1, 1, 0, 0, 0],
              [0, -1, 1, 0, 0],
              [0, 0, -1, 1, 0],
              [0, 0, 0, -1, 1]], dtype=float)
B = np.vstack([np.eye(4), np.zeros((1, 4))])


def build_pinocchio(params: bp.Parameters):
    """RABBIT as a Pinocchio model, rooted at the stance foot; returns (model, joint ids)."""
    model = pin.Model()
    model.gravity = pin.Motion(np.array([0.0, 0.0, -params.gravity, 0.0, 0.0, 0.0]))

    def add(parent: int, name: str, joint_z: float, com_z: float, link: bp.Link) -> int:
        # Joint placed joint_z along the parent link's z axis; the link's CoM at com_z along its
        # own z axis (negative for the swing leg, which hangs below the hip). Only I_yy matters in
        # the plane; the other two principal moments are set equal to it.
        jid = model.addJoint(parent, pin.JointModelRY(),
                             pin.SE3(np.eye(3), np.array([0.0, 0.0, joint_z])), name)
        inertia = pin.Inertia(link.mass, np.array([0.0, 0.0, com_z]), link.inertia * np.eye(3))
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        return jid

    S, F, T = params.tibia, params.femur, params.torso
    ids = {}
    ids["stance_tibia"] = add(0, "stance_foot", 0.0, S.length - S.com, S)
    ids["stance_femur"] = add(ids["stance_tibia"], "stance_knee", S.length, F.length - F.com, F)
    ids["torso"] = add(ids["stance_femur"], "stance_hip", F.length, T.com, T)
    ids["swing_femur"] = add(ids["torso"], "swing_hip", 0.0, -F.com, F)
    ids["swing_tibia"] = add(ids["swing_femur"], "swing_knee", -F.length, -S.com, S)
    return model, ids


def random_states(rng: np.random.Generator, n: int):
    q = np.column_stack([rng.uniform(-0.6, 0.6, n), rng.uniform(-0.6, 0.6, n),
                         rng.uniform(0.0, 0.8, n), rng.uniform(0.0, 0.8, n),
                         rng.uniform(-0.3, 0.3, n)])
    dq = rng.uniform(-2.0, 2.0, (n, 5))
    u = rng.uniform(-50.0, 50.0, (n, 4))
    return [np.ascontiguousarray(a) for a in q], [np.ascontiguousarray(a) for a in dq], \
        [np.ascontiguousarray(a) for a in u]


def verify(ours: bp.Model, pm, pd, ids, J: np.ndarray, qs, dqs, us) -> dict:
    """Largest discrepancies between the two models over the given states."""
    params = ours.parameters
    err = {"points_m": 0.0, "potential_J": 0.0, "mass_matrix_rel": 0.0, "forward_dynamics_rel": 0.0}
    Jinv = np.linalg.inv(J)
    for q, dq, u in zip(qs, dqs, us):
        qp = J @ q
        pin.forwardKinematics(pm, pd, qp)
        pts = ours.points(q)
        pin_pts = {
            "stance_knee": pd.oMi[ids["stance_femur"]].translation,
            "hip": pd.oMi[ids["torso"]].translation,
            "torso_top": pd.oMi[ids["torso"]].act(np.array([0.0, 0.0, params.torso.length])),
            "swing_knee": pd.oMi[ids["swing_tibia"]].translation,
            "swing_foot": pd.oMi[ids["swing_tibia"]].act(np.array([0.0, 0.0, -params.tibia.length])),
        }
        for name, xyz in pin_pts.items():
            err["points_m"] = max(err["points_m"], np.abs(np.asarray(pts[name]) - xyz[[0, 2]]).max())
        err["potential_J"] = max(err["potential_J"],
                                 abs(ours.potential_energy(q) - pin.computePotentialEnergy(pm, pd, qp)))

        Mp = pin.crba(pm, pd, qp).copy()
        Mp = np.triu(Mp) + np.triu(Mp, 1).T  # use only the upper triangle, whatever the binding fills
        M = ours.mass_matrix(q)
        err["mass_matrix_rel"] = max(err["mass_matrix_rel"],
                                     np.abs(M - J.T @ Mp @ J).max() / np.abs(M).max())

        tau = np.linalg.solve(J.T, B @ u)
        ddq_pin = Jinv @ pin.aba(pm, pd, qp, J @ dq, tau)
        ddq = ours.forward_dynamics(q, dq, u)
        err["forward_dynamics_rel"] = max(err["forward_dynamics_rel"],
                                          np.abs(ddq - ddq_pin).max() / max(1.0, np.abs(ddq).max()))
    return err


def per_call_ns(loops: dict, batches: int) -> dict:
    """(median, min) over batches of (batch time / calls) for each loop; loop() runs one batch and
    returns (ns, calls). The loops are interleaved batch by batch, so that a change of load on
    the machine hits all of them alike and the ratios stay meaningful."""
    samples = {name: [] for name in loops}
    for loop in loops.values():
        loop()  # warm-up
    for _ in range(batches):
        for name, loop in loops.items():
            ns, calls = loop()
            samples[name].append(ns / calls)
    return {name: (statistics.median(v), min(v)) for name, v in samples.items()}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batches", type=int, default=101, help="timed batches per row (median reported)")
    ap.add_argument("--calls", type=int, default=1000, help="calls per batch")
    ap.add_argument("--states", type=int, default=64, help="distinct random states cycled through")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", metavar="PATH", help="also write the results as JSON")
    args = ap.parse_args()

    ours = bp.Model.rabbit()
    pm, ids = build_pinocchio(ours.parameters)
    pd = pm.createData()
    A = np.asarray(ours.angle_map)
    J = P @ A  # q_pin = J q

    rng = np.random.default_rng(args.seed)
    qs, dqs, us = random_states(rng, args.states)

    err = verify(ours, pm, pd, ids, J, qs, dqs, us)
    print(f"bipedpbc {bp.__version__} vs Pinocchio {pin.__version__}, Python {platform.python_version()}, "
          f"numpy {np.__version__}")
    print(f"agreement over {args.states} random states (max): " +
          ", ".join(f"{k} {v:.1e}" for k, v in err.items()))
    ok = err["points_m"] < 1e-12 and err["potential_J"] < 1e-9 and \
        err["mass_matrix_rel"] < 1e-12 and err["forward_dynamics_rel"] < 1e-9
    if not ok:
        print("MODELS DISAGREE: timings are not comparable", file=sys.stderr)
        return 1

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load average {load:.2f} on {os.cpu_count()} CPUs")
    if load > 0.5 * (os.cpu_count() or 1):
        print("WARNING: the machine is busy; check that median and min agree")

    # Inputs in each library's own coordinates, precomputed; each loop walks the same list.
    reps = -(-args.calls // args.states)
    idx = list(range(args.states)) * reps
    Q = [qs[i] for i in idx]
    DQ = [dqs[i] for i in idx]
    U = [us[i] for i in idx]
    QP = [np.ascontiguousarray(J @ qs[i]) for i in range(args.states)]
    VP = [np.ascontiguousarray(J @ dqs[i]) for i in range(args.states)]
    TP = [np.ascontiguousarray(np.linalg.solve(J.T, B @ us[i])) for i in range(args.states)]
    QP, VP, TP = ([x[i] for i in idx] for x in (QP, VP, TP))
    n = len(idx)
    clock = time.perf_counter_ns
    mass_matrix, forward_dynamics, absolute_angles = ours.mass_matrix, ours.forward_dynamics, ours.absolute_angles
    crba, aba, normalize = pin.crba, pin.aba, pin.normalize

    def empty():
        t0 = clock()
        for q in Q:
            pass
        return clock() - t0, n

    def ours_floor():
        t0 = clock()
        for q in Q:
            absolute_angles(q)
        return clock() - t0, n

    def pin_floor():
        t0 = clock()
        for q in QP:
            normalize(pm, q)
        return clock() - t0, n

    def ours_M():
        t0 = clock()
        for q in Q:
            mass_matrix(q)
        return clock() - t0, n

    def pin_M():
        t0 = clock()
        for q in QP:
            crba(pm, pd, q)
        return clock() - t0, n

    def ours_fd():
        t0 = clock()
        for q, dq, u in zip(Q, DQ, U):
            forward_dynamics(q, dq, u)
        return clock() - t0, n

    def pin_fd():
        t0 = clock()
        for q, v, tau in zip(QP, VP, TP):
            aba(pm, pd, q, v, tau)
        return clock() - t0, n

    gc.disable()
    timed = per_call_ns({
        "empty loop": empty,
        "floor: bipedpbc absolute_angles(q)": ours_floor,
        "floor: pinocchio normalize(model, q)": pin_floor,
        "bipedpbc mass_matrix(q)": ours_M,
        "pinocchio crba(model, data, q)": pin_M,
        "bipedpbc forward_dynamics(q, dq, u)": ours_fd,
        "pinocchio aba(model, data, q, v, tau)": pin_fd,
    }, args.batches)
    gc.enable()
    rows = {name: med for name, (med, _) in timed.items()}
    ratio_M = rows["bipedpbc mass_matrix(q)"] / rows["pinocchio crba(model, data, q)"]
    ratio_fd = rows["bipedpbc forward_dynamics(q, dq, u)"] / rows["pinocchio aba(model, data, q, v, tau)"]

    print(f"{args.batches} batches x {n} calls, median ns per call from Python "
          "(includes each library's call overhead)\n")
    print(f"{'call':42s} {'median ns':>10s} {'min ns':>8s}")
    for name, (med, low) in timed.items():
        print(f"{name:42s} {med:10.0f} {low:8.0f}")
    print(f"\nratio bipedpbc / pinocchio: mass matrix {ratio_M:.2f}, forward dynamics {ratio_fd:.2f}"
          "  (< 1: bipedpbc faster)")

    if args.json:
        with open(args.json, "w") as f:
            json.dump({"benchmark": "bench_pinocchio", "unix_time": int(time.time()),
                       "bipedpbc": bp.__version__, "pinocchio": pin.__version__,
                       "python": platform.python_version(), "numpy": np.__version__,
                       "batches": args.batches, "calls_per_batch": n, "load_average_at_start": load, "agreement": err,
                       "median_ns_per_call": rows,
                       "min_ns_per_call": {name: low for name, (_, low) in timed.items()},
                       "ratio": {"mass_matrix": ratio_M, "forward_dynamics": ratio_fd}}, f, indent=2)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

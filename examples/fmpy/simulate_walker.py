"""Simulates BipedWalker.fmu with fmpy and plots the run (PNG).

    python examples/fmpy/simulate_walker.py                       # the packaged FMU, IDA-PBC, 10 s
    python examples/fmpy/simulate_walker.py --controller pbc --uncertainty 0.3 --seed 4
    python examples/fmpy/simulate_walker.py --push 3.0 3.1 -40     # -40 N m on the stance knee
    python examples/fmpy/simulate_walker.py --fmu BipedWalker.fmu --out walker.png

Needs fmpy and matplotlib; the FMU comes from `bipedpbc fmu --out PATH` or the installed package.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from fmpy import read_model_description, simulate_fmu  # noqa: E402

CONTROLLERS = {"ida-pbc": 1, "pbc": 2, "io-lin": 3}
LYAPUNOV = {"ida-pbc": "H_d", "pbc": "V", "io-lin": "|y|^2"}
OUTCOMES = {0: "running", 1: "completed", 2: "fell", 3: "invalid impact", 4: "solver failure"}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--fmu", type=Path, help="the FMU (default: the one shipped with bipedpbc)")
    ap.add_argument("--controller", choices=CONTROLLERS, default="ida-pbc")
    ap.add_argument("--stop-time", type=float, default=10.0)
    ap.add_argument("--step", type=float, default=1e-3, help="communication step, s")
    ap.add_argument("--uncertainty", type=float, default=0.0, help="controller-model error fraction")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--push", type=float, nargs=3, metavar=("T0", "T1", "TAU"),
                    help="disturbance torque TAU (N m) on the stance knee from T0 to T1 s")
    ap.add_argument("--out", type=Path, default=Path("walker.png"))
    args = ap.parse_args()

    if args.fmu is None:
        from bipedpbc.fmu import fmu_path
        args.fmu = fmu_path()
    start = {"controller": CONTROLLERS[args.controller], "uncertainty.fraction": args.uncertainty,
             "uncertainty.seed": args.seed}
    signal = None
    if args.push:
        t0, t1, tau = args.push
        # piecewise constant: fmpy takes the value after the jump at a repeated time
        times = [0.0, t0, t0, t1, t1, args.stop_time]
        knee = [0.0, 0.0, tau, tau, 0.0, 0.0]
        signal = np.zeros(len(times), dtype=[("time", float)] + [(f"tau_disturbance[{i}]", float) for i in range(1, 5)])
        signal["time"], signal["tau_disturbance[3]"] = times, knee
    res = simulate_fmu(str(args.fmu), stop_time=args.stop_time, output_interval=args.step, start_values=start,
                       input=signal)
    md = read_model_description(str(args.fmu))
    last = res[-1]
    status = OUTCOMES[int(last["outcome"])]
    print(f"{md.modelName}: {args.controller}, {status} at t = {last['time']:.3f} s after {last['step_count']} steps; "
          f"last step T = {last['last_step_period']:.4f} s, S = {last['last_step_length']:.4f} m")

    t = res["time"]
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    for i in range(1, 6):
        ax[0].plot(t, res[f"q[{i}]"], lw=0.8, label=f"q{i}")
    ax[0].set_ylabel("q (rad)")
    ax[0].legend(ncol=5, fontsize=8)
    for i in range(1, 5):
        ax[1].plot(t, res[f"u[{i}]"], lw=0.8, label=f"u{i}")
    ax[1].set_ylabel("u (N m)")
    u = np.abs(np.column_stack([res[f"u[{i}]"] for i in range(1, 5)]))
    ax[1].set_ylim(-1.2 * np.percentile(u, 99.5), 1.2 * np.percentile(u, 99.5))  # the first instants peak far higher
    ax[1].legend(ncol=4, fontsize=8)
    ax[2].semilogy(t, np.maximum(res["lyapunov"], 1e-16), lw=0.8)
    ax[2].set_ylabel(LYAPUNOV[args.controller])
    ax[3].plot(t, res["hip_x"], lw=0.8, label="hip x (m)")
    ax[3].plot(t, res["hip_z"], lw=0.8, label="hip z (m)")
    ax[3].step(t, 0.1 * res["step_count"], where="post", lw=0.8, label="steps / 10")
    ax[3].set_xlabel("t (s)")
    ax[3].legend(fontsize=8)
    if args.push:
        for a in ax:
            a.axvspan(args.push[0], args.push[1], color="0.85")
    fig.suptitle(f"BipedWalker.fmu in fmpy: {args.controller}, {status}")
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

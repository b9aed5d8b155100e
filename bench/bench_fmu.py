"""BipedWalker.fmu in fmpy against the library's own simulation: 10 s of walking (IDA-PBC, the
case-study start), 1 ms communication steps. Times

  fmpy       fmpy.simulate_fmu(stop_time=10, output_interval=1e-3), every output recorded
  C API      the FMU's binary driven from ctypes: fmi2DoStep + one fmi2GetReal of all Real
             outputs per step (what the FMU itself costs, without fmpy's recorder)
  library    bp.Simulator.advance_to(10) (record=False), and bp.simulate(steps=20) (~10.2 s,
             recording its trajectory)

and checks the FMU's outputs against bp.simulate on the 1 ms grid (max |difference|).

    .venv/bin/python bench/bench_fmu.py                  # table on stdout
    .venv/bin/python bench/bench_fmu.py --append bench/RESULTS.md --repeat 5
"""
from __future__ import annotations

import argparse
import ctypes as C
import datetime
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import fmpy

import bipedpbc as bp
from bipedpbc.fmu import fmu_path
from bipedpbc.simulation import make_controller, off_orbit_state

STOP, STEP = 10.0, 1e-3


def best(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times)


def library(gait, record):
    plant = bp.Model(gait.parameters)
    opt = bp.SimulationOptions()
    opt.record, opt.steps = record, 1000
    sim = bp.Simulator(plant, make_controller("ida-pbc", plant, gait), opt)
    sim.reset(*off_orbit_state(plant, gait))
    sim.advance_to(STOP)
    assert abs(sim.time - STOP) < 1e-12 and sim.outcome == bp.Outcome.running
    return sim


def c_api_loop(unzipped, md):
    dll = C.CDLL(str(Path(unzipped) / "binaries" / "linux64" / "BipedWalker.so"))
    dll.fmi2Instantiate.restype = C.c_void_p
    dll.fmi2Instantiate.argtypes = [C.c_char_p, C.c_int, C.c_char_p, C.c_char_p, C.c_void_p, C.c_int, C.c_int]
    for f in ("fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2FreeInstance"):
        getattr(dll, f).argtypes = [C.c_void_p]
    dll.fmi2DoStep.argtypes = [C.c_void_p, C.c_double, C.c_double, C.c_int]
    dll.fmi2GetReal.argtypes = [C.c_void_p, C.c_void_p, C.c_size_t, C.c_void_p]

    class Callbacks(C.Structure):
        _fields_ = [("logger", C.c_void_p), ("allocateMemory", C.c_void_p), ("freeMemory", C.c_void_p),
                    ("stepFinished", C.c_void_p), ("componentEnvironment", C.c_void_p)]

    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    vr = (C.c_uint * len(outputs))(*outputs)
    buf = (C.c_double * len(outputs))()
    cb = Callbacks()
    uri = (Path(unzipped) / "resources").as_uri().encode()

    def run():
        c = dll.fmi2Instantiate(b"bench", 1, md.guid.encode(), uri, C.byref(cb), 0, 0)
        dll.fmi2EnterInitializationMode(c)
        dll.fmi2ExitInitializationMode(c)
        n = int(round(STOP / STEP))
        for k in range(n):
            assert dll.fmi2DoStep(c, k * STEP, STEP, 1) == 0
            dll.fmi2GetReal(c, vr, len(outputs), buf)
        dll.fmi2FreeInstance(c)
    return run


def max_difference(fmu, gait):
    """max |FMU - bp.simulate| over q, dq, u, lyapunov, hip_x on the 1 ms grid, 20 steps, per controller."""
    out = {}
    for name, enum in (("ida-pbc", 1), ("pbc", 2), ("io-lin", 3)):
        res = fmpy.simulate_fmu(str(fmu), stop_time=30.0, output_interval=STEP,
                                start_values={"controller": enum, "max_steps": 20})
        ref = bp.simulate(make_controller(name, bp.Model(gait.parameters), gait), steps=20)
        keep = np.abs(ref.t - np.round(ref.t / STEP) * STEP) <= 1e-12
        keep[-1] = True
        assert len(res) == keep.sum()
        cols = [(f"q[{i}]", ref.q[keep][:, i - 1]) for i in range(1, 6)] + \
               [(f"dq[{i}]", ref.dq[keep][:, i - 1]) for i in range(1, 6)] + \
               [(f"u[{i}]", ref.u[keep][:, i - 1]) for i in range(1, 5)] + \
               [("lyapunov", ref.lyapunov[keep]), ("hip_x", ref.hip_x[keep]), ("time", ref.t[keep])]
        out[name] = max(float(np.max(np.abs(res[c] - want))) for c, want in cols)
    return out


def machine():
    cpu = "unknown CPU"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = f"{os.getloadavg()[0]:.1f}" if hasattr(os, "getloadavg") else "?"
    return (f"{cpu} ({os.cpu_count()} CPUs, load average {load} at the start), {platform.system()} "
            f"{platform.release()}, Python {platform.python_version()}, fmpy {fmpy.__version__}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--append", type=Path, help="append the section to this markdown file (e.g. bench/RESULTS.md)")
    args = ap.parse_args()

    fmu = fmu_path()
    md = fmpy.read_model_description(str(fmu))
    gait = bp.Gait.default()
    unzipped = fmpy.extract(str(fmu), tempfile.mkdtemp(prefix="bench_fmu_"))

    rows = [
        ("fmpy.simulate_fmu, 1 ms, all outputs recorded",
         best(lambda: fmpy.simulate_fmu(str(fmu), stop_time=STOP, output_interval=STEP), args.repeat)),
        ("FMU through ctypes: fmi2DoStep + fmi2GetReal(all outputs)", best(c_api_loop(unzipped, md), args.repeat)),
        ("bp.Simulator.advance_to(10), record=False", best(lambda: library(gait, False), args.repeat)),
        ("bp.Simulator.advance_to(10), record=True", best(lambda: library(gait, True), args.repeat)),
        ("bp.simulate(steps=20) (10.2 s simulated, recorded)",
         best(lambda: bp.simulate(make_controller("ida-pbc", bp.Model(gait.parameters), gait), steps=20), args.repeat)),
    ]
    ref = rows[2][1][0]
    diff = max_difference(fmu, gait)

    lines = [
        "",
        f"## FMU: BipedWalker.fmu in fmpy vs the library ({datetime.date.today().isoformat()})",
        "",
        f"`bench/bench_fmu.py --repeat {args.repeat}`; {machine()}; bipedpbc {bp.__version__}. "
        f"IDA-PBC, 1 ms hold, the case-study start, {STOP:g} s of walking (about 20 steps), 1 ms "
        "communication steps. Wall time, best (median) of the repeats.",
        "",
        "| run | wall time (s) | vs library |",
        "|---|---|---|",
    ]
    for label, (lo, med) in rows:
        lines.append(f"| {label} | {lo:.3f} ({med:.3f}) | {lo / ref:.1f}x |")
    n = int(round(STOP / STEP))
    lines += [
        "",
        f"Per communication step: fmpy adds {(rows[0][1][0] - rows[1][1][0]) / n * 1e6:.0f} us (its Python loop and "
        f"recorder) to the {(rows[1][1][0] - ref) / n * 1e6:.0f} us that the FMU's C API (ctypes calls, output "
        "evaluation) adds to the library's own integration.",
        "",
        "FMU outputs against `bp.simulate` for the same settings, 20 steps, on the 1 ms grid (q, dq, u, "
        "Lyapunov value, hip x, time), max |difference|: " +
        ", ".join(f"{k} {v:.1e}" for k, v in diff.items()) + ".",
        "",
    ]
    text = "\n".join(lines)
    print(text)
    if args.append:
        args.append.parent.mkdir(parents=True, exist_ok=True)
        if not args.append.exists():
            args.append.write_text("# Benchmark results\n")
        with open(args.append, "a") as f:  # other benchmarks write here too: append only
            f.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())

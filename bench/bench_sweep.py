"""Monte-Carlo sweeps: wall time of N uncertain 20-step IDA-PBC walks (40 % model error, "signs"
draws) run in this process and on a local Dask cluster of 2 workers (its start-up included),
and the start-up alone. The rows must be the same either way (checked). The crossover sets
bipedpbc.studies.SERIAL_BELOW.

    .venv/bin/python bench/bench_sweep.py                 # N = 50, 200, 1000
    .venv/bin/python bench/bench_sweep.py --runs 100 400  # other sizes; --json PATH
"""
import argparse
import json
import os
import time

import bipedpbc.studies as st


def spec(n: int) -> st.SweepSpec:
    return st.SweepSpec(controllers=("ida-pbc",), fractions=(0.4,), draws=n)


def timed(f):
    wall, cpu = time.perf_counter(), time.process_time()
    out = f()
    return out, time.perf_counter() - wall, time.process_time() - cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, nargs="+", default=[50, 200, 1000])
    ap.add_argument("--json")
    args = ap.parse_args()
    print(f"bench_sweep: load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")
    def open_and_close():
        with st.cluster(workers=2):
            pass
    _, startup, _ = timed(open_and_close)
    print(f"local cluster of 2 workers: {startup:.2f} s to start and close")
    results = []
    for n in args.runs:
        serial, t_serial, cpu_serial = timed(lambda: st.sweep(spec(n), progress=False, serial_below=n + 1))
        dask, t_dask, _ = timed(lambda: st.sweep(spec(n), workers=2, progress=False, serial_below=0))
        same = [repr(r) for r in serial] == [repr(r) for r in dask]  # repr: NaN equals NaN
        print(f"{n:5d} runs: serial {t_serial:6.2f} s ({1e3 * cpu_serial / n:.1f} ms CPU per walk), "
              f"2 workers {t_dask:6.2f} s (start-up included); same rows: {same}")
        results.append({"runs": n, "serial_s": t_serial, "dask_2_workers_s": t_dask, "serial_cpu_ms_per_walk":
                        1e3 * cpu_serial / n, "same_rows": same})
        if not same:
            raise SystemExit("bench_sweep: the serial and the Dask rows differ")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"cluster_startup_s": startup, "sweeps": results}, f, indent=1)


if __name__ == "__main__":
    main()

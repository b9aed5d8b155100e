"""Monte-Carlo sweeps: wall time of N uncertain 20-step IDA-PBC walks (40 % model error, "signs"
draws) run on one thread, on 2 threads of this process (`sweep`'s default) and on a local Dask
cluster of 2 worker processes (its start-up included), and the cluster's start-up alone. The rows
must be the same every way (checked).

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


def on_dask(n: int):
    with st.cluster(workers=2) as client:
        return st.sweep(spec(n), client=client, progress=False)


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
    print(f"local Dask cluster of 2 workers: {startup:.2f} s to start and close")
    results = []
    for n in args.runs:
        one, t_one, cpu_one = timed(lambda: st.sweep(spec(n), workers=1, progress=False))
        two, t_two, _ = timed(lambda: st.sweep(spec(n), workers=2, progress=False))
        dask, t_dask, _ = timed(lambda: on_dask(n))
        same = [repr(r) for r in one] == [repr(r) for r in two] == [repr(r) for r in dask]  # repr: NaN == NaN
        print(f"{n:5d} runs: 1 thread {t_one:6.2f} s ({1e3 * cpu_one / n:.1f} ms CPU per walk), "
              f"2 threads {t_two:6.2f} s, Dask 2 workers {t_dask:6.2f} s (start-up included); same rows: {same}")
        results.append({"runs": n, "one_thread_s": t_one, "two_threads_s": t_two, "dask_2_workers_s": t_dask,
                        "cpu_ms_per_walk": 1e3 * cpu_one / n, "same_rows": same})
        if not same:
            raise SystemExit("bench_sweep: the rows differ between the ways of running")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"cluster_startup_s": startup, "sweeps": results}, f, indent=1)


if __name__ == "__main__":
    main()

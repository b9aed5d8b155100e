"""Robustness studies: the controller's model is wrong, the plant is nominal (docs/uncertainty.md).

`run_case` is one closed-loop run, a pure function of its arguments (so a rerun with the same seed
gives the same row, whatever the scheduler); `sweep` runs many of them on threads of this process
(the walks run in C++ with the GIL released), or on Dask: a client of `cluster` (a local cluster on
loopback, or an existing scheduler when its address is given).
"""
from __future__ import annotations

import csv
import logging
import numbers
import os
import sys
from concurrent.futures import ThreadPoolExecutor
from concurrent.futures import as_completed as as_completed_threads
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Dict, Iterable, List, Optional, Sequence, Union

import numpy as np

from .files import atomic_path
from ._core import Controller, Gait, Model, Parameters, SimulationOptions

# What counts as a success (docs/uncertainty.md): all steps done, the last steps near the
# targets, and the Lyapunov value at the impacts not growing over the last impacts.
PERIOD_TOLERANCE = 0.02       # relative, last 5 steps
LENGTH_TOLERANCE = 0.02
LYAPUNOV_GROWTH = 1.05        # value at the last impact <= this x value 10 impacts earlier ...
LYAPUNOV_FLOOR = 1e-3         # ... or below this (hold floor and noise are far below it)


def uncertain_model(parameters: Parameters, fraction: float, seed: int, distribution: str = "signs",
                    lengths: bool = False) -> Model:
    """The controller's model under the uncertainty protocol of docs/uncertainty.md: every mass,
    inertia and CoM distance (and optionally length) scaled by (1 + fraction * s_i)."""
    return Model(parameters.perturbed(fraction, seed, distribution, lengths))


STARTS = ("case-study", "orbit")


def plant_model(gait: Gait, plant_json: Optional[str] = None) -> Model:
    """The robot a study walks: the gait's own, or the parameter file text `plant_json` (the
    controllers keep the gait's model, so this is a model error of its own; same lengths)."""
    return Model(Parameters.from_json(plant_json)) if plant_json else Model(gait.parameters)


def condition_label(conditions: Optional[Dict[str, object]]) -> str:
    """A short stable text for a set of real-robot keywords ('' for the ideal robot)."""
    return " ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in sorted((conditions or {}).items()))


def judge(steps: List[dict], requested: int, gait: Gait) -> Dict[str, object]:
    """Success criteria of one run from its step records."""
    last = steps[-5:]
    t_err = max((abs(s["period"] - gait.period) / gait.period for s in last), default=np.inf)
    s_err = max((abs(s["length"] - gait.step_length) / gait.step_length for s in last), default=np.inf)
    lyap = [s["lyapunov_at_impact"] for s in steps]
    if len(lyap) > 10:
        ref = lyap[-11]
    else:
        ref = lyap[0] if lyap else np.inf
    settled = bool(lyap) and (lyap[-1] <= LYAPUNOV_GROWTH * ref or lyap[-1] <= LYAPUNOV_FLOOR)
    ok = len(steps) >= requested and t_err <= PERIOD_TOLERANCE and s_err <= LENGTH_TOLERANCE and settled
    return {"success": bool(ok), "period_error": float(t_err), "length_error": float(s_err),
            "lyapunov_settled": bool(settled)}


_GAITS: Dict[tuple, tuple] = {}


def _gait_and_plant(gait_json: Optional[str], plant_json: Optional[str]) -> tuple:
    """The sweep's gait and plant, parsed once per process (every case of a sweep has the same)."""
    key = (gait_json, plant_json)
    found = _GAITS.get(key)
    if found is None:  # the value made here is the one returned: a sweep's threads may clear the dict
        gait = Gait.from_json(gait_json) if gait_json else Gait.default()
        found = (gait, plant_model(gait, plant_json))
        if len(_GAITS) >= 8:
            _GAITS.clear()
        _GAITS[key] = found
    return found


def run_case(controller: Union[str, Callable[[Model, Gait], Controller]], fraction: float, seed: int,
             gain: Optional[float] = None,
             distribution: str = "signs", steps: int = 20,
             control_period: float = SimulationOptions().control_period,
             unilateral_contact: bool = True, gait_json: Optional[str] = None,
             gains: Optional[Dict[str, object]] = None, return_result: bool = False,
             conditions: Optional[Dict[str, object]] = None, start: str = "case-study",
             plant_json: Optional[str] = None):
    """One closed-loop run with the controller's model perturbed by (fraction, seed). `controller`
    is a law's name, or a factory (model, gait) -> Controller such as a bp.Controller subclass
    written in Python (then without gain or gains). `gain` is
    the law's tuning rate (bp.REGISTRY says what it sets): for ida-pbc R1 = R2 = gain; for pbc and
    io-lin it is the pole frequency omega (Kp = omega^2 ..., Kd = 2 omega ...); `gains` instead sets them by name, as
    make_controller does. `conditions` are real-robot keywords of bp.simulate (torque_limit, mu,
    encoder_resolution, delay_samples, velocity, ...; docs/hardware.md); `start` is "case-study"
    (the documented off-orbit start) or "orbit" (the gait's own post-impact state); `plant_json`
    a parameter file's text for the plant (default the gait's robot). Returns one
    table row; with return_result=True the run is recorded and (row, SimulationResult,
    controller) returned, (row, None, None) for an invalid model."""
    if start not in STARTS:
        raise ValueError(f"run_case: start must be one of {', '.join(STARTS)}, got {start!r}")
    from .simulation import _default_start, controller_gains, make_controller, orbit_state, simulate

    if gain is not None and gains:
        raise ValueError("run_case: give gain or gains, not both")
    if callable(controller) and (gain is not None or gains):
        raise ValueError("run_case: a controller factory takes no gain or gains")
    gait, plant = _gait_and_plant(gait_json, plant_json)
    row: Dict[str, object] = {"controller": controller if isinstance(controller, str) else "", "fraction": fraction,
                              "seed": seed, "start": start, "conditions": condition_label(conditions),
                              "gain": gain if gain is not None else "", "distribution": distribution,
                              "unilateral_contact": unilateral_contact}
    try:
        model = uncertain_model(gait.parameters, fraction, seed, distribution)
    except ValueError as e:
        row.update(status="invalid_model", reason=str(e), steps=0, success=False, period_error=np.inf,
                   peak_torque=np.nan, peak_friction_ratio=np.nan, saturated_fraction=np.nan,
                   length_error=np.inf, lyapunov_settled=False, lyapunov_first=np.nan, lyapunov_last=np.nan)
        return (row, None, None) if return_result else row
    # The registry's tuning rate: R1 = R2 = r I for ida-pbc, the pole frequency for the others.
    if callable(controller):
        c = controller(model, gait)
        row["controller"] = c.name
    else:
        gains = controller_gains(controller, gait, float(gain)) if gain is not None else dict(gains or {})
        c = make_controller(controller, model, gait, **gains)
    x0 = orbit_state(plant, gait) if start == "orbit" else _default_start(plant, gait)
    result = simulate(c, *x0, plant=plant, steps=steps, control_period=control_period,
                      unilateral_contact=unilateral_contact, record=return_result, **(conditions or {}))
    row.update(status=result.status, reason=result.reason, steps=len(result.steps),
               peak_torque=result.peak_torque, peak_friction_ratio=result.peak_friction_ratio,
               saturated_fraction=result.saturated_fraction,
               lyapunov_first=result.steps[0]["lyapunov_at_impact"] if result.steps else np.nan,
               lyapunov_last=result.steps[-1]["lyapunov_at_impact"] if result.steps else np.nan,
               **judge(result.steps, steps, gait))
    return (row, result, c) if return_result else row


@dataclass
class SweepSpec:
    controllers: Sequence[str] = ("ida-pbc", "pbc")
    fractions: Sequence[float] = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
    draws: int = 10
    seed: int = 2022
    gains: Sequence[Optional[float]] = (None,)
    distribution: str = "signs"
    steps: int = 20
    unilateral_contact: bool = True
    conditions: Dict[str, object] = field(default_factory=dict)  # real-robot keywords (docs/hardware.md)
    start: str = "case-study"
    gait_json: Optional[str] = None   # the gait file's text (default the shipped gait)
    plant_json: Optional[str] = None  # the plant's parameter file text (default the gait's robot)

    def cases(self) -> List[dict]:
        """Every run, in a fixed order. Draw k uses seed + k for every fraction, controller and
        gain (common random numbers: the comparison sees the same parameter directions)."""
        return [dict(controller=c, fraction=float(f), seed=self.seed + k, gain=g,
                     distribution=self.distribution, steps=self.steps, unilateral_contact=self.unilateral_contact,
                     conditions=dict(self.conditions), start=self.start, gait_json=self.gait_json,
                     plant_json=self.plant_json)
                for c in self.controllers for g in self.gains for f in self.fractions for k in range(self.draws)]


@contextmanager
def cluster(scheduler: Optional[str] = None, workers: Optional[int] = None):
    """A Dask Client on the scheduler at address `scheduler`, or on a new local cluster of
    `workers` processes (default min(2, cores)) on 127.0.0.1. Closes what it opened: the client,
    and the local cluster (never a scheduler it was given)."""
    from distributed import Client, LocalCluster

    if scheduler:
        with Client(scheduler) as client:
            yield client
        return
    n = workers or min(2, os.cpu_count() or 1)
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, silence_logs=logging.ERROR) as local, Client(local) as client:
        yield client


def sweep(spec: SweepSpec, scheduler: Optional[str] = None, workers: Optional[int] = None,
          progress: bool = True, client=None) -> List[dict]:
    """Runs every case of `spec` and returns the rows in the order of spec.cases(): on the Dask
    `client` if given (it stays open), on a client of the Dask scheduler at address `scheduler`,
    or else here, on `workers` threads (default min(2, cores)). The walks run in C++ with the GIL
    released, so threads use the cores with no cluster to start (bench/bench_sweep.py); every way
    gives the same rows."""
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, numbers.Integral) or workers < 1):
        raise ValueError(f"sweep: workers must be a positive integer, got {workers!r}")
    cases = spec.cases()
    rows: List[Optional[dict]] = [None] * len(cases)
    with _progress(len(cases), progress) as done:
        if client is None and scheduler is None:
            _run_on_threads(cases, rows, int(workers or min(2, os.cpu_count() or 1)), done)
            return rows  # type: ignore[return-value]
        from distributed import as_completed

        # Cases go to the workers in chunks (up to 20): one task per walk costs Dask about a fifth
        # of the walk (bench/RESULTS.md).
        size = max(1, min(20, len(cases) // 16))
        with (nullcontext(client) if client is not None else cluster(scheduler)) as client:
            futures = [client.submit(_run_cases, cases[i:i + size], pure=False) for i in range(0, len(cases), size)]
            first = {f.key: i * size for i, f in enumerate(futures)}
            for fut in as_completed(futures):
                chunk = fut.result()
                rows[first[fut.key]:first[fut.key] + len(chunk)] = chunk
                for _ in chunk:
                    done()
    return rows  # type: ignore[return-value]


def _run_on_threads(cases: List[dict], rows: List[Optional[dict]], n: int, done: Callable[[], None]) -> None:
    """run_case over `cases` into `rows` on n threads (n = 1: in this thread). On an error or
    Ctrl-C the walks not yet started are dropped, the running ones finish, and it is raised."""
    if n == 1:
        for i, c in enumerate(cases):
            rows[i] = run_case(**c)
            done()
        return
    pool = ThreadPoolExecutor(n, thread_name_prefix="bipedpbc-sweep")
    try:
        index = {pool.submit(run_case, **c): i for i, c in enumerate(cases)}
        for fut in as_completed_threads(index):
            rows[index[fut]] = fut.result()
            done()
    finally:  # after an error or Ctrl-C: drop what has not started, wait for what runs
        pool.shutdown(wait=True, cancel_futures=True)


def _run_cases(cases: List[dict]) -> List[dict]:
    return [run_case(**c) for c in cases]


@contextmanager
def _progress(total: int, shown: bool):
    """A tqdm bar on stderr (or nothing); yields the function that counts one run done."""
    if not shown:
        yield lambda: None
        return
    from tqdm import tqdm
    with tqdm(total=total, desc="sweep", unit="run", file=sys.stderr) as bar:
        yield lambda: bar.update(1)


COLUMNS = ["controller", "gain", "fraction", "seed", "distribution", "unilateral_contact", "status", "steps", "success", "period_error",
           "length_error", "lyapunov_settled", "lyapunov_first", "lyapunov_last", "reason", "start", "conditions",
           "peak_torque", "peak_friction_ratio", "saturated_fraction"]


def save_table(rows: Iterable[dict], path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()})
    return path


def success_rates(rows: Iterable[dict]) -> Dict[tuple, float]:
    """{(controller, gain, fraction): success rate}."""
    acc: Dict[tuple, List[bool]] = {}
    for r in rows:
        acc.setdefault((r["controller"], r["gain"], r["fraction"]), []).append(bool(r["success"]))
    return {k: float(np.mean(v)) for k, v in acc.items()}

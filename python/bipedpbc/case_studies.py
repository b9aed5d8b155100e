"""The paper's case study I (nominal model, off-orbit start, 20 steps) for the three controllers,
with its figures and the measured numbers. Used by `bipedpbc reproduce` and docs/scripts."""
from __future__ import annotations

from pathlib import Path
from typing import Callable, Optional

import numpy as np

from ._core import Gait, Model
from .poincare import analyse_poincare
from .plots import case_study_figures, lyapunov_figure, tracking_errors
from .simulation import (CASE_STUDY_Q_OFFSET, CASE_STUDY_VELOCITY_SCALE, CONTROLLERS, DEFAULT_RATE, REGISTRY,
                         make_controller, off_orbit_state, simulate)
from .studies import plant_model, run_case


def decay_rate(t: np.ndarray, value: np.ndarray, lo: float = 1e-6) -> float:
    """Exponential decay rate -d ln(value)/dt, a least-squares fit over the samples whose value is
    above both lo * value[0] and the noise floor 1e-12."""
    v = np.asarray(value)
    w = (v > v[0] * lo) & (v > 1e-12)
    if w.sum() < 3:
        return float("nan")
    return float(-np.polyfit(t[w], np.log(v[w]), 1)[0])


def _step_table(result, gait: Gait) -> dict:
    last = result.steps[-5:]
    return {
        "status": result.status, "reason": result.reason, "steps": len(result.steps),
        "last5_period_max_rel_error": max(abs(s["period"] - gait.period) / gait.period for s in last) if last else None,
        "last5_length_max_rel_error": max(abs(s["length"] - gait.step_length) / gait.step_length for s in last) if last else None,
        "lyapunov_at_impacts": [s["lyapunov_at_impact"] for s in result.steps],
        "wall_time_s": result.wall_time, "solver_steps": result.solver_steps, "rhs_evaluations": result.rhs_evaluations,
    }


def case_study_1(outdir: Path, gait: Optional[Gait] = None, steps: int = 20, poincare: bool = True,
                 say: Callable[[str], None] = print, plant_json: Optional[str] = None) -> dict:
    """Runs case study I for every controller with the 1 ms hold and with continuous control,
    writes the figures into outdir (prefix cs1_<controller>_) and returns the measured numbers.
    `plant_json`: the plant's parameter file text (default the gait's robot)."""
    gait = gait or Gait.default()
    model, plant = Model(gait.parameters), plant_model(gait, plant_json)
    outdir = Path(outdir)
    report = {"initial_condition": {"q_offset": list(CASE_STUDY_Q_OFFSET), "velocity_scale": CASE_STUDY_VELOCITY_SCALE},
              "gains": {spec["name"]: {"rate": DEFAULT_RATE, "gains": spec["rate"]} for spec in REGISTRY},
              "controllers": {}}
    for name in CONTROLLERS:
        entry = {}
        for label, period in (("hold_1ms", 1e-3), ("continuous", 0.0)):
            controller = make_controller(name, model, gait)
            result = simulate(controller, *off_orbit_state(plant, gait), plant=plant, steps=steps,
                              control_period=period)
            row = _step_table(result, gait)
            first = result.step == 0
            row["decay_rate_first_step"] = decay_rate(result.t[first], result.lyapunov[first])
            entry[label] = row
            if label == "hold_1ms":
                figs = case_study_figures(result, controller, model, outdir, prefix=f"cs1_{name}_",
                                          title="Case study I")
                entry["figures"] = {k: p.name for k, p in figs.items()}
                result.save(outdir / f"cs1_{name}")
            say(f"  case study I, {name:7s} {label:10s}: {row['status']}, {row['steps']} steps, "
                f"decay rate {row['decay_rate_first_step']:.1f}/s, {row['wall_time_s'] * 1e3:.0f} ms")
        if poincare:
            a = analyse_poincare(make_controller(name, model, gait), plant)
            entry["poincare"] = {"spectral_radius": a.spectral_radius, "residual": a.residual,
                                 "eigenvalue_moduli": np.abs(a.eigenvalues).tolist(),
                                 "eigenvalues": [[float(z.real), float(z.imag)] for z in a.eigenvalues]}
            say(f"  full-order Poincare map, {name}: spectral radius {a.spectral_radius:.6f}")
        report["controllers"][name] = entry
    return report


CASE2_SEED = 1  # the uncertainty draw of case study II (signs protocol); the sweeps vary it
# [6] with weak scalar gains (Kp = 400 I, Kd = 40 I): nominally it walks too, but it converges
# far more slowly than IDA-PBC; run beside the tuned gains to show how much the comparison
# depends on the unpublished gains of [6].
WEAK_PBC_GAINS = {"Kp": 400.0, "Kd": 40.0}
CASE2_CONTROLLERS = ("ida-pbc", "pbc", "pbc-weak")
# the columns of run_case's row that case study II reports (beside the Lyapunov values at impacts)
CASE2_FIELDS = ("status", "reason", "steps", "success", "period_error", "length_error", "lyapunov_settled")


def case_study_2(outdir: Path, gait: Optional[Gait] = None, fractions=(0.1, 0.2, 0.3, 0.4), seed: int = CASE2_SEED,
                 beyond: bool = True, steps: int = 20, unilateral_contact: bool = True,
                 say: Callable[[str], None] = print, figure_prefix: str = "", plant_json: Optional[str] = None) -> dict:
    """IDA-PBC and [6] (tuned gains, and weak ones) with the case-study-I gains against a wrong
    controller model, at each fraction and then in steps of 0.1 beyond the last one until IDA-PBC
    and tuned [6] both fail (or 0.9). Each run is a studies.run_case. Writes the paper's Fig. 7
    (H_d of IDA-PBC at 40 %) and Fig. 8 (V of [6] at 40 %, for both gain sets)."""
    gait_json = (gait or Gait.default()).to_json()  # run_case takes the gait as its file text
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    todo = list(fractions)
    rows = []
    figs = {}
    while todo:
        frac = round(todo.pop(0), 6)
        failed = 0
        for name in CASE2_CONTROLLERS:
            base, gains = ("pbc", WEAK_PBC_GAINS) if name == "pbc-weak" else (name, {})
            run, result, controller = run_case(base, frac, seed, steps=steps, unilateral_contact=unilateral_contact,
                                               gait_json=gait_json, gains=gains, return_result=True,
                                               plant_json=plant_json)
            if result is None:
                raise ValueError(run["reason"])  # no valid controller model at this fraction
            lyap = [s["lyapunov_at_impact"] for s in result.steps]
            rows.append({"controller": name, "fraction": frac, **{k: run[k] for k in CASE2_FIELDS},
                         "lyapunov_at_impacts": lyap,
                         "increases_at_impacts": [i + 2 for i in range(len(lyap) - 1) if lyap[i + 1] > lyap[i] * 1.001]})
            failed += name != "pbc-weak" and not run["success"]
            check = "with the contact check" if unilateral_contact else "without the contact check (the paper's)"
            say(f"  case study II {check}, {name:7s} at {100 * frac:3.0f} %: {run['status']}, {run['steps']} steps, "
                f"success {run['success']}")
            if abs(frac - 0.4) < 1e-9:
                fig = figure_prefix + {"ida-pbc": "fig7_ida_pbc_40", "pbc": "fig8_pbc_40",
                                       "pbc-weak": "fig8_pbc_weak_gains_40"}[name]
                err = tracking_errors(controller, result.q, result.dq)
                figs[fig] = lyapunov_figure(result, err["lyapunov"], outdir / f"{fig}.png",
                                            f"Case study II, 40 % uncertainty: {name}"
                                            + ("" if unilateral_contact else " (without the contact check)")).name
                # the impact values come from the runs' own records: the figure redraws them
        if beyond and not todo and failed < 2 and frac < 0.85:
            todo.append(frac + 0.1)
    return {"seed": seed, "unilateral_contact": unilateral_contact, "rows": rows, "figures": figs}

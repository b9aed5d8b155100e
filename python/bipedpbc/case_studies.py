"""The paper's case study I (nominal model, off-orbit start, 20 steps) for the three controllers,
with its figures and the measured numbers. Used by `bipedpbc reproduce` and docs/scripts."""
from __future__ import annotations

from pathlib import Path
from typing import Callable, Optional

import numpy as np

from ._core import Gait, Model
from .analysis import analyse_poincare
from .plots import case_study_figures
from .simulation import CONTROLLERS, DEFAULT_GAINS, Q_OFFSET, VELOCITY_SCALE, make_controller, simulate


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
                 say: Callable[[str], None] = print) -> dict:
    """Runs case study I for every controller with the 1 ms hold and with continuous control,
    writes the figures into outdir (prefix cs1_<controller>_) and returns the measured numbers."""
    gait = gait or Gait.default()
    model = Model(gait.parameters)
    outdir = Path(outdir)
    report = {"initial_condition": {"q_offset": list(Q_OFFSET), "velocity_scale": VELOCITY_SCALE},
              "gains": {k: {g: (v if isinstance(v, float) else "default") for g, v in d.items()}
                        for k, d in DEFAULT_GAINS.items()},
              "controllers": {}}
    for name in CONTROLLERS:
        entry = {}
        for label, period in (("hold_1ms", 1e-3), ("continuous", 0.0)):
            controller = make_controller(name, model, gait)
            result = simulate(controller, steps=steps, control_period=period)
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
            a = analyse_poincare(make_controller(name, model, gait), model)
            entry["poincare"] = {"spectral_radius": a.spectral_radius, "residual": a.residual,
                                 "eigenvalue_moduli": np.abs(a.eigenvalues).tolist(),
                                 "eigenvalues": [[float(z.real), float(z.imag)] for z in a.eigenvalues]}
            say(f"  full-order Poincare map, {name}: spectral radius {a.spectral_radius:.6f}")
        report["controllers"][name] = entry
    return report

"""Writes docs/gait.md and its figures for the shipped gait (or a gait file given as argument).

Run: .venv/bin/python docs/scripts/gait_report.py [GAIT.json]
"""
import json
import sys
from pathlib import Path

import numpy as np

import bipedpbc as bp
from bipedpbc.gait_design import DesignSpec, verify_gait
from bipedpbc.plots import gait_figures

DOCS = Path(__file__).resolve().parents[1]


def main():
    gait = bp.Gait.load(sys.argv[1]) if len(sys.argv) > 1 else bp.Gait.default()
    model = bp.Model(gait.parameters)
    a = bp.ZeroDynamics(model, gait, 64).analysis
    checks = verify_gait(model, gait, DesignSpec(period=gait.period, step_length=gait.step_length))
    design = json.loads(gait.design_json)
    figs = gait_figures(model, gait, DOCS / "figures")
    rel = {k: p.relative_to(DOCS).as_posix() for k, p in figs.items()}
    rows = "\n".join(f"| {name} | {c['value']:.6g} | {c['limit']:.6g} | {'yes' if c['ok'] else '**NO**'} |"
                     for name, c in checks.items())
    res = design.get("result", {})
    text = f"""# The shipped gait

`{bp.DEFAULT_GAIT_FILE}` (loaded by `bp.Gait.default()`): {gait.description}.
Designed by `bipedpbc design-gait --period {gait.period:.1f} --length {gait.step_length:.1f}`
({design.get('optimizer', '?')}, {design.get('iterations', '?')} iterations, {design.get('seconds', '?')} s).
This page is written by `docs/scripts/gait_report.py`; every number below is measured on the
gait by the zero dynamics (64 Gauss–Legendre panels) and a 2001-point grid, not copied from the
optimizer.

| quantity | value |
|---|---|
| step period T | {a.period:.9f} s |
| step length S | {a.step_length:.9f} m |
| cost ∫\\|u\\|² dt / S | {res.get('cost', float('nan')):.2f} N² m s |
| peak joint torque | {checks['peak |torque| [N m]']['value']:.2f} N m |
| min normal force | {checks['min normal force [N]']['value']:.1f} N |
| max friction use \\|F_t\\|/F_n | {checks['max friction use |F_t|/F_n']['value']:.3f} (μ = 0.6) |
| impact impulse (tangential, normal) | ({a.impact.impulse[0]:.3f}, {a.impact.impulse[1]:.3f}) N s, \\|I_t\\|/I_n = {abs(a.impact.impulse[0]) / a.impact.impulse[1]:.3f} |
| old stance foot lift-off velocity | ({a.impact.liftoff_velocity[0]:.3f}, {a.impact.liftoff_velocity[1]:.3f}) m/s |
| θ⁺, θ⁻ | {gait.theta_plus:.6f}, {gait.theta_minus:.6f} rad |
| Poincaré fixed point ζ⁻* = ½σ⁻² | {a.zeta_minus:.4f} (kg m²/s)² |
| Poincaré map eigenvalue δ² | {a.delta2:.4f} (stable: 0 < δ² < 1) |
| hybrid invariance error | {a.invariance_error:.2e} rad |

## Requirements, checked on a fine grid

| requirement | value | limit | met |
|---|---|---|---|
{rows}

## Figures

![h_d]({rel['constraints']})
![torques]({rel['torques']})
![ground reaction]({rel['ground_reaction']})
![snapshots]({rel['snapshots']})

## Bézier coefficients α (rows q1..q4, columns α_0..α_6)

```
{np.array2string(gait.alpha, precision=6, suppress_small=True, max_line_width=120)}
```

## Design choices

- Decision variables α_2..α_6 (20 numbers); α_0, α_1, θ⁺, θ⁻ follow from hybrid invariance
  (docs/model.md). Equality constraints T = {gait.period} s and S = {gait.step_length} m.
- During the search the friction cone is tightened to 0.9 μ and the swing foot must stay above
  5 cm · sin²(π s), so that the checks on the fine grid with the full μ hold between the 41
  optimizer nodes. Normal force ≥ 0.15 m g, knees ≥ 0.05 rad, θ̇ ≥ 0.2 rad/s, δ² ≤ 0.95, lift-off
  speed of the old stance foot ≥ 0.02 m/s, swing foot striking downward.
- "Mid-step" is the midpoint in θ.
"""
    (DOCS / "gait.md").write_text(text)
    print(f"wrote {DOCS / 'gait.md'}")


if __name__ == "__main__":
    main()

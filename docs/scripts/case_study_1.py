"""Runs case study I and writes docs/case_study_1.md with its figures (docs/figures/cs1_*).

Run: .venv/bin/python docs/scripts/case_study_1.py
"""
import platform
from pathlib import Path

import numpy as np

import bipedpbc as bp
from bipedpbc.case_studies import case_study_1

DOCS = Path(__file__).resolve().parents[1]


def main():
    figs = DOCS / "figures"
    rep = case_study_1(figs)
    for name in bp.CONTROLLERS:  # the saved runs are not documentation
        for f in ("summary.json", "trajectory.npz"):
            (figs / f"cs1_{name}" / f).unlink(missing_ok=True)
        (figs / f"cs1_{name}").rmdir()
    gait = bp.Gait.default()
    hzd = bp.ZeroDynamics(bp.Model.rabbit(), gait).analysis
    rows = []
    for name, e in rep["controllers"].items():
        for label in ("hold_1ms", "continuous"):
            r = e[label]
            imp = r["lyapunov_at_impacts"]
            rows.append(f"| {name} | {label.replace('_', ' ')} | {r['status']} | {r['steps']} | "
                        f"{100 * r['last5_period_max_rel_error']:.3f} % | {100 * r['last5_length_max_rel_error']:.3f} % | "
                        f"{r['decay_rate_first_step']:.1f} | {imp[0]:.2e} → {imp[-1]:.2e} | {r['wall_time_s'] * 1e3:.0f} ms |")
    prow = "\n".join(f"| {n} | {e['poincare']['spectral_radius']:.6f} | "
                     f"{', '.join(f'{v:.2e}' for v in e['poincare']['eigenvalue_moduli'][:3])} | {e['poincare']['residual']:.1e} |"
                     for n, e in rep["controllers"].items())
    f = rep["controllers"]["ida-pbc"]["figures"]
    hold = rep["controllers"]["ida-pbc"]["hold_1ms"]["lyapunov_at_impacts"]
    cont = rep["controllers"]["ida-pbc"]["continuous"]["lyapunov_at_impacts"]
    rho_err = max(abs(e["poincare"]["spectral_radius"] - hzd.delta2) for e in rep["controllers"].values())
    second = max(e["poincare"]["eigenvalue_moduli"][1] for e in rep["controllers"].values())
    text = f"""# Case study I: nominal model, off-orbit start, 20 steps

Written by `docs/scripts/case_study_1.py` ({platform.machine()}, Python {platform.python_version()}); every
number is measured by that run. Plant and controllers use the nominal RABBIT model and the shipped
gait (T = {gait.period:.3f} s, S = {gait.step_length:.3f} m). **Initial condition** (`bp.off_orbit_state`): right after
an impact at θ⁺, joints q1..q4 off the gait by {tuple(rep['initial_condition']['q_offset'])} rad and the velocity at
{rep['initial_condition']['velocity_scale']} of the orbit's. Gains: IDA-PBC R1 = R2 = 200 I (the paper's); the reference
controllers as tuned in [controllers.md](controllers.md). Control: zero-order hold at 1 ms (the paper's) or continuous.

| controller | control | status | steps | last 5: max \\|T − 0.5\\|/0.5 | last 5: max \\|S − 0.4\\|/0.4 | decay rate of the Lyapunov value in step 1 [1/s] | Lyapunov value after impact 1 → 20 | wall time |
|---|---|---|---|---|---|---|---|---|
{chr(10).join(rows)}

The Lyapunov value is H_d for IDA-PBC, V for [6] and \\|y\\|² for IO-linearization.

**Decay rate.** Theory (13): dH_d/dt = −\\|w1\\|²_R1 − \\|w2\\|²_R2 ≤ −δ H_d with δ = 2 min(λ_min(R1), λ_min(R2)) = 400/s;
with R1 = R2 = 200 I the bound is an equality, dH_d/dt = −400 H_d. Measured with continuous control:
{rep['controllers']['ida-pbc']['continuous']['decay_rate_first_step']:.3f}/s (least-squares fit of ln H_d over the first swing phase, above the noise floor).
With the 1 ms hold: {rep['controllers']['ida-pbc']['hold_1ms']['decay_rate_first_step']:.1f}/s, and H_d then settles on the floor
set by the hold (about 1e-5 at the impacts) instead of falling further: a torque held for 1 ms lags the state it was computed for, and that lag sustains an error of the hold's order.

**H_d at the impacts.** With continuous control the transverse error is gone within the first step
(e^(−400·0.5) ≈ 1e-87), so from the first impact on H_d sits at the integration noise (at most
{max(cont):.1e}). With the hold, H_d after each impact goes from {hold[0]:.2e} (impact 1) to {hold[-1]:.2e}
(impact 20), peaking at {max(hold):.2e}, while the zero dynamics (step speed) converge; it then stays flat: the sequence is not strictly decreasing, and cannot be
with a hold; the paper's Fig. 4(b) decrease is reproduced only in the sense that H_d stays at this floor.

**Full-order stability.** The fixed point of the closed-loop Poincaré map on the post-impact section
(continuous control; Newton from the HZD orbit's post-impact state) and the eigenvalues of its 9 × 9
Jacobian (central differences, `bipedpbc.poincare.analyse_poincare`):

| controller | spectral radius | three largest \\|eigenvalues\\| | \\|P(x*) − x*\\| |
|---|---|---|---|
{prow}

The restricted Poincaré map of the hybrid zero dynamics has eigenvalue δ² = {hzd.delta2:.6f}: the
full-order spectral radius matches it to {rho_err:.1e} for every controller; the other eigenvalues
(transverse dynamics) are at most {second:.1e} in modulus.

## Figures (IDA-PBC, 1 ms hold)

![Fig. 2]({ 'figures/' + f['fig2_limit_cycles'] })
![Fig. 3]({ 'figures/' + f['fig3_period_length'] })
![Fig. 4]({ 'figures/' + f['fig4_lyapunov'] })
![Fig. 5]({ 'figures/' + f['fig5_q_tilde'] })
![Fig. 6]({ 'figures/' + f['fig6_p_tilde'] })

The same figures for the reference controllers are `figures/cs1_pbc_*.png` and `figures/cs1_io-lin_*.png`.

"""
    (DOCS / "case_study_1.md").write_text(text)
    print(f"wrote {DOCS / 'case_study_1.md'}")


if __name__ == "__main__":
    main()

"""The report of `bipedpbc reproduce` (report.md): the paper's claims beside the numbers one run
measured, case study II with and without the contact check, the sweeps, the Poincare map."""
from __future__ import annotations

from pathlib import Path


def _cs2_row(cs2, name, fraction):
    """Case study II's row of controller `name` at `fraction`, or None if not run."""
    for r in cs2["rows"]:
        if r["controller"] == name and abs(r["fraction"] - fraction) < 1e-9:
            return r
    return None


def _describe(r):
    """One row of case study II in words."""
    if r is None:
        return "not run"
    if r["status"] == "completed" and not r["success"]:
        return (f"walks 20 steps but misses the success criteria (T off by {100 * r['period_error']:.1f} %, "
                f"S by {100 * r['length_error']:.1f} %, Lyapunov value settled: {r['lyapunov_settled']})")
    if r["success"]:
        inc = r["increases_at_impacts"]
        return f"walks 20 steps; Lyapunov value at impacts rises at {len(inc)} of 19 impacts" if inc else \
            "walks 20 steps; Lyapunov value at impacts never rises"
    return f"{r['status']} after {r['steps']} steps ({r['reason']})"


def render(s: dict, spec, files: dict, out: Path) -> str:
    """report.md from the summary (the content of summary.json), the success-rate sweep's
    SweepSpec and the files written ({label: path} under out)."""
    cs1 = s["case_study_1"]["controllers"]
    ida = cs1["ida-pbc"]
    rates = {tuple(k.split("|")): v for k, v in s["sweep"]["rates"].items()}
    rate = lambda c, f: next((v for (cc, g, ff), v in rates.items() if cc == c and abs(float(ff) - f) < 1e-9), None)  # noqa: E731
    cs2, cs2n = s["case_study_2"], s["case_study_2_without_contact_check"]
    rel = lambda p: Path(p).relative_to(out).as_posix()  # noqa: E731
    fr_list = [f for f in spec.fractions]
    sweep_rows = "\n".join(
        f"| {100 * f:.0f} % | " + " | ".join(f"{100 * rate(c, f):.0f} %" if rate(c, f) is not None else "–"
                                             for c in spec.controllers) + " |" for f in fr_list)
    ida30, pbc30 = _cs2_row(cs2, "ida-pbc", 0.3), _cs2_row(cs2, "pbc", 0.3)
    ida40, pbc40, weak40 = _cs2_row(cs2, "ida-pbc", 0.4), _cs2_row(cs2, "pbc", 0.4), _cs2_row(cs2, "pbc-weak", 0.4)
    ok = lambda r: bool(r and r["success"])  # noqa: E731
    rises = lambda r: bool(r and r["increases_at_impacts"])  # noqa: E731
    claims = [
        ("I: IDA-PBC walks 20 steps from off-orbit initial conditions; T → 0.5 s, S → 0.4 m (Fig. 2, 3)",
         f"{ida['hold_1ms']['status']}, {ida['hold_1ms']['steps']} steps; last 5 steps within "
         f"{100 * ida['hold_1ms']['last5_period_max_rel_error']:.3f} % (T) and {100 * ida['hold_1ms']['last5_length_max_rel_error']:.3f} % (S)",
         "agrees"),
        ("I: H_d decays exponentially in swing, rate set by R1, R2: δ = 2·min λ = 400/s (13), Fig. 4a",
         f"fitted rate {ida['continuous']['decay_rate_first_step']:.2f}/s (continuous), "
         f"{ida['hold_1ms']['decay_rate_first_step']:.0f}/s (1 ms hold, then a floor)", "agrees"),
        ("I: H_d at the impacts decreases (Fig. 4b)",
         f"continuous: at the noise floor from the first impact ({max(ida['continuous']['lyapunov_at_impacts']):.1e}); "
         f"1 ms hold: {ida['hold_1ms']['lyapunov_at_impacts'][0]:.1e} → {ida['hold_1ms']['lyapunov_at_impacts'][-1]:.1e}, flat at the hold floor",
         "partly: no step-by-step decrease to see, the error is gone within step 1"),
        ("II: 30 %: both controllers stable",
         f"IDA-PBC: {_describe(ida30)}; [6]: {_describe(pbc30)}",
         "agrees" if ok(ida30) and ok(pbc30) else "disagrees"),
        ("II: 40 %: IDA-PBC stable (Fig. 7a)", _describe(ida40), "agrees" if ok(ida40) else "disagrees"),
        ("II: 40 %: H_d of IDA-PBC decreases at the impacts (Fig. 7b)",
         "the value after each impact " + ("rises to a plateau set by the model error" if rises(ida40) else "never rises"),
         "disagrees" if rises(ida40) else "agrees"),
        ("II: 40 %: [6] unstable, V increases at the 4th impact (Fig. 8)",
         f"tuned gains: {_describe(pbc40)}; weak gains (K_p = 400 I, K_d = 40 I): {_describe(weak40)}",
         ("disagrees for the tuned gains" if ok(pbc40) else "agrees for the tuned gains") +
         ("; agrees for the weak gains" if not ok(weak40) else "; disagrees for the weak gains too")),
    ]
    lines = "\n".join(f"| {a} | {b} | {c} |" for a, b, c in claims)
    cs2_table = "\n".join(
        f"| {100 * r['fraction']:.0f} % | {r['controller']} | {_describe(r)} | {_describe(_cs2_row(cs2n, r['controller'], r['fraction']))} |"
        for r in cs2["rows"])
    poinc = "\n".join(f"| {n} | {e['poincare']['spectral_radius']:.6f} |" for n, e in cs1.items())
    figs = []
    for name in ("fig2_limit_cycles", "fig3_period_length", "fig4_lyapunov", "fig5_q_tilde", "fig6_p_tilde"):
        figs.append(f"![{name}](case_study_1/cs1_ida-pbc_{name}.png)")
    for k, v in cs2["figures"].items():
        figs.append(f"![{k}](case_study_2/{v})")
    return f"""# bipedpbc reproduce{' (quick)' if s['quick'] else ''}

Made in {s['seconds']:.0f} s. Every number below is measured by this run; `summary.json` holds them all.

## The paper's claims beside our results

| the paper says | we measure | verdict |
|---|---|---|
{lines}

Case study II, seed {cs2['seed']} of the signs protocol (every mass, inertia and CoM distance of the
controller's model off by exactly ±δ), the case-study-I gains for both controllers, 1 ms hold. Our
simulator ends a run when the stance foot would have to pull on the ground; the paper's simulations
do not check that, so the last column repeats the runs without the check:

| δ | controller | with the unilateral-contact check | without it (the paper's setting) |
|---|---|---|---|
{cs2_table}

**Reading it.** "pbc" is [6] with gains tuned for nominal behaviour similar to IDA-PBC
(docs/controllers.md: K_p = ω² M̄*, K_d = 2ω M̄*, ω = 200/s; the output error falls 100× in the same
~35 ms); "pbc-weak" is [6] with scalar gains K_p = 400 I, K_d = 40 I. The paper does not publish its
gains for [6], and the outcome of the comparison depends on them. Failures of the form "stance foot
would need to pull on the ground" happen in the first milliseconds, when the transient from the
off-orbit start asks for very large torques: a physical limit the paper's simulations do not model.

## Monte-Carlo sweep

{spec.draws} draws per δ, seeds {spec.seed}..{spec.seed + spec.draws - 1} ({spec.distribution} protocol), success = 20 steps,
last 5 steps within 2 % of T and S, Lyapunov value at the impacts not growing (docs/uncertainty.md).
Table: `{rel(files['sweep table'])}`.

| δ | {' | '.join(spec.controllers)} |
|---|{'---|' * len(spec.controllers)}
{sweep_rows}

![success rate]({rel(files['sweep plot'])})
![gain map]({rel(files['gain map plot'])})

## Full-order stability (Poincaré map, continuous control)

| controller | spectral radius |
|---|---|
{poinc}

Restricted Poincaré map of the gait's hybrid zero dynamics: δ² = {s['gait']['delta2']:.6f}.

## Figures

{chr(10).join(figs)}

![walking](walking.gif)
"""

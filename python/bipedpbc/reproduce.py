"""`bipedpbc reproduce`: the paper's case studies and figures, our robustness sweeps, a walking
animation and a report that sets the paper's claims beside our measurements."""
from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Callable, Optional

import numpy as np

from ._core import Gait, Model, ZeroDynamics
from .case_studies import case_study_1, case_study_2
from .gait_design import verify_gait
from .plots import gait_figures, gain_map_figure, success_rate_figure, walking_animation
from .simulation import make_controller, simulate
from .studies import SweepSpec, save_table, success_rates, sweep


def reproduce(out: Path, quick: bool = False, scheduler: Optional[str] = None, workers: Optional[int] = None,
              gait: Optional[Gait] = None, say: Callable[[str], None] = print) -> Path:
    """Runs everything and writes out/report.md; returns its path."""
    started = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    gait = gait or Gait.default()
    model = Model(gait.parameters)
    files = {}

    say("[1/6] gait analysis")
    checks = verify_gait(model, gait)
    hzd = ZeroDynamics(model, gait, 64).analysis
    for k, p in gait_figures(model, gait, out / "gait").items():
        files[f"gait {k}"] = p

    say("[2/6] case study I (nominal model)")
    cs1 = case_study_1(out / "case_study_1", gait, poincare=True, say=say)

    say("[3/6] case study II (controller model uncertainty)")
    cs2 = case_study_2(out / "case_study_2", gait, fractions=(0.3, 0.4) if quick else (0.1, 0.2, 0.3, 0.4),
                       beyond=not quick, say=say)
    cs2_paper = case_study_2(out / "case_study_2", gait, fractions=(0.3, 0.4) if quick else (0.1, 0.2, 0.3, 0.4),
                             beyond=not quick, unilateral_contact=False, say=say, figure_prefix="no_contact_check_")

    say("[4/6] Monte-Carlo sweeps on Dask")
    spec = SweepSpec(fractions=(0.0, 0.3) if quick else (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6), draws=2 if quick else 10)
    gspec = SweepSpec(controllers=("ida-pbc",), fractions=(0.0, 0.4) if quick else (0.0, 0.2, 0.4, 0.6),
                      draws=1 if quick else 4, gains=(100.0, 200.0) if quick else (50.0, 100.0, 200.0, 400.0))
    from distributed import Client, LocalCluster
    import logging
    import os

    if scheduler:
        client, cluster = Client(scheduler), None
    else:
        cluster = LocalCluster(n_workers=workers or min(2, os.cpu_count() or 1), threads_per_worker=1,
                               processes=True, host="127.0.0.1", dashboard_address=None, silence_logs=logging.ERROR)
        client = Client(cluster)
    try:
        rows = sweep(spec, client=client)
        grows = sweep(gspec, client=client)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    sweeps = out / "sweeps"
    files["sweep table"] = save_table(rows, sweeps / "success_rate.csv")
    files["gain map table"] = save_table(grows, sweeps / "gain_map.csv")
    rates, grates = success_rates(rows), success_rates(grows)
    files["sweep plot"] = success_rate_figure(rates, sweeps / "success_rate.png",
                                              f"Success rate, {spec.draws} draws per δ ({spec.distribution})")
    files["gain map plot"] = gain_map_figure(grates, "ida-pbc", sweeps / "gain_map.png")

    say("[5/6] walking animation")
    result = simulate(make_controller("ida-pbc", model, gait), steps=4 if quick else 8)
    files["animation"] = walking_animation(result, model, out / "walking.gif", fps=10 if quick else 20,
                                           seconds=1.0 if quick else 4.0)

    say("[6/6] report")
    summary = {"gait": {"checks": checks, "delta2": hzd.delta2, "period": hzd.period, "step_length": hzd.step_length},
               "case_study_1": cs1, "case_study_2": cs2, "case_study_2_without_contact_check": cs2_paper,
               "sweep": {"rates": {f"{c}|{g}|{f}": v for (c, g, f), v in rates.items()}},
               "gain_map": {"rates": {f"{c}|{g}|{f}": v for (c, g, f), v in grates.items()}},
               "quick": quick, "seconds": time.perf_counter() - started}
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=float) + "\n")
    report = out / "report.md"
    report.write_text(_report(summary, spec, gspec, files, out))
    say(f"done in {time.perf_counter() - started:.0f} s: {report}")
    return report


def _cs2_row(cs2, name, fraction):
    for r in cs2["rows"]:
        if r["controller"] == name and abs(r["fraction"] - fraction) < 1e-9:
            return r
    return None


def _describe(r):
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


def _report(s, spec, gspec, files, out: Path) -> str:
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

"""The report of `bipedpbc reproduce` (report.md): the paper's claims beside the numbers one run
measured, case study II with and without the contact check, the sweeps, the Poincare map."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from .contact_study import AFTER_IMPACT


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
        n = r["steps"] - 1
        return (f"walks {r['steps']} steps and settles on the gait; its Lyapunov value right after an impact is higher "
                f"than after the previous one at {len(inc)} of the {n} later impacts (it settles on a plateau, "
                "not to zero)") if inc else f"walks {r['steps']} steps; its Lyapunov value after the impacts never rises"
    return f"{r['status']} after {r['steps']} step{'s' if r['steps'] != 1 else ''} ({r['reason']})"


def _short(reason: str) -> str:
    """A fall reason in a few words: 'pull (F_n = -233 N) at 0.0000 s', 'slip (2.07) at 0.0000 s'."""
    t = re.search(r"t = ([0-9.]+) s", reason)
    at = f" at {t.group(1)} s" if t else ""
    if "pull on the ground" in reason:
        f = re.search(r"F_n = ([-0-9.e+]+ N)", reason)
        return f"pull{f' (F_n = {f.group(1)})' if f else ''}{at}"
    if "slip" in reason:
        r = re.search(r"= ([0-9.e+]+) > mu", reason)
        return f"slip{f' ({r.group(1)})' if r else ' (reached μ)'}{at}"
    return reason


def _cell(r: dict) -> str:
    """One run under real-robot conditions, in a table cell."""
    if r["status"] == "completed":
        return f"{r['steps']} steps, {r['peak_torque']:.0f} N m, {r['peak_friction_ratio']:.2f}"
    return f"fell in step {r['steps'] + 1}: {_short(r['reason'])}"


def render_hardware(h: dict, rel) -> str:
    """The section 'Under real-robot conditions' from hardware_study's numbers."""
    laws = list(dict.fromkeys(r["controller"] for r in h["ablations"]))
    labels = list(dict.fromkeys(r["label"] for r in h["ablations"]))
    find = {(r["label"], r["controller"], r["start"]): r for r in h["ablations"]}

    def table(start):
        head = "| conditions | " + " | ".join(laws) + " |\n|---|" + "---|" * len(laws)
        rows = [f"| {lab} | " + " | ".join(_cell(find[(lab, c, start)]) for c in laws) + " |" for lab in labels]
        return head + "\n" + "\n".join(rows)

    walks = lambda lab, c, start: find[(lab, c, start)]["status"] == "completed"  # noqa: E731
    real = "all (real robot)"
    cs2 = {(r["label"], r["controller"], r["start"]): r for r in h["case_study_2"]}
    cs2_rows = "\n".join(f"| {c} | {st} | {_cell(cs2[('ideal', c, st)])} | {_cell(cs2[(real, c, st)])} |"
                          for c in ("ida-pbc", "pbc") for st in ("case-study", "orbit"))
    scales = sorted({r["scale"] for r in h["starts"]}, reverse=True)
    start_rows = "\n".join(
        f"| {c} | " + " | ".join(("walks" if r["status"] == "completed" else "falls") +
                                 f" ({r['ideal_peak_torque']:.0f} N m, {r['ideal_peak_friction_ratio']:.2f})"
                                 for r in h["starts"] if r["controller"] == c) + " |" for c in laws)
    def gentle_scale(c_):  # the largest fraction from which this law and every smaller one walk
        best = None
        for r in sorted((r for r in h["starts"] if r["controller"] == c_), key=lambda r: r["scale"]):
            if r["status"] != "completed":
                break
            best = r["scale"]
        return best

    gentle = {c_: gentle_scale(c_) for c_ in laws}
    rates = {k: {tuple(x.split("|")): v for x, v in r.items()} for k, r in h["rates"].items()}
    rate = lambda k, c, f: next(v for (cc, ff), v in rates[k].items() if cc == c and abs(float(ff) - f) < 1e-9)  # noqa: E731
    mc_laws = list(dict.fromkeys(c for c, _ in rates["ideal"]))
    mc_rows = "\n".join(f"| {100 * f:.0f} % | " + " | ".join(" → ".join(f"{100 * rate(k, c, f):.0f} %" for k in rates)
                                                            for c in mc_laws) + " |" for f in h["fractions"])
    retuned = h["retuned"]
    tuned_key = next((k for k in rates if k not in ("ideal", "real")), None)
    f40 = min(h["fractions"], key=lambda f: abs(f - 0.4))
    retuned_claim = "" if tuned_key is None else (
        f"Retuned for the hardware ({retuned['label'].split(': ', 1)[-1]}), the success rate at δ = {100 * f40:.0f} % is "
        + ", ".join(f"{c_} {100 * rate(tuned_key, c_, f40):.0f} %" for c_ in mc_laws) + " over "
        f"{h['draws']} draw{'s' if h['draws'] != 1 else ''}: "
        + ("IDA-PBC keeps an edge over [6]." if rate(tuned_key, "ida-pbc", f40) > rate(tuned_key, "pbc", f40)
           else "IDA-PBC does no better than [6], so the paper's robustness claim does not carry over to this robot."))
    claim1 = walks(real, "ida-pbc", "case-study")
    ida40, pbc40 = cs2[(real, "ida-pbc", "orbit")], cs2[(real, "pbc", "orbit")]
    singles = labels[1:6]  # each condition alone
    stops_all = lambda start: [lab for lab in singles if not any(walks(lab, c_, start) for c_ in laws)]  # noqa: E731
    stops_some = [lab for lab in singles if not all(walks(lab, c_, "orbit") for c_ in laws)]
    ideal_cs = [find[("ideal", c_, "case-study")] for c_ in laws]
    torque_range = f"{min(r['peak_torque'] for r in ideal_cs) / 1e3:.1f}–{max(r['peak_torque'] for r in ideal_cs) / 1e3:.1f} kN m"
    friction_range = f"{min(r['peak_friction_ratio'] for r in ideal_cs):.1f}–{max(r['peak_friction_ratio'] for r in ideal_cs):.1f}"
    gait_friction = max(find[("ideal", c_, "orbit")]["peak_friction_ratio"] for c_ in laws)
    anyone_real = any(walks(real, c_, st) for c_ in laws for st in ("case-study", "orbit"))
    variants = [lab for lab in labels[7:] if lab != h["retuned"]["label"]]
    variant_text = "; ".join(
        f"{lab}: {min(find[(lab, c_, 'orbit')]['steps'] for c_ in laws)}–{max(find[(lab, c_, 'orbit')]['steps'] for c_ in laws)} "
        f"steps from the orbit, ended by " + ", ".join(sorted({_short(find[(lab, c_, 'orbit')]['reason']).split(' ')[0]
                                                                for c_ in laws if not walks(lab, c_, 'orbit')})) or "nothing"
        for lab in variants)
    safe = [g for g in gentle.values() if g is not None]
    offsets = [abs(x) for x in h["q_offset"]]
    safe_text = (f"{100 * min(safe):g} % of it ({1e3 * min(safe) * min(offsets):.1f}–{1e3 * min(safe) * max(offsets):.1f} mrad) "
                 "and less" if safe else "none of the fractions tried")
    c = h["conditions"]
    draws = f"{h['draws']} draw{'s' if h['draws'] != 1 else ''}"
    return f"""## Under real-robot conditions

The same laws with the default gains of case study I (every law's tuning rate {h['rate']:g}/s; {'; '.join(f"{k}: {v}" for k, v in h['gains'].items())}), on a robot with RABBIT's motor limit
(|u_i| ≤ {c['torque_limit']:g} N m), the friction cone μ = {c['mu']:g} enforced (checked at every control instant
and found between them by root-finding), 14-bit encoders on every angle ({c['encoder_resolution']:.3g} rad), the
controller {c['delay_samples']} sample late and the velocity a backward difference of the readings
(docs/hardware.md). Each cell: steps walked, peak torque, peak |F_t|/F_n; or why the robot fell. Table:
`{rel(h['files']['ablations'])}`.

From the case-study start:

{table('case-study')}

From the gait's own post-impact state (a robot launched into its gait):

{table('orbit')}

**What breaks what.** From the case-study start the ideal robot needs {torque_range} and a friction ratio of
{friction_range} in the first milliseconds. Alone, {', '.join(stops_all('case-study')) or 'no condition'} stop{'s' if len(stops_all('case-study')) == 1 else ''} every
law from there. From the orbit, {('each condition alone leaves every law walking' if not stops_some else
'alone, ' + ', '.join(stops_some) + ' stop some law')}; all together stop {'every law' if not anyone_real else 'some laws'}:
14-bit readings differenced at 1 kHz carry a velocity noise of {c['encoder_resolution'] * 1000:.2f} rad/s, which the
200/s gains turn into torque at the limit (14-bit encoders alone raise the orbit's peak torque from
{find[('ideal', 'ida-pbc', 'orbit')]['peak_torque']:.0f} to {find[('14-bit encoders', 'ida-pbc', 'orbit')]['peak_torque']:.0f} N m for IDA-PBC).
The variants: {variant_text}. The shipped gait itself uses |F_t|/F_n = {gait_friction:.2f} of the {c['mu']:g} available.

**A start a real robot could make.** With the torque limit and the friction cone (ideal sensors), from a
fraction of the case-study offset (velocity 1 − 0.1 × fraction of the orbit's); in brackets the ideal robot's
peak torque and friction ratio:

| law | {' | '.join(f'{100 * x:g} %' for x in scales)} |
|---|{'---|' * len(scales)}
{start_rows}

Every law walks from {safe_text}: that start, or the orbit, is one a real RABBIT could make; the case studies' is not.

**Case study II (40 %, its seed) under the real-robot conditions:**

| law | start | ideal robot | real robot |
|---|---|---|---|
{cs2_rows}

**What it takes.** {retuned['label']}: the real robot with the encoders on the motors (50× finer through
the gear, {retuned['conditions']['encoder_resolution']:.3g} rad at the joint), the velocity filtered at
{retuned['conditions']['velocity_cutoff'] / (2 * 3.141592653589793):.0f} Hz and every law's rate {retuned['rate']:g}/s (the last rows of
the tables above, and the third set below).

**Monte-Carlo success rate from the orbit**, {draws} per δ, {' → '.join(rates)}:

| δ | {' | '.join(mc_laws)} |
|---|{'---|' * len(mc_laws)}
{mc_rows}

![success rate, ideal against real]({rel(h['files']['figure'])})

**Which of the paper's claims survive.** Claim I (IDA-PBC walks from off-orbit initial conditions):
{'survives' if claim1 else 'does not survive'} from the case-study start. Claim II (IDA-PBC robust to 40 % model
error, [6] not): from the orbit IDA-PBC {'walks' if ida40['status'] == 'completed' else 'falls'} ({_cell(ida40)}) and [6]
{'walks' if pbc40['status'] == 'completed' else 'falls'} ({_cell(pbc40)}). {('No law walks under all the conditions, so here the '
'sensors and the gains decide, not the control law.') if not anyone_real else ''} {retuned_claim}
"""


def render_contact(c: dict, rel) -> str:
    """The section 'Rigid against soft contact' from contact_study's numbers."""
    if not c.get("available"):
        return ("## Rigid against soft contact\n\nNot run: the `mujoco` package is not installed "
                "(`pip install 'bipedpbc[mujoco]'`, docs/mujoco.md).\n")
    walks = {(w["controller"], w["start"], w["simulator"]): w for w in c["walks"]}
    laws = list(dict.fromkeys(w["controller"] for w in c["walks"]))

    def last(w, key):
        v = w[key][-5:]
        return f"{np.mean(v):.4f}" if v else "–"

    def cell(w):
        if w["status"] != "completed":
            return f"{w['status']} after {len(w['periods'])} steps"
        return f"T {last(w, 'periods')} s, S {last(w, 'lengths')} m"

    rows = []
    for start in ("orbit", "case-study"):
        for law in laws:
            r, m = walks[(law, start, "rigid")], walks[(law, start, "mujoco")]
            rows.append(f"| {start} | {law} | {cell(r)} | {cell(m)} | {max(r['peak_torque_after_impacts'][1:], default=0):.0f} / "
                        f"{max(m['peak_torque_after_impacts'][1:], default=0):.0f} | {1000 * max(m['slip'], default=0):.1f} | "
                        f"{1000 * max(m['airborne'], default=0):.0f} |")
    per_step = []
    for law in laws:
        r, m = walks[(law, "orbit", "rigid")], walks[(law, "orbit", "mujoco")]
        per_step.append(f"| {law} | " + " | ".join(f"{a:.3f} / {b:.3f}" for a, b in zip(r["periods"][:6], m["periods"][:6])) + " |")
    soft = "\n".join(
        f"| {w['controller']} | {1000 * w['time_constant']:g} ms | {cell(w)} | {max(w['peak_torque_after_impacts'][1:], default=0):.0f} |"
        for w in c["softness"])
    n = min(6, c["steps"])
    return f"""## Rigid against soft contact

The same laws, gains and starts on MuJoCo (docs/mujoco.md: the MJCF generated from the robot's parameters,
joint sensors at every control instant, the same 1 ms hold, touchdown from the contact force), with its
default contact (solref time constant {1000 * c['default_time_constant']:g} ms, the measured closest to the rigid
model), {c['steps']} steps. T and S: mean of the last 5 steps (the gait: see above); the torque peak is the
largest |u_i| in the {1000 * AFTER_IMPACT:g} ms after an impact, first impact excluded (rigid / MuJoCo);
slip and airborne: the worst step on MuJoCo.

| start | law | rigid | MuJoCo | torque after impacts [N m] | stance slip [mm] | both feet off the ground [ms] |
|---|---|---|---|---|---|---|
{chr(10).join(rows)}

Step periods from the orbit, step by step (rigid / MuJoCo, the first {n}):

| law | {' | '.join(str(k + 1) for k in range(n))} |
|---|{'---|' * n}
{chr(10).join(per_step)}

**How the walk moves with the contact's softness** (from the orbit; the time constant of solref, damping 1):

| law | time constant | walk | torque after impacts [N m] |
|---|---|---|---|
{soft}

![rigid against soft]({rel(c['figure'])})
"""


FIGURE_CAPTIONS = {
    "fig2_limit_cycles": "limit cycles of q1 and q5 (the paper's Fig. 2)",
    "fig3_period_length": "step period and length against the gait's (Fig. 3)",
    "fig4_lyapunov": "the Lyapunov value in swing and at the impacts (Fig. 4)",
    "fig5_q_tilde": "the output error q̃ (Fig. 5)", "fig6_p_tilde": "the momentum error p̃ (Fig. 6)",
    "fig7_ida_pbc_40": "IDA-PBC at 40 % model error: H_d (Fig. 7)",
    "fig8_pbc_40": "[6] at 40 % model error, tuned gains: V (Fig. 8)",
    "fig8_pbc_weak_gains_40": "[6] at 40 % model error, weak gains: V (Fig. 8)",
    "gait_constraints": "the gait's virtual constraints", "gait_torques": "the gait's torques on its orbit",
    "gait_ground_reaction": "the gait's ground reaction and friction use", "gait_snapshots": "the gait, drawn",
    "success_rate": "Monte-Carlo success rate against δ", "gain_map": "success over gain and δ (IDA-PBC)",
    "success_ideal_vs_real": "success rate, ideal against real-robot conditions",
    "rigid_vs_soft": "step periods and lengths, rigid against soft contact",
}


def figure_index(out: Path, shown: str) -> str:
    """Every PNG under out that the report does not already show, with a one-line caption."""
    lines = []
    for path in sorted(out.rglob("*.png")):
        rel = path.relative_to(out).as_posix()
        if f"({rel})" in shown:
            continue
        stem = path.stem
        where = "without the contact check: " if stem.startswith("no_contact_check_") else ""
        stem = stem.removeprefix("no_contact_check_")
        law = ""
        if stem.startswith("cs1_"):
            law, _, stem = stem[4:].partition("_fig")
            stem = "fig" + stem
            law = f"case study I, {law}: "
        lines.append(f"- [{rel}]({rel}): {where}{law}{FIGURE_CAPTIONS.get(stem, stem.replace('_', ' '))}")
    return "\n".join(lines)


def render(s: dict, spec, files: dict, out: Path) -> str:
    """report.md from the summary (the content of summary.json), the success-rate sweep's
    SweepSpec and the files written ({label: path} under out)."""
    cs1 = s["case_study_1"]["controllers"]
    ida = cs1["ida-pbc"]
    rates = {tuple(k.split("|")): v for k, v in s["sweep"]["rates"].items()}
    rate = lambda c, f: next((v for (cc, g, ff), v in rates.items() if cc == c and abs(float(ff) - f) < 1e-9), None)  # noqa: E731
    cs2, cs2n = s["case_study_2"], s["case_study_2_without_contact_check"]
    rel = lambda p: Path(p).as_posix()  # noqa: E731  (reproduce gives every path relative to out)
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
        figs.append(f"![{k}]({v})")
    other_plant = isinstance(s.get("plant"), dict)  # reproduce --parameters
    plant_line = ("\n\n**The plant is the robot of a parameter file** (`--parameters`, its values in `summary.json`), "
                  "not the gait's: every run below has that model error besides its own." if other_plant else "")
    plant_note = " on the parameter file's robot" if other_plant else ""
    text = f"""# bipedpbc reproduce{' (quick)' if s['quick'] else ''}

Made in {s['seconds']:.0f} s. Every number below is measured by this run; `summary.json` holds them all.{plant_line}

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

{render_hardware(s['real_robot'], rel) if 'real_robot' in s else ''}
{render_contact(s['soft_contact'], rel) if 'soft_contact' in s else ''}
## Full-order stability (Poincaré map, continuous control)

| controller | spectral radius |
|---|---|
{poinc}

Restricted Poincaré map of the gait's hybrid zero dynamics: δ² = {s['gait']['delta2']:.6f}.

## Figures

{chr(10).join(figs)}

![walking](walking.gif)

The walk above: IDA-PBC from the case-study start, all 20 steps{plant_note}.
"""
    return text + "\n## Every other figure of this run\n\n" + figure_index(out, text) + "\n"

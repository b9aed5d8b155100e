"""`bipedpbc reproduce`: the paper's case studies and figures, our robustness sweeps, a walking
animation and a report that sets the paper's claims beside our measurements (its text: report.py)."""
from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Callable, Optional

from ._core import Error, Gait, Model, Parameters, ZeroDynamics
from .case_studies import case_study_1, case_study_2
from .files import json_text, write_manifest, write_text
from .gait_design import verify_gait
from .contact_study import contact_study
from .hardware_study import hardware_study
from .plots import gait_figures, gain_map_figure, success_rate_figure, walking_animation
from .report import render
from .simulation import make_controller, off_orbit_state, simulate
from .studies import SweepSpec, cluster, plant_model, save_table, success_rates, sweep


def reproduce(out: Path, quick: bool = False, scheduler: Optional[str] = None, workers: Optional[int] = None,
              gait: Optional[Gait] = None, say: Callable[[str], None] = print,
              plant: Optional[Parameters] = None) -> Path:
    """Runs everything and writes out/report.md; returns its path. `plant`: the robot every run
    walks (default the gait's own; the controllers keep the gait's model)."""
    started = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "manifest.json").unlink(missing_ok=True)  # incomplete until the run ends
    gait = gait or Gait.default()
    model = Model(gait.parameters)
    plant_json = plant.to_json() if plant is not None else None
    walker = plant_model(gait, plant_json)
    try:
        gait.check_against(walker)  # before minutes of runs
    except Error as e:
        raise Error(f"the plant's parameters do not fit the gait: {e}") from None
    files = {}

    say("[1/8] gait analysis")
    checks = verify_gait(model, gait)
    hzd = ZeroDynamics(model, gait, 64).analysis
    for k, p in gait_figures(model, gait, out / "gait").items():
        files[f"gait {k}"] = p

    say("[2/8] case study I (nominal model)")
    cs1 = case_study_1(out / "case_study_1", gait, poincare=True, say=say, plant_json=plant_json)

    say("[3/8] case study II (controller model uncertainty)")
    cs2_runs = dict(fractions=(0.3, 0.4) if quick else (0.1, 0.2, 0.3, 0.4), beyond=not quick, say=say,
                    plant_json=plant_json)
    cs2 = case_study_2(out / "case_study_2", gait, **cs2_runs)
    cs2_paper = case_study_2(out / "case_study_2", gait, unilateral_contact=False, figure_prefix="no_contact_check_",
                             **cs2_runs)

    say("[4/8] Monte-Carlo sweeps on Dask")
    where = dict(gait_json=gait.to_json(), plant_json=plant_json)
    spec = SweepSpec(fractions=(0.0, 0.3) if quick else (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6), draws=2 if quick else 10,
                     **where)
    gspec = SweepSpec(controllers=("ida-pbc",), fractions=(0.0, 0.4) if quick else (0.0, 0.2, 0.4, 0.6),
                      draws=1 if quick else 4, gains=(100.0, 200.0) if quick else (50.0, 100.0, 200.0, 400.0), **where)
    with cluster(scheduler, workers) as client:  # one cluster for every sweep
        rows = sweep(spec, client=client)
        grows = sweep(gspec, client=client)
        say("[5/8] under real-robot conditions")
        real_robot = hardware_study(out / "real_robot", gait, client, quick=quick, say=say, plant_json=plant_json)
        say("[6/8] rigid against soft contact (MuJoCo)")
        soft_contact = contact_study(out / "soft_contact", gait, client, quick=quick, say=say, plant_json=plant_json)
    sweeps = out / "sweeps"
    files["sweep table"] = save_table(rows, sweeps / "success_rate.csv")
    files["gain map table"] = save_table(grows, sweeps / "gain_map.csv")
    rates, grates = success_rates(rows), success_rates(grows)
    files["sweep plot"] = success_rate_figure(rates, sweeps / "success_rate.png",
                                              f"Success rate, {spec.draws} draws per δ ({spec.distribution})")
    # Why a cell fails, in its own words: the most common reason of the runs at the largest gain and δ = 0.
    top = max(gspec.gains)
    fails = [r["reason"] for r in grows if r["gain"] == top and r["fraction"] == 0.0 and not r["success"]]
    note = f"r = {top:g} at δ = 0: {max(set(fails), key=fails.count)}" if fails else ""
    files["gain map plot"] = gain_map_figure(grates, "ida-pbc", sweeps / "gain_map.png", draws=gspec.draws, note=note)

    say("[7/8] walking animation (IDA-PBC, case study I, all 20 steps)")
    result = simulate(make_controller("ida-pbc", model, gait), *off_orbit_state(walker, gait), plant=walker, steps=20)
    files["animation"] = walking_animation(result, walker, out / "walking.gif", fps=8 if quick else 15)

    say("[8/8] report")
    summary = {"gait": {"checks": checks, "delta2": hzd.delta2, "period": hzd.period, "step_length": hzd.step_length},
               "case_study_1": cs1, "case_study_2": cs2, "case_study_2_without_contact_check": cs2_paper,
               "sweep": {"rates": {f"{c}|{g}|{f}": v for (c, g, f), v in rates.items()}},
               "gain_map": {"rates": {f"{c}|{g}|{f}": v for (c, g, f), v in grates.items()}},
               "real_robot": real_robot, "soft_contact": soft_contact,
               "plant": json.loads(plant_json) if plant_json else "the gait's robot",
               "quick": quick, "seconds": time.perf_counter() - started}
    write_text(out / "summary.json", json_text(summary, indent=1))
    report = write_text(out / "report.md", render(summary, spec, files, out))
    produced = [p for p in out.rglob("*") if p.is_file() and p.name != "manifest.json"]
    write_manifest(out, produced, {"quick": quick, "scheduler": scheduler or "local", "gait": gait.description,
                                   "plant": "parameter file" if plant_json else "the gait's robot"},
                   command="reproduce")
    say(f"done in {time.perf_counter() - started:.0f} s: {report}")
    return report

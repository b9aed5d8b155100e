"""`bipedpbc reproduce`: the paper's case studies and figures, our robustness sweeps, a walking
animation and a report that sets the paper's claims beside our measurements (its text: report.py)."""
from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Callable, Optional

from ._core import Error, Gait, Model, Parameters, RobotDescription, RobotGait, RobotModel, RobotZeroDynamics, ZeroDynamics
from .case_studies import case_study_1, case_study_2
from .files import json_text, run_folder, stop_if_interrupted, write_text
from .gait_design import spec_of, verify_gait
from .contact_study import contact_study
from .hardware_study import hardware_study
from .plots import gait_figures, gain_map_figure, robot_walk_figure, success_rate_figure, walking_animation
from .report import render
from .simulation import CONTROLLERS, make_controller, off_orbit_state, simulate
from .studies import SweepSpec, cluster, plant_model, save_table, success_rates, sweep


def reproduce(out: Path, quick: bool = False, scheduler: Optional[str] = None, workers: Optional[int] = None,
              gait: Optional[Gait] = None, say: Callable[[str], None] = print,
              plant: Optional[Parameters] = None) -> Path:
    """Runs everything and writes out/report.md; returns its path. `plant`: the robot every run
    walks (default the gait's own; the controllers keep the gait's model)."""
    started = time.perf_counter()
    say = _stages(say)
    out = Path(out)
    gait = gait or Gait.default()
    settings = {"quick": quick, "scheduler": scheduler or "local", "gait": gait.description,
                "plant": "parameter file" if plant is not None else "the gait's robot"}
    with run_folder(out, settings, command="reproduce"):  # manifest.json last, listing what the run wrote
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
        cs1_dir, cs2_dir = out / "case_study_1", out / "case_study_2"
        cs1 = case_study_1(cs1_dir, gait, poincare=True, say=say, plant_json=plant_json)

        say("[3/8] case study II (controller model uncertainty)")
        cs2_runs = dict(fractions=(0.3, 0.4) if quick else (0.1, 0.2, 0.3, 0.4), beyond=not quick, say=say,
                        plant_json=plant_json)
        cs2 = case_study_2(cs2_dir, gait, **cs2_runs)
        cs2_paper = case_study_2(cs2_dir, gait, unilateral_contact=False, figure_prefix="no_contact_check_",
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
        # Every path the summary and the report hold is relative to `out` (POSIX): a moved or copied
        # results folder still points at its own files, and two runs into two folders agree.
        real_robot["files"] = {k: _relative(p, out) for k, p in real_robot["files"].items()}
        if "figure" in soft_contact:
            soft_contact["figure"] = _relative(soft_contact["figure"], out)
        files = {k: _relative(p, out) for k, p in files.items()}
        for entry in cs1["controllers"].values():
            entry["figures"] = {k: _relative(cs1_dir / name, out) for k, name in entry["figures"].items()}
        for cs in (cs2, cs2_paper):
            cs["figures"] = {k: _relative(cs2_dir / name, out) for k, name in cs["figures"].items()}
        summary = {"gait": {"checks": checks, "delta2": hzd.delta2, "period": hzd.period, "step_length": hzd.step_length},
                   "case_study_1": cs1, "case_study_2": cs2, "case_study_2_without_contact_check": cs2_paper,
                   "sweep": {"rates": {f"{c}|{g}|{f}": v for (c, g, f), v in rates.items()}},
                   "gain_map": {"rates": {f"{c}|{g}|{f}": v for (c, g, f), v in grates.items()}},
                   "real_robot": real_robot, "soft_contact": soft_contact,
                   "plant": json.loads(plant_json) if plant_json else "the gait's robot",
                   "quick": quick, "seconds": time.perf_counter() - started}
        write_text(out / "summary.json", json_text(summary, indent=1))
        report = write_text(out / "report.md", render(summary, spec, files, out))
    say(f"done in {time.perf_counter() - started:.0f} s: {report}")
    return report


def _stages(say: Callable[[str], None]) -> Callable[[str], None]:
    """say(), stopping first if a Ctrl-C was seen and swallowed on the way (files.INTERRUPTED)."""
    def checked(message: str) -> None:
        stop_if_interrupted()
        say(message)
    return checked


def _relative(path, out: Path) -> str:
    return Path(os.path.relpath(path, out)).as_posix()


def reproduce_robot(out: Path, robot: RobotDescription, gait: Optional[RobotGait] = None,
                    say: Callable[[str], None] = print) -> Path:
    """reproduce on a robot other than RABBIT: its gait's checks and case study I (every controller
    walks 20 steps from the documented off-orbit start, with the 1 ms hold and continuous), with
    figures and a report. The studies that need RABBIT's Model (uncertainty, sweeps, real-robot
    conditions, MuJoCo) say so in the report. Returns the report's path."""
    from . import _shipped_gait_of

    started = time.perf_counter()
    say = _stages(say)
    out = Path(out)
    with run_folder(out, command="reproduce") as run:  # manifest.json last, listing what the run wrote
        if gait is None:
            gait = _shipped_gait_of(robot)
        model = RobotModel(gait.robot)
        plant = RobotModel(robot)
        try:
            gait.check_against(plant)
        except Error as e:
            raise Error(f"the robot does not fit the gait: {e}") from None

        say(f"[1/4] gait analysis ({robot.name})")
        checks = verify_gait(model, gait, spec_of(gait))
        hzd = RobotZeroDynamics(model, gait, 64).analysis
        say("[2/4] case study I: every controller, 20 steps from the off-orbit start")
        q0, dq0 = off_orbit_state(plant, gait)
        table, figures = {}, {}
        for label, period in (("hold_1ms", 1e-3), ("continuous", 0.0)):
            results = {}
            for name in CONTROLLERS:
                r = simulate(make_controller(name, model, gait), q0, dq0, plant=plant, steps=20, control_period=period)
                last = r.steps[-5:]
                table[f"{name}|{label}"] = {
                    "status": r.status, "reason": r.reason, "steps": len(r.steps),
                    "last5_period_max_rel_error": max(abs(s["period"] - gait.period) / gait.period for s in last) if last else None,
                    "last5_length_max_rel_error": max(abs(s["length"] - gait.step_length) / gait.step_length for s in last) if last else None,
                    "peak_torque": r.peak_torque, "peak_friction_ratio": r.peak_friction_ratio, "wall_time_s": r.wall_time}
                results[name] = r
                r.save(out / "case_study_1" / f"{name}_{label}")
                say(f"  {name:7s} {label:10s}: {r.status}, {len(r.steps)} steps")
            figures[label] = robot_walk_figure(results, gait, out / "case_study_1" / f"walks_{label}.png",
                                               f"{robot.name}, case study I ({label.replace('_', ' ')})")
        say("[3/4] walking animation (IDA-PBC, case study I, all 20 steps)")
        walk = simulate(make_controller("ida-pbc", model, gait), q0, dq0, plant=plant, steps=20)
        figures["animation"] = walking_animation(walk, plant, out / "walking.gif", fps=10)
        say("[4/4] report")
        summary = {"robot": robot.name, "gait": {"description": gait.description, "period": gait.period,
                                                 "step_length": gait.step_length, "delta2": hzd.delta2, "checks": checks},
                   "start": {"q0": q0.tolist(), "dq0": dq0.tolist()}, "case_study_1": table,
                   "seconds": time.perf_counter() - started}
        write_text(out / "summary.json", json_text(summary, indent=1))
        report = write_text(out / "report.md", _robot_report(summary, figures, out))
        run.settings.update(robot=robot.name, gait=gait.description)
    say(f"done in {time.perf_counter() - started:.0f} s: {report}")
    return report


def _robot_report(summary: dict, figures: dict, out: Path) -> str:
    g = summary["gait"]
    bad = [name for name, c in g["checks"].items() if not c["ok"]]
    lines = [f"# bipedpbc on {summary['robot']}", "",
             f"Gait: {g['description']} (T = {g['period']:g} s, S = {g['step_length']:g} m, "
             f"delta^2 = {g['delta2']:.3f}); design checks: " + ("all pass." if not bad else f"FAIL: {', '.join(bad)}."), "",
             "## Case study I: 20 steps from the off-orbit start", "",
             "The start is the case studies' (docs/case_study_1.md) on this robot: the orbit state at theta+ with "
             "the hips off by (0.02, -0.02) rad, every joint below them by 0.03 (stance) and 0.05 (swing) rad, "
             "and 0.9 times the orbit's velocity. Each law has the registry's default gains.", "",
             "| controller | control | outcome | steps | last 5 periods, max error | last 5 lengths, max error | peak torque [N m] |",
             "|---|---|---|---|---|---|---|"]
    for key, row in summary["case_study_1"].items():
        name, label = key.split("|")
        pe, le = row["last5_period_max_rel_error"], row["last5_length_max_rel_error"]
        lines.append(f"| {name} | {label.replace('_', ' ')} | {row['status']} | {row['steps']} | "
                     f"{'-' if pe is None else f'{100 * pe:.3f} %'} | {'-' if le is None else f'{100 * le:.3f} %'} | "
                     f"{row['peak_torque']:.0f} |")
    lines += ["", *[f"![{label}]({Path(p).relative_to(out)})" for label, p in figures.items()], "",
              "As for RABBIT, the first control instants ask for torques far above the motors' limits and a "
              "friction use above the cone: the rigid simulation has ideal actuators and does not enforce "
              "friction unless asked (`simulate --mu`).", "",
              "Not run on this robot: the uncertainty case study, the sweeps, real-robot conditions and MuJoCo, "
              "which run on RABBIT's five-link Model.", ""]
    return "\n".join(lines)


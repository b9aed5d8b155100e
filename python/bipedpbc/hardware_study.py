"""The paper's case studies under real-robot conditions (docs/hardware.md): the motors' torque
limit, the friction cone, 14-bit encoders, a one-sample delay and a differenced velocity; each
condition alone (ablations); the Monte-Carlo success rates, ideal against real; and how far from
the orbit a real robot could start. Every run is a studies.run_case, spread over Dask."""
from __future__ import annotations

from pathlib import Path
from typing import Callable, Dict, List, Optional

import numpy as np

from ._core import CASE_STUDY_Q_OFFSET, DEFAULT_RATE, Gait
from .case_studies import CASE2_SEED
from .simulation import REGISTRY
from .studies import SweepSpec, condition_label, plant_model, run_case, save_table, success_rates, sweep

RABBIT_TORQUE_LIMIT = 150.0  # N m, RABBIT's motors
RABBIT_FRICTION = 0.6
ENCODER_14_BITS = 2 * np.pi / 16384  # rad
REAL: Dict[str, object] = {"torque_limit": RABBIT_TORQUE_LIMIT, "mu": RABBIT_FRICTION,
                           "encoder_resolution": ENCODER_14_BITS, "delay_samples": 1, "velocity": "difference"}
# One condition at a time, all of them, and two variants a hardware designer would try next.
ABLATIONS: List[tuple] = [
    ("ideal", {}),
    ("torque limit 150 N m", {"torque_limit": RABBIT_TORQUE_LIMIT}),
    ("friction cone μ = 0.6", {"mu": RABBIT_FRICTION}),
    ("14-bit encoders", {"encoder_resolution": ENCODER_14_BITS}),
    ("1-sample delay", {"delay_samples": 1}),
    ("differenced velocity", {"velocity": "difference"}),
    ("all (real robot)", REAL),
    ("all, encoders on the motors (×50 gear)", {**REAL, "encoder_resolution": ENCODER_14_BITS / 50}),
    ("all, filtered velocity (100 Hz)", {**REAL, "velocity": "filtered"}),
]
# What it takes (measured, docs/hardware.md): encoders on the motor side, a 200 Hz velocity filter
# and half the gains' rate.
RETUNED: Dict[str, object] = {**REAL, "encoder_resolution": ENCODER_14_BITS / 50, "velocity": "filtered",
                              "velocity_cutoff": 2 * np.pi * 200}
RETUNED_RATE = 100.0
RETUNED_LABEL = "all, retuned: motor encoders, 200 Hz filter, rate 100/s"
START_SCALES = (1.0, 0.5, 0.25, 0.1, 0.05, 0.02, 0.0)  # of the case-study offset (0: the orbit)
CONTROLLERS = ("ida-pbc", "pbc", "io-lin")


def _map(client, cases: List[dict]) -> List[dict]:
    """run_case over `cases` on the Dask client, rows in order."""
    futures = [client.submit(run_case, **c, pure=False) for c in cases]
    return client.gather(futures)


def hardware_study(out: Path, gait: Gait, client, quick: bool = False,
                   say: Callable[[str], None] = print, plant_json: Optional[str] = None) -> dict:
    """Runs the study, writes its tables and figure under `out`, returns the numbers for the report.
    `plant_json`: the plant's parameter file text (default the gait's robot)."""
    from .plots import ideal_vs_real_figure

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    gait_json = gait.to_json()
    where = dict(gait_json=gait_json, plant_json=plant_json)
    base = dict(seed=0, steps=20, **where)

    say("  ablations: each condition alone, from the case-study start and from the orbit")
    sets = ABLATIONS + [(RETUNED_LABEL, RETUNED)]
    ablation_cases = [dict(controller=c, fraction=0.0, conditions=cond, start=start,
                           gain=RETUNED_RATE if name == RETUNED_LABEL else None, **base)
                      for name, cond in sets for c in CONTROLLERS + ("pd",) for start in ("case-study", "orbit")]
    ablation_rows = _map(client, ablation_cases)
    labels = {(condition_label(cond), RETUNED_RATE if name == RETUNED_LABEL else ""): name for name, cond in sets}

    say("  case study II under the real-robot conditions (40 %)")
    cs2_cases = [dict(controller=c, fraction=0.4, seed=CASE2_SEED, steps=20, conditions=cond, start=start, **where)
                 for c in ("ida-pbc", "pbc") for cond in ({}, REAL) for start in ("case-study", "orbit")]
    cs2_rows = _map(client, cs2_cases)

    say("  how far from the orbit each law can start within the torque limit and the friction cone")
    offset = np.array(CASE_STUDY_Q_OFFSET)
    start_rows = [dict(controller=c, scale=s) for c in CONTROLLERS + ("pd",) for s in START_SCALES]
    start_results = client.gather([client.submit(_scaled_start, r["controller"], r["scale"], offset, **where,
                                                 pure=False) for r in start_rows])
    for r, res in zip(start_rows, start_results):
        r.update(res)

    say("  Monte-Carlo success rates, ideal against real (from the orbit)")
    fractions = (0.0, 0.3, 0.5) if quick else (0.0, 0.1, 0.2, 0.3, 0.4, 0.5)
    draws = 1 if quick else 4
    common = dict(controllers=CONTROLLERS, fractions=fractions, draws=draws, start="orbit", **where)
    specs = {"ideal": SweepSpec(**common),
             "real": SweepSpec(**common, conditions=REAL),
             "real, retuned": SweepSpec(**common, conditions=RETUNED, gains=(RETUNED_RATE,))}
    mc = {k: sweep(spec, client=client, progress=False) for k, spec in specs.items()}
    rates = {k: success_rates(rows) for k, rows in mc.items()}

    files = {"ablations": save_table(ablation_rows + cs2_rows, out / "real_robot_runs.csv"),
             "sweep": save_table([r for rows in mc.values() for r in rows], out / "real_robot_sweep.csv"),
             "figure": ideal_vs_real_figure(rates, out / "success_ideal_vs_real.png",
                                            f"Success rate from the orbit, {draws} draws per δ")}
    return {"conditions": {k: (v if not isinstance(v, float) else float(v)) for k, v in REAL.items()},
            "rate": DEFAULT_RATE, "gains": {spec["name"]: spec["rate"] for spec in REGISTRY},
            "ablations": [dict(label=labels[(r["conditions"], r["gain"])], **_brief(r)) for r in ablation_rows],
            "retuned": {"label": RETUNED_LABEL, "rate": RETUNED_RATE,
                        "conditions": {k: (v if not isinstance(v, float) else float(v)) for k, v in RETUNED.items()}},
            "case_study_2": [dict(label="all (real robot)" if r["conditions"] else "ideal", **_brief(r))
                             for r in cs2_rows],
            "starts": start_rows, "q_offset": list(offset), "draws": draws, "fractions": list(fractions),
            "rates": {k: {f"{c}|{f}": v for (c, _, f), v in r.items()} for k, r in rates.items()},
            "files": files}


def _brief(r: dict) -> dict:
    keep = ("controller", "fraction", "start", "status", "steps", "success", "reason", "peak_torque",
            "peak_friction_ratio", "saturated_fraction")
    return {k: r[k] for k in keep}


def _scaled_start(controller: str, scale: float, offset: np.ndarray, gait_json: str,
                  plant_json: Optional[str] = None) -> dict:
    """20 steps from `scale` times the case-study offset (velocity 1 - 0.1 scale of the orbit's)
    with the torque limit and the friction cone, ideal sensors; and the ideal robot's peaks."""
    import bipedpbc as bp

    gait = bp.Gait.from_json(gait_json)
    model, plant = bp.Model(gait.parameters), plant_model(gait, plant_json)
    x0 = bp.off_orbit_state(plant, gait, q_offset=offset * scale, velocity_scale=1.0 - 0.1 * scale)
    limited = bp.simulate(bp.make_controller(controller, model, gait), *x0, plant=plant,
                          torque_limit=RABBIT_TORQUE_LIMIT, mu=RABBIT_FRICTION, record=False)
    ideal = bp.simulate(bp.make_controller(controller, model, gait), *x0, plant=plant, record=False)
    return {"status": limited.status, "steps": len(limited.steps), "reason": limited.reason,
            "ideal_peak_torque": ideal.peak_torque, "ideal_peak_friction_ratio": ideal.peak_friction_ratio}

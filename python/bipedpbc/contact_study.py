"""Rigid against soft contact (docs/mujoco.md): every law on the library's rigid-impact simulator
and on MuJoCo, from the orbit and from the case-study start, step by step; and how the walk moves
with the contact's softness (a sweep of solref's time constant). Runs on Dask like the sweeps."""
from __future__ import annotations

from pathlib import Path
from typing import Callable, Dict, List, Optional

import numpy as np

from ._core import Gait
from .studies import plant_model

STARTS = ("orbit", "case-study")
TIME_CONSTANTS = (0.001, 0.002, 0.005)  # s, solref[0] of the sweep
AFTER_IMPACT = 0.02  # s: the window after each impact in which the torque peak is taken


def mujoco_available() -> bool:
    try:
        import mujoco  # noqa: F401
    except ImportError:
        return False
    return True


def one_walk(controller: str, start: str, simulator: str, steps: int, gait_json: str,
             time_constant: Optional[float] = None, plant_json: Optional[str] = None) -> Dict[str, object]:
    """Per-step periods and lengths of one walk, its torque peaks after the impacts, the soft
    contact's slip and airborne time."""
    import bipedpbc as bp
    from .mujoco_plant import MujocoContact

    gait = bp.Gait.from_json(gait_json)
    model, plant = bp.Model(gait.parameters), plant_model(gait, plant_json)
    x0 = bp.orbit_state(plant, gait) if start == "orbit" else bp.off_orbit_state(plant, gait)
    contact = MujocoContact(solref=(time_constant, 1.0)) if time_constant else None
    r = bp.simulate(bp.make_controller(controller, model, gait), *x0, plant=plant, steps=steps, simulator=simulator,
                    contact=contact)
    after = [float(np.abs(r.u[(r.t > s["t_impact"]) & (r.t <= s["t_impact"] + AFTER_IMPACT)]).max(initial=0.0))
             for s in r.steps]
    return {"controller": controller, "start": start, "simulator": simulator, "time_constant": time_constant,
            "status": r.status, "reason": r.reason, "periods": [s["period"] for s in r.steps],
            "lengths": [s["length"] for s in r.steps], "peak_torque_after_impacts": after,
            "slip": [s.get("stance_slip", 0.0) for s in r.steps], "airborne": [s.get("airborne", 0.0) for s in r.steps],
            "peak_torque": r.peak_torque}


def contact_study(out: Path, gait: Gait, client, quick: bool = False, say: Callable[[str], None] = print,
                  plant_json: Optional[str] = None) -> dict:
    """Runs the comparison on the Dask client; writes its figure; returns the numbers for the report.
    `plant_json`: the plant's parameter file text (default the gait's robot)."""
    import bipedpbc as bp
    from .plots import rigid_vs_soft_figure

    if not mujoco_available():
        say("  mujoco is not installed: skipped (pip install 'bipedpbc[mujoco]')")
        return {"available": False}
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    steps = 8 if quick else 20
    where = dict(gait_json=gait.to_json(), plant_json=plant_json)
    cases = [dict(controller=c, start=st, simulator=sim, steps=steps, **where)
             for c in bp.CONTROLLERS for st in STARTS for sim in ("rigid", "mujoco")]
    sweep = [dict(controller=c, start="orbit", simulator="mujoco", steps=steps, time_constant=tc, **where)
             for c in ("ida-pbc", "pbc") for tc in TIME_CONSTANTS]
    say(f"  {len(cases)} walks, rigid and soft, and a sweep of the contact's time constant ({len(sweep)} walks)")
    from .mujoco_plant import MujocoContact

    rows: List[dict] = client.gather([client.submit(one_walk, **c, pure=False) for c in cases + sweep])
    walks, softness = rows[:len(cases)], rows[len(cases):]
    figure = rigid_vs_soft_figure(walks, gait, out / "rigid_vs_soft.png")
    return {"available": True, "steps": steps, "walks": walks, "softness": softness,
            "default_time_constant": MujocoContact().solref[0], "figure": figure}

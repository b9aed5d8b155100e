"""Readable reprs of the compiled types (instead of <... object at 0x...>): what a user sees at
the prompt or in a notebook."""
from __future__ import annotations

import numpy as np

from . import _core


def _gain(k) -> str:
    k = np.asarray(k)
    return f"{k[0, 0]:g} I" if np.array_equal(k, k[0, 0] * np.eye(len(k))) else "[4x4]"


def _link(l) -> str:
    return f"Link(mass={l.mass:g}, length={l.length:g}, com={l.com:g}, inertia={l.inertia:g})"


def _options(o) -> str:
    names = [n for n in dir(o) if not n.startswith("_") and not callable(getattr(o, n))
             and n not in ("actuators", "sensing")]
    return f"{type(o).__name__}(" + ", ".join(f"{n}={getattr(o, n)!r}" for n in names) + ")"


def install() -> None:
    _core.Link.__repr__ = _link
    _core.Parameters.__repr__ = lambda p: (f"Parameters(torso={_link(p.torso)}, femur={_link(p.femur)}, "
                                           f"tibia={_link(p.tibia)}, gravity={p.gravity:g}, "
                                           f"rotor_inertia={p.rotor_inertia:g}, gear_ratio={p.gear_ratio:g})")
    _core.Model.__repr__ = lambda m: f"Model(total mass {m.parameters.total_mass:g} kg)"
    _core.Gait.__repr__ = lambda g: (f"Gait({g.description!r}, T={g.period:.4g} s, S={g.step_length:.4g} m, "
                                     f"theta+={g.theta_plus:.4g}, theta-={g.theta_minus:.4g})")
    _core.Controller.__repr__ = lambda c: f"{type(c).__name__}({c.name!r})"
    _core.IdaPbc.__repr__ = lambda c: f"IdaPbc(R1={_gain(c.R1)}, R2={_gain(c.R2)})"
    for cls in (_core.PassivityHzd, _core.IoLinearization, _core.OutputPd):
        cls.__repr__ = lambda c: f"{type(c).__name__}(Kp={_gain(c.Kp)}, Kd={_gain(c.Kd)})"
    for cls in (_core.SimulationOptions, _core.ActuatorOptions, _core.SensingOptions, _core.RunStats):
        cls.__repr__ = _options
    _core.StepRecord.__repr__ = lambda s: (f"StepRecord(index={s.index}, period={s.period:.6g}, length={s.length:.6g}, "
                                           f"t_impact={s.t_impact:.6g})")
    _core.Simulator.__repr__ = lambda s: (f"Simulator(time={s.time:.4f} s, {s.outcome.name}, "
                                          f"{s.steps_completed} steps)")
    _core.HzdAnalysis.__repr__ = lambda a: (f"HzdAnalysis(periodic={a.periodic}, T={a.period:.6g} s, "
                                            f"S={a.step_length:.6g} m, delta2={a.delta2:.6g})")

"""Command line: `bipedpbc <command>`; `bipedpbc --help` lists the commands."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from . import __version__
from ._core import (CASE_STUDY_Q_OFFSET, CASE_STUDY_VELOCITY_SCALE, DEFAULT_RATE, MAX_DELAY_SAMPLES, MAX_STEPS, Error,
                    Model, Parameters, RobotDescription, RobotModel, SimulationOptions)
from .files import INTERRUPTED, json_text, run_folder
from .simulation import CONTROLLERS, REGISTRY, SIMULATORS, Interrupted, gait_file_dof

_DEFAULTS = SimulationOptions()  # the library's simulation defaults, shown in --help

# A mid-stance configuration (q1..q5), knees slightly bent, used for drawings and summaries.
MID_STANCE = np.array([0.25, -0.05, 0.3, 0.6, 0.1])


def _number(kind: str, lo: float, hi: float = float("inf"), lo_open: bool = False, integer: bool = False):
    """An argparse type: a finite number (an integer if asked) in [lo, hi] ((lo, hi] with
    lo_open); otherwise one line naming what is allowed."""
    def parse(text: str):
        try:
            v = int(text) if integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {'an integer' if integer else 'a number'}") from None
        if (not integer and not np.isfinite(v)) or v < lo or (lo_open and v == lo) or v > hi:
            bound = f"{'>' if lo_open else '>='} {lo:g}" + (f" and <= {hi:.10g}" if hi < float("inf") else "")
            raise argparse.ArgumentTypeError(f"{text} is not a valid {kind}: it must be {bound}")
        return v
    return parse


SEED = _number("seed", 0, 2 ** 64 - 1, integer=True)
NON_NEGATIVE = _number("value", 0)
POSITIVE = _number("value", 0, lo_open=True)


def _robot_description(args, any_size: bool = False) -> RobotDescription | None:
    """The description --robot names (a shipped robot or a file); None without --robot. Five-link
    unless the command runs any robot (any_size)."""
    robot = getattr(args, "robot", None)
    if not robot:
        return None
    from . import robots
    shipped = robots()
    if robot not in shipped and not Path(robot).exists():
        raise Error(f"unknown robot {robot!r}: neither a shipped robot ({', '.join(shipped)}) nor a file")
    d = RobotDescription.load(shipped.get(robot, robot))
    if d.dof != 5 and not any_size:
        raise Error(f"robot {d.name!r} has {d.dof} links: {args.command} runs five-link robots only "
                    "(design-gait, simulate and reproduce take any robot)")
    return d


def _other_robot(args) -> RobotDescription | None:
    """The --robot description when it is not five-link (the RobotModel path), else None."""
    d = _robot_description(args, any_size=True)
    return d if d is not None and d.dof != 5 else None


def _check_robot_fits_gait(args) -> None:
    """--robot and --gait together: the robot must have the links of the gait's robot (the plant
    may differ from the gait's robot in its masses and inertias, which is model error)."""
    robot = _robot_description(args, any_size=True)
    if robot is None or not getattr(args, "gait", None):
        return
    links = gait_file_dof(args.gait) or 5  # 0: RABBIT's form of a gait file, five links
    if robot.dof != links:
        raise Error(f"--robot {args.robot} ({robot.name}, {robot.dof} links) does not fit --gait {args.gait} "
                    f"(a gait of a {links}-link robot): give the gait's robot, or design a gait for this one "
                    "(design-gait --robot)")


def _robot_parameters(args) -> Parameters | None:
    """The robot of --robot or of --parameters; None: neither."""
    d = _robot_description(args)
    if d is not None:
        return d.parameters()
    return Parameters.load(args.parameters) if args.parameters else None


def _model(args) -> Model:
    p = _robot_parameters(args)
    return Model(p) if p is not None else Model.rabbit()


def model_summary(model: Model, q=MID_STANCE) -> dict:
    """Key numbers of the model at configuration q, as plain Python types."""
    p = model.parameters
    M = model.mass_matrix(q)
    return {
        "total_mass_kg": p.total_mass,
        "gravity": p.gravity,
        "links": {name: {"mass": l.mass, "length": l.length, "com": l.com, "inertia": l.inertia}
                  for name, l in (("torso", p.torso), ("femur", p.femur), ("tibia", p.tibia))},
        "q": q.tolist(),
        "theta": model.theta(q),
        "points": {k: v.tolist() for k, v in model.points(q).items()},
        "mass_matrix_eigenvalues": np.linalg.eigvalsh(M).tolist(),
        "potential_energy": model.potential_energy(q),
    }


def cmd_info(args) -> int:
    print(json_text(model_summary(_model(args))), end="")
    return 0


def cmd_draw(args) -> int:
    from .plots import save_robot_png

    q = np.array(args.q, dtype=float) if args.q else MID_STANCE
    path = save_robot_png(_model(args), q, Path(args.out))
    print(f"wrote {path}")
    return 0


def cmd_reproduce(args) -> int:
    """The main job: the paper's case studies and figures, our sweeps, an animation, a report."""
    from . import Gait
    from .reproduce import reproduce, reproduce_robot

    _check_robot_fits_gait(args)
    other = _other_robot(args)
    if other is not None:
        from . import RobotGait
        unused = [flag for flag, given in (("--quick", args.quick), ("--scheduler", args.scheduler),
                                           ("--workers", args.workers)) if given]
        if unused:  # case study I of a robot is one small serial job
            print(f"reproduce --robot {other.name}: {', '.join(unused)} do not apply (case study I only)",
                  file=sys.stderr)
        report = reproduce_robot(Path(args.out), other, RobotGait.load(args.gait) if args.gait else None)
        print(f"report: {report}")
        return 0
    gait = Gait.load(args.gait) if args.gait else None
    plant = _robot_parameters(args)
    report = reproduce(Path(args.out), quick=args.quick, scheduler=args.scheduler, workers=args.workers, gait=gait,
                       plant=plant)
    print(f"report: {report}")
    return 0


def cmd_design_gait(args) -> int:
    from .gait_design import DesignSpec, GaitDesignError, design_gait, verify_gait

    # The limits of a --robot file are its own unless a flag overrides them: each joint's for a
    # robot other than five-link, the smallest for a five-link one (RABBIT's form of the spec).
    robot, defaults = _robot_description(args, any_size=True), DesignSpec()
    other = robot is not None and robot.dof != 5
    model = RobotModel(robot) if other else _model(args)
    max_torque = args.max_torque or (min(robot.torque_limits) if robot else defaults.max_torque)
    friction = args.friction or (robot.friction if robot else defaults.friction)
    per_joint = tuple(robot.torque_limits) if other and not args.max_torque else None
    spec = DesignSpec(period=args.period, step_length=args.length, max_torque=max_torque, friction=friction,
                      max_delta2=args.max_delta2, torque_limits=per_joint)
    try:
        gait = design_gait(model, spec, max_iter=args.max_iter)
    except GaitDesignError as e:
        print(f"bipedpbc design-gait: {e}", file=sys.stderr)
        return 1
    checks = verify_gait(model, gait, spec)
    for name, c in checks.items():
        print(f"  {'ok ' if c['ok'] else 'BAD'}  {name}: {c['value']:.6g} (limit {c['limit']:.6g})")
    gait.save(args.out)
    print(f"wrote {args.out}")
    return 0 if all(c["ok"] for c in checks.values()) else 1


def cmd_simulate(args) -> int:
    _check_robot_fits_gait(args)
    other = _other_robot(args)
    if other is not None or (args.gait and gait_file_dof(args.gait)):
        return _simulate_other_robot(args, other)
    from . import Gait, controller_gains, make_controller, off_orbit_state, orbit_state, simulate
    from .plots import case_study_figures

    gait = Gait.load(args.gait) if args.gait else Gait.default()
    # The plant: the robot the gait was designed for, or that of --parameters / --robot (same lengths).
    robot = _robot_parameters(args)
    plant = Model(robot) if robot is not None else Model(gait.parameters)
    controller_model = Model(gait.parameters)
    if args.uncertainty:
        from .studies import uncertain_model
        controller_model = uncertain_model(gait.parameters, args.uncertainty, args.seed, args.distribution)
    if Path(args.out).exists() and not Path(args.out).is_dir():
        raise ValueError(f"--out {args.out} is a file; give a folder (it is created if missing)")
    gains = controller_gains(args.controller, gait, args.rate)
    gains.update(_gain_flags(args))
    controller = make_controller(args.controller, controller_model, gait, **gains)
    if args.start == "orbit":
        x0 = orbit_state(plant, gait)
    else:
        x0 = off_orbit_state(plant, gait, q_offset=args.q_offset, velocity_scale=args.velocity_scale)
    print(f"simulating {args.controller}, {args.steps} steps on the {args.simulator} plant ...", flush=True)
    result = simulate(controller, *x0, plant=plant, steps=args.steps, control_period=args.control_period,
                      unilateral_contact=not args.no_contact_check, simulator=args.simulator,
                      record_every=args.record_every, **hardware_conditions(args))
    with run_folder(args.out, result.settings, command="simulate"):  # the manifest lists the figures too
        out = result.save(args.out)
        if not args.no_figures:
            case_study_figures(result, controller, plant, out)
    return _report_run(args, result, out)


def _gain_flags(args) -> dict:
    """--R1, --R2, --Kp, --Kd given on the command line (each a scalar times I)."""
    spec = next(s for s in REGISTRY if s["name"] == args.controller)
    gains = {}
    for name in ("R1", "R2", "Kp", "Kd"):
        value = getattr(args, name)
        if value is not None:
            if name not in spec["gains"]:
                raise ValueError(f"--{name}: {args.controller} has no gain {name}; its gains are "
                                 f"{', '.join('--' + g for g in spec['gains'])}")
            gains[name] = value
    return gains


def _report_run(args, result, out: Path) -> int:
    last = result.steps[-1] if result.steps else None
    told = "" if result.status == "completed" else f" ({result.reason})"
    print(f"{args.controller}: {result.status}{told}; {len(result.steps)} step{'s' if len(result.steps) != 1 else ''} "
          f"in {result.wall_time * 1e3:.0f} ms"
          + (f"; last step T = {last['period']:.4f} s, S = {last['length']:.4f} m" if last else ""))
    print(f"peak torque {result.peak_torque:.1f} N m, peak |F_t|/F_n {result.peak_friction_ratio:.3f}, "
          f"saturated at {100 * result.saturated_fraction:.1f} % of the instants")
    print(f"wrote {out / 'summary.json'}, {out / 'trajectory.npz'}" + ("" if args.no_figures else " and figures"))
    return 0 if result.status == "completed" else 1


def _simulate_other_robot(args, robot: RobotDescription | None) -> int:
    """simulate on a robot other than five-link: its RobotModel, RobotGait and RobotSimulator."""
    from . import Gait, RobotGait
    from ._core import robot_gains
    from .plots import robot_walk_figure
    from .simulation import make_controller, off_orbit_state, orbit_state, simulate

    if args.gait:
        gait = RobotGait.load(args.gait)
    else:
        from . import _shipped_gait_of
        gait = _shipped_gait_of(robot)
    plant = RobotModel(robot if robot is not None else gait.robot)
    try:
        gait.check_against(plant)
    except Error as e:
        raise Error(f"--robot {args.robot} does not fit the gait: {e}") from None
    refused = [flag for flag, used in (("--uncertainty", args.uncertainty > 0), ("--parameters", bool(args.parameters)),
                                       ("--simulator mujoco", args.simulator != "rigid"))
               if used]
    if refused:
        raise Error(f"{', '.join(refused)}: run RABBIT's five-link model only")
    if Path(args.out).exists() and not Path(args.out).is_dir():
        raise ValueError(f"--out {args.out} is a file; give a folder (it is created if missing)")
    model = RobotModel(gait.robot)
    names = next(s["gains"] for s in REGISTRY if s["name"] == args.controller)
    gains = dict(zip(names, robot_gains(args.controller, model, gait, args.rate)))
    gains.update(_gain_flags(args))
    controller = make_controller(args.controller, model, gait, **gains)
    q_offset = None if args.q_offset == list(CASE_STUDY_Q_OFFSET) else args.q_offset
    x0 = orbit_state(plant, gait) if args.start == "orbit" else \
        off_orbit_state(plant, gait, q_offset=q_offset, velocity_scale=args.velocity_scale)
    print(f"simulating {args.controller} on {plant.description.name}, {args.steps} steps ...", flush=True)
    result = simulate(controller, *x0, plant=plant, steps=args.steps, control_period=args.control_period,
                      unilateral_contact=not args.no_contact_check, record_every=args.record_every,
                      **hardware_conditions(args))
    with run_folder(args.out, result.settings, command="simulate"):
        out = result.save(args.out)
        if not args.no_figures:
            robot_walk_figure(result, gait, out / "walk.png")
    return _report_run(args, result, out)


def hardware_conditions(args) -> dict:
    """The real-robot keywords of bp.simulate from the command line's flags."""
    return {"torque_limit": args.torque_limit, "rate_limit": args.rate_limit,
            "motor_time_constant": args.motor_time_constant, "mu": args.mu,
            "encoder_resolution": args.encoder_resolution, "noise_std": args.noise_std, "noise_seed": args.noise_seed,
            "delay_samples": args.delay_samples, "velocity": args.velocity, "velocity_cutoff": args.velocity_cutoff}


def add_hardware_flags(p) -> None:
    """Real-robot conditions (docs/hardware.md); every default is the library's (all off)."""
    act, sense = _DEFAULTS.actuators, _DEFAULTS.sensing
    g = p.add_argument_group("real-robot conditions (docs/hardware.md; 0 = off)")
    g.add_argument("--torque-limit", type=NON_NEGATIVE, default=act.torque_limit, metavar="NM",
                   help=f"per-joint torque saturation [N m] (RABBIT: 150; default {act.torque_limit:g})")
    g.add_argument("--rate-limit", type=NON_NEGATIVE, default=act.rate_limit, metavar="NM_PER_S",
                   help=f"per-joint torque rate limit [N m/s] (default {act.rate_limit:g})")
    g.add_argument("--motor-time-constant", type=NON_NEGATIVE, default=act.time_constant, metavar="S",
                   help=f"first-order motor lag [s] (default {act.time_constant:g})")
    g.add_argument("--mu", type=POSITIVE, default=None, metavar="MU",
                   help="enforce the friction cone with this coefficient (RABBIT: 0.6; default: not enforced)")
    g.add_argument("--encoder-resolution", type=NON_NEGATIVE, default=sense.encoder_resolution, metavar="RAD",
                   help=f"encoder quantization [rad] (14 bits: {2 * np.pi / 16384:.4g}; default {sense.encoder_resolution:g})")
    g.add_argument("--noise-std", type=NON_NEGATIVE, default=sense.noise_std, metavar="RAD",
                   help=f"Gaussian noise on the angle readings [rad] (default {sense.noise_std:g})")
    g.add_argument("--noise-seed", type=SEED, default=sense.noise_seed, metavar="K",
                   help=f"seed of the sensor noise (default {sense.noise_seed})")
    g.add_argument("--delay-samples", type=_number("delay", 0, MAX_DELAY_SAMPLES, integer=True), default=sense.delay_samples, metavar="K",
                   help=f"the controller sees the readings of K control instants ago (default {sense.delay_samples})")
    g.add_argument("--velocity", choices=["exact", "difference", "filtered"], default=sense.velocity,
                   help=f"the velocity the controller sees (default {sense.velocity})")
    g.add_argument("--velocity-cutoff", type=POSITIVE, default=sense.velocity_cutoff, metavar="RAD_PER_S",
                   help=f"corner of the filtered velocity [rad/s] (default {sense.velocity_cutoff:.4g})")


def cmd_params(args) -> int:
    """Writes the default (RABBIT) parameter file, the format --parameters and bp.Parameters.load read."""
    _model(args).parameters.save(args.out)
    print(f"wrote {args.out}")
    return 0


def cmd_export_gait(args) -> int:
    """A gait, its robot and the default gains as C tables for bipedpbc/control.h."""
    from . import Gait
    from .export import c_table
    from .files import write_text

    gait = Gait.load(args.gait) if args.gait else Gait.default()
    print(f"wrote {write_text(Path(args.out), c_table(gait, args.name, args.rate))}")
    return 0


def cmd_fmu(args) -> int:
    from .fmu import write_fmu

    print(f"wrote {write_fmu(args.out)}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from .gait_design import DesignSpec

    ap = argparse.ArgumentParser(prog="bipedpbc", description=__doc__)
    ap.add_argument("--version", action="version", version=f"bipedpbc {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)

    def robot_flags(p, parameters_help="parameter file (JSON); default RABBIT"):
        g = p.add_mutually_exclusive_group()
        g.add_argument("--parameters", metavar="FILE", help=parameters_help)
        g.add_argument("--robot", metavar="NAME|FILE",
                       help="a shipped robot (rabbit, three_link, seven_link) or a robot description file "
                            "(docs/files.md): its masses, lengths and inertias, and for design-gait its torque "
                            "limits and friction (simulate's real-robot flags set those); design-gait, simulate "
                            "and reproduce take robots of any size, the other commands five-link ones")
        return p


    p = robot_flags(sub.add_parser("info", help="print a summary of the model"))
    p.set_defaults(func=cmd_info)
    p = robot_flags(sub.add_parser("draw", help="draw the robot at a configuration to a PNG"))
    p.add_argument("--q", type=float, nargs=5, metavar=("Q1", "Q2", "Q3", "Q4", "Q5"))
    p.add_argument("--out", default="robot.png")
    p.set_defaults(func=cmd_draw)
    p = robot_flags(sub.add_parser("design-gait", help="optimize an HZD gait (Bezier virtual constraints)"))
    spec = DesignSpec()
    p.add_argument("--period", type=POSITIVE, default=spec.period, help=f"step period T [s] (default {spec.period:g})")
    p.add_argument("--length", type=POSITIVE, default=spec.step_length,
                   help=f"step length S [m] (default {spec.step_length:g})")
    p.add_argument("--max-torque", type=POSITIVE, default=None,
                   help=f"joint torque limit [N m] (default: the --robot file's smallest, else {spec.max_torque:g})")
    p.add_argument("--friction", type=POSITIVE, default=None,
                   help=f"friction coefficient mu (default: the --robot file's, else {spec.friction:g})")
    p.add_argument("--max-delta2", type=_number("Poincare map derivative", 0, 1, lo_open=True), default=spec.max_delta2,
                   metavar="D", help=f"largest delta^2 of the restricted Poincare map: the smaller, the faster the "
                                     f"gait's own convergence (default {spec.max_delta2:g})")
    p.add_argument("--max-iter", type=_number("iteration count", 1, 100000, integer=True), default=300, help="SLSQP iterations per attempt")
    p.add_argument("--out", default="gait.json", help="output gait file (default gait.json)")
    p.set_defaults(func=cmd_design_gait)
    p = sub.add_parser("simulate", help="simulate the closed-loop walker")
    p.add_argument("--controller", choices=CONTROLLERS, default=CONTROLLERS[0],
                   help="; ".join(f"{s['name']}: {s['summary']}" for s in REGISTRY) + f" (default {CONTROLLERS[0]})")
    p.add_argument("--steps", type=_number("step count", 1, MAX_STEPS, integer=True), default=_DEFAULTS.steps, help=f"steps to walk (default {_DEFAULTS.steps})")
    p.add_argument("--uncertainty", type=_number("fraction", 0, 0.99), default=0.0, metavar="D",
                   help="relative error of the controller's model parameters (e.g. 0.4)")
    p.add_argument("--seed", type=SEED, default=0, metavar="K", help="seed of the uncertainty draw (default 0)")
    p.add_argument("--distribution", choices=["signs", "uniform"], default="signs",
                   help="how the uncertainty draws s_i (docs/uncertainty.md; default signs)")
    robot_flags(p, "the plant's parameter file (`bipedpbc params` writes one; default: the gait's robot)")
    gains = p.add_argument_group("gains (scalars times I; default: the registry's, from --rate)")
    gains.add_argument("--rate", type=POSITIVE, default=DEFAULT_RATE, metavar="PER_S",
                       help=f"the law's tuning rate: R1 = R2 = r I for ida-pbc, the pole frequency omega for the "
                            f"others (default {DEFAULT_RATE:g})")
    for name, meaning in (("R1", "IDA-PBC"), ("R2", "IDA-PBC"), ("Kp", "pbc, io-lin, pd"), ("Kd", "pbc, io-lin, pd")):
        gains.add_argument(f"--{name}", type=POSITIVE, default=None, metavar="K", help=f"{name} = K I ({meaning})")
    p.add_argument("--record-every", type=_number("sample stride", 1, 10**6, integer=True), default=1, metavar="K",
                   help="keep every K-th control instant in trajectory.npz (the impacts always; default 1)")
    p.add_argument("--no-contact-check", action="store_true",
                   help="a stance foot that would pull on the ground is not a fall (the paper's setting)")
    p.add_argument("--q-offset", type=float, nargs="+", default=list(CASE_STUDY_Q_OFFSET), metavar="RAD",
                   help=f"case-study start: joints off the gait at theta+, one per joint (default "
                        f"{' '.join(map(str, CASE_STUDY_Q_OFFSET))}; on other robots the hips as these, every joint "
                        "below them as the knees)")
    p.add_argument("--velocity-scale", type=POSITIVE, default=CASE_STUDY_VELOCITY_SCALE, metavar="F",
                   help=f"case-study start: the orbit's velocity times F (default {CASE_STUDY_VELOCITY_SCALE:g})")
    p.add_argument("--control-period", type=NON_NEGATIVE, default=_DEFAULTS.control_period,
                   help=f"zero-order hold [s]; 0 = continuous (default {_DEFAULTS.control_period})")
    p.add_argument("--gait", metavar="FILE", help="gait file (default: the shipped gait of --robot, else RABBIT's)")
    p.add_argument("--simulator", choices=SIMULATORS, default=SIMULATORS[0],
                   help="rigid impacts (the library's CVODE simulator) or MuJoCo's soft contact, which needs "
                        "pip install 'bipedpbc[mujoco]' (docs/mujoco.md; default rigid)")
    p.add_argument("--start", choices=["case-study", "orbit"], default="case-study",
                   help="the case studies' off-orbit start, or the gait's own post-impact state, a start a "
                        "real robot could make (docs/hardware.md; default case-study)")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--out", required=True, help="output folder")
    add_hardware_flags(p)
    p.set_defaults(func=cmd_simulate)
    p = robot_flags(sub.add_parser("params", help="write a parameter file (RABBIT's, or --parameters' own)"))
    p.add_argument("--out", default="robot.json", help="output file (default robot.json)")
    p.set_defaults(func=cmd_params)
    p = sub.add_parser("export-gait", help="write a gait, its robot and the default gains as C tables "
                                           "for firmware (bipedpbc/control.h)")
    p.add_argument("--format", choices=["c"], default="c", help="the table's language (default c: C and C++)")
    p.add_argument("--gait", metavar="FILE", help="gait file (default: the shipped RABBIT gait)")
    p.add_argument("--name", default="gait", help="prefix of the tables' names, a C identifier (default gait)")
    p.add_argument("--rate", type=POSITIVE, default=DEFAULT_RATE, metavar="PER_S",
                   help=f"tuning rate of the gains, as for simulate (default {DEFAULT_RATE:g})")
    p.add_argument("--out", default="gait_table.h", help="output header (default gait_table.h)")
    p.set_defaults(func=cmd_export_gait)
    p = sub.add_parser("fmu", help="write the closed-loop walker FMU (FMI 2.0 co-simulation)")
    p.add_argument("--out", default="BipedWalker.fmu", help="file or folder (default BipedWalker.fmu)")
    p.set_defaults(func=cmd_fmu)
    p = sub.add_parser("reproduce", help="the main job: the paper's case studies and figures")
    p.add_argument("--out", default="results", help="output folder (default: results)")
    p.add_argument("--gait", metavar="FILE", help="gait file (default: the shipped RABBIT gait)")
    robot_flags(p, "the plant's parameter file for every run (`bipedpbc params` writes one; the controllers "
                   "keep the gait's model; default: the gait's robot)")
    p.add_argument("--quick", action="store_true", help="a smaller run of every part (fewer cases and draws)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler (default: a local cluster)")
    p.add_argument("--workers", type=_number("worker count", 1, 256, integer=True), help="local Dask worker processes (default: min(2, cores))")
    p.set_defaults(func=cmd_reproduce)
    return ap


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (Error, ValueError, OSError, ImportError) as e:
        if INTERRUPTED.is_set():  # a library failed on the way out of a Ctrl-C it swallowed
            print(f"bipedpbc {args.command}: interrupted", file=sys.stderr)
            return 130
        print(f"bipedpbc {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as e:  # files already written are whole; the run's manifest is not written
        where = f" at t = {e.result.t[-1]:.3f} s" if isinstance(e, Interrupted) and len(e.result.t) else ""
        print(f"bipedpbc {args.command}: interrupted{where}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

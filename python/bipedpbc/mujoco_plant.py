"""MuJoCo as a second plant (docs/mujoco.md): the walker on soft contact, with the controllers of
the library unchanged.

The MJCF is generated from bp.Parameters: a torso with a planar base (slide x, slide z, hinge
pitch at the hip) and two legs of femur and tibia on hinges, each ending in a small sphere, the
point foot; only the feet touch the floor. The controller sees the joint sensors at every control
instant, mapped to its coordinates (q1..q4 of the current stance and swing legs, q5 the torso
angle); its torques go to the motors with the same zero-order hold (and through the same
bp.Sensor / bp.Actuator as the rigid simulator when real-robot conditions are asked for). A
touchdown is a contact force on the swing foot ahead of the stance foot: the legs swap names and
the controller is sampled again, as in the rigid simulator. Needs `pip install bipedpbc[mujoco]`.
"""
from __future__ import annotations

import threading
import time
from dataclasses import asdict, dataclass
from typing import Dict, List, Optional, Tuple

import numpy as np

from ._core import Actuator, Controller, Gait, Model, Parameters, Sensor

LEGS = ("a", "b")  # the physical legs; leg "a" is the stance leg at the start


def require_mujoco():
    """The mujoco module, or an ImportError that says how to get it."""
    try:
        import mujoco
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("the MuJoCo plant needs the mujoco package: pip install 'bipedpbc[mujoco]'") from e
    _catch_warnings(mujoco)
    return mujoco


# MuJoCo reports trouble (a NaN or huge value in the state or the controls, an unstable step) by
# a warning it writes to MUJOCO_LOG.TXT in the working directory, and resets the state it could not
# use. The plant catches the warnings instead (each thread's run its own) and ends the run there.
_RUN = threading.local()
_CATCH = threading.Lock()


def _catch_warnings(mujoco) -> None:
    with _CATCH:
        if mujoco.get_mju_user_warning() is None:  # a handler of the user's own stays theirs
            mujoco.set_mju_user_warning(_on_warning)


def _on_warning(message: str) -> None:
    warnings = getattr(_RUN, "warnings", None)
    if warnings is not None:
        warnings.append(message.strip())


# The largest control MuJoCo applies (mjMAXVAL): beyond it mj_step zeroes every control and warns.
MAX_TORQUE = 1e10
TIMESTEP_RANGE = (1e-5, 1e-2)  # s: MujocoContact.timestep; finer runs for minutes a step


@dataclass(frozen=True)
class MujocoContact:
    """Contact and integration settings of the MuJoCo plant (docs/mujoco.md: the defaults are the
    measured closest to the rigid model)."""
    timestep: float = 2.5e-4                 # s, physics step (a control period is a whole number of them)
    solref: Tuple[float, float] = (0.001, 1.0)  # contact time constant (s) and damping ratio
    solimp: Tuple[float, float, float, float, float] = (0.99, 0.999, 0.001, 0.5, 2.0)
    cone: str = "elliptic"                   # or "pyramidal"
    friction: float = 1.0                    # mu of the foot contact (real-robot `mu` overrides it)
    foot_radius: float = 0.01                # m, the sphere of the point foot
    touchdown_force: float = 1.0             # N, normal force on the swing foot that counts as touchdown

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        lo, hi = TIMESTEP_RANGE
        if isinstance(self.timestep, bool) or not isinstance(self.timestep, (int, float, np.number)) \
                or not lo <= self.timestep <= hi:
            raise ValueError(f"mujoco timestep must be a number from {lo:g} to {hi:g} s, got {self.timestep!r}")
        for name, value, n in (("solref", self.solref, 2), ("solimp", self.solimp, 5)):
            try:
                ok = len(value) == n and bool(np.all(np.isfinite(np.asarray(value, dtype=float))))
            except (TypeError, ValueError):
                ok = False
            if not ok:
                raise ValueError(f"mujoco {name} must be {n} finite numbers, got {value!r}")
        if self.cone not in ("elliptic", "pyramidal"):
            raise ValueError(f"mujoco cone must be 'elliptic' or 'pyramidal', got {self.cone!r}")
        for name in ("friction", "foot_radius", "touchdown_force"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.number)) \
                    or not (np.isfinite(value) and value > 0):
                raise ValueError(f"mujoco {name} must be a positive number, got {value!r}")


def mjcf(parameters: Parameters, contact: MujocoContact = MujocoContact()) -> str:
    """The MJCF of the planar biped with these parameters."""
    contact.validate()
    T, F, S = parameters.torso, parameters.femur, parameters.tibia
    armature = parameters.rotor_inertia * parameters.gear_ratio ** 2
    fmt = lambda x: repr(float(x))  # noqa: E731 - exact round trip of every number

    def inertial(link, down):
        z = -link.com if down else link.com
        i = fmt(link.inertia)  # about the CoM; only the pitch axis (y) acts in the plane
        return f'<inertial pos="0 0 {fmt(z)}" mass="{fmt(link.mass)}" diaginertia="{i} {i} {i}"/>'

    legs = "".join(f"""
      <body name="femur_{leg}">
        <joint name="hip_{leg}" type="hinge" axis="0 1 0" armature="{fmt(armature)}"/>
        {inertial(F, True)}
        <geom type="capsule" fromto="0 0 0 0 0 {fmt(-F.length)}" size="0.02"/>
        <body name="tibia_{leg}" pos="0 0 {fmt(-F.length)}">
          <joint name="knee_{leg}" type="hinge" axis="0 1 0" armature="{fmt(armature)}"/>
          {inertial(S, True)}
          <geom type="capsule" fromto="0 0 0 0 0 {fmt(-S.length)}" size="0.015"/>
          <geom name="foot_{leg}" type="sphere" pos="0 0 {fmt(-S.length)}" size="{fmt(contact.foot_radius)}"
                contype="1" conaffinity="0"/>
          <site name="foot_{leg}" pos="0 0 {fmt(-S.length)}"/>
        </body>
      </body>""" for leg in LEGS)
    joints = ["pitch"] + [f"{j}_{leg}" for leg in LEGS for j in ("hip", "knee")]
    sensors = "".join(f'<jointpos name="pos_{j}" joint="{j}"/><jointvel name="vel_{j}" joint="{j}"/>' for j in joints)
    motors = "".join(f'<motor name="motor_{j}_{leg}" joint="{j}_{leg}"/>' for leg in LEGS for j in ("hip", "knee"))
    solref = " ".join(fmt(x) for x in contact.solref)
    solimp = " ".join(fmt(x) for x in contact.solimp)
    return f"""<mujoco model="bipedpbc planar biped">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="{fmt(contact.timestep)}" gravity="0 0 {fmt(-parameters.gravity)}" cone="{contact.cone}"
          integrator="implicitfast"/>
  <default><geom contype="0" conaffinity="0" mass="0" friction="{fmt(contact.friction)} 0.005 0.0001"
                 solref="{solref}" solimp="{solimp}"/></default>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 1" pos="0 0 {fmt(-contact.foot_radius)}" contype="0" conaffinity="1"/>
    <body name="torso">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="z" type="slide" axis="0 0 1"/>
      <joint name="pitch" type="hinge" axis="0 1 0"/>
      {inertial(T, False)}
      <geom type="capsule" fromto="0 0 0 0 0 {fmt(T.length)}" size="0.03"/>{legs}
    </body>
  </worldbody>
  <actuator>{motors}</actuator>
  <sensor>{sensors}</sensor>
</mujoco>
"""


class MujocoWalker:
    """The MuJoCo model and the map between its coordinates and the controller's.

    MuJoCo's hinges turn about +y, which tilts an upward link toward +x: the torso's pitch is q5,
    a femur's absolute angle is pitch + hip and a tibia's adds the knee, so hip = -q_hip and
    knee = +q_knee (conventions.md) for whichever leg is the stance leg."""

    def __init__(self, parameters: Parameters, contact: MujocoContact = MujocoContact()):
        mujoco = require_mujoco()
        self.mujoco, self.contact, self.parameters = mujoco, contact, parameters
        self.model = mujoco.MjModel.from_xml_string(mjcf(parameters, contact))
        self.data = mujoco.MjData(self.model)
        jnt = lambda name: self.model.joint(name)  # noqa: E731
        self.qpos_of = {j: int(jnt(j).qposadr[0]) for j in ("x", "z", "pitch", "hip_a", "knee_a", "hip_b", "knee_b")}
        self.dof_of = {j: int(jnt(j).dofadr[0]) for j in self.qpos_of}
        self.sensor_of = {self.model.sensor(i).name: int(self.model.sensor_adr[i]) for i in range(self.model.nsensor)}
        self.motor_of = {self.model.actuator(i).name: i for i in range(self.model.nu)}
        self.foot_geom = {leg: int(self.model.geom(f"foot_{leg}").id) for leg in LEGS}
        self.foot_site = {leg: int(self.model.site(f"foot_{leg}").id) for leg in LEGS}

    # ---- the coordinate map ----
    def angles(self, stance: int) -> List[str]:
        s, w = LEGS[stance], LEGS[1 - stance]
        return [f"hip_{s}", f"hip_{w}", f"knee_{s}", f"knee_{w}", "pitch"]

    SIGNS = np.array([-1.0, -1.0, 1.0, 1.0, 1.0])  # MuJoCo angle = sign * q

    def read(self, stance: int) -> Tuple[np.ndarray, np.ndarray]:
        """(q, dq) in the controller's coordinates, from the joint sensors (computed by the last
        mj_forward, or at the start of the last mj_step)."""
        d, adr = self.data.sensordata, self.sensor_of
        names = self.angles(stance)
        q = self.SIGNS * np.array([d[adr[f"pos_{j}"]] for j in names])
        dq = self.SIGNS * np.array([d[adr[f"vel_{j}"]] for j in names])
        return q, dq

    def state(self, stance: int) -> Tuple[np.ndarray, np.ndarray]:
        """(q, dq) in the controller's coordinates from the state itself (qpos, qvel)."""
        names = self.angles(stance)
        q = self.SIGNS * np.array([self.data.qpos[self.qpos_of[j]] for j in names])
        dq = self.SIGNS * np.array([self.data.qvel[self.dof_of[j]] for j in names])
        return q, dq

    def set_torque(self, u: np.ndarray, stance: int) -> None:
        """The motors' torques for the controller's u (virtual work u . dq_a kept)."""
        for k, j in enumerate(self.angles(stance)[:4]):
            self.data.ctrl[self.motor_of[f"motor_{j}"]] = self.SIGNS[k] * u[k]

    def place(self, q: np.ndarray, dq: np.ndarray, stance: int, foot_x: float = 0.0) -> None:
        """Puts the robot at the controller's (q, dq) with the stance foot resting at (foot_x, 0)."""
        m, d, mj = self.model, self.data, self.mujoco
        d.qpos[:] = 0.0
        d.qvel[:] = 0.0
        for k, j in enumerate(self.angles(stance)):
            d.qpos[self.qpos_of[j]] = self.SIGNS[k] * q[k]
            d.qvel[self.dof_of[j]] = self.SIGNS[k] * dq[k]
        mj.mj_kinematics(m, d)
        foot = d.site_xpos[self.foot_site[LEGS[stance]]]
        d.qpos[self.qpos_of["x"]] = foot_x - foot[0]
        d.qpos[self.qpos_of["z"]] = -foot[2]
        # the base velocity that keeps the stance foot still: J_base v + J_angles w = 0 (J_base = I)
        mj.mj_kinematics(m, d)
        mj.mj_comPos(m, d)
        jac = np.zeros((3, m.nv))
        mj.mj_jacSite(m, d, jac, None, self.foot_site[LEGS[stance]])
        v = jac @ d.qvel
        d.qvel[self.dof_of["x"]] = -v[0]
        d.qvel[self.dof_of["z"]] = -v[2]
        mj.mj_forward(m, d)

    def foot(self, leg: int) -> np.ndarray:
        """World (x, z) of a foot's point (the sphere's centre)."""
        p = self.data.site_xpos[self.foot_site[LEGS[leg]]]
        return np.array([p[0], p[2]])

    def foot_force(self, leg: int) -> np.ndarray:
        """(tangential x, normal z) force of the floor on a foot, N (0 without contact)."""
        mj, m, d = self.mujoco, self.model, self.data
        total = np.zeros(2)
        f6 = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            if self.foot_geom[LEGS[leg]] in (c.geom1, c.geom2):
                mj.mj_contactForce(m, d, i, f6)
                frame = np.array(c.frame).reshape(3, 3)  # rows: normal, tangent 1, tangent 2
                world = frame.T @ f6[:3]
                sign = 1.0 if c.geom2 == self.foot_geom[LEGS[leg]] else -1.0  # force on geom2 is +
                total += sign * np.array([world[0], world[2]])
        return total

    def held_accelerations(self, q, dq, u, stance: int = 0) -> np.ndarray:
        """ddq (controller's coordinates) with the stance foot held, from MuJoCo's own mass matrix,
        bias forces and foot Jacobian (a rigid point constraint, solved exactly): for comparing
        the generated model with bp.Model.forward_dynamics."""
        mj, m, d = self.mujoco, self.model, self.data
        self.place(np.asarray(q, float), np.asarray(dq, float), stance)
        self.set_torque(np.asarray(u, float), stance)
        mj.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mj.mj_fullM(m, d, M)
        tau = d.qfrc_actuator - d.qfrc_bias
        site = self.foot_site[LEGS[stance]]
        jac, jdot = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mj.mj_jacSite(m, d, jac, None, site)
        mj.mj_jacDot(m, d, jdot, None, d.site_xpos[site], m.site_bodyid[site])
        J, Jd = jac[[0, 2]], jdot[[0, 2]]
        Minv_tau, Minv_Jt = np.linalg.solve(M, tau), np.linalg.solve(M, J.T)
        lam = np.linalg.solve(J @ Minv_Jt, -(J @ Minv_tau + Jd @ d.qvel))
        qacc = Minv_tau + Minv_Jt @ lam
        return self.SIGNS * np.array([qacc[self.dof_of[j]] for j in self.angles(stance)])


@dataclass
class _Step:
    t_start: float
    stance_x: float
    peak_force: float = 0.0
    slip: float = 0.0
    airborne: float = 0.0


def simulate_mujoco(controller: Controller, q0, dq0, plant: Model, *, steps: int, control_period: float,
                    contact: MujocoContact, record: bool, options) -> dict:
    """One walk on MuJoCo: the fields of a SimulationResult (simulation.py builds it)."""
    mujoco = require_mujoco()
    if not control_period > 0:
        raise ValueError("the MuJoCo plant needs a sampled controller: control_period > 0")
    substeps = int(round(control_period / contact.timestep))
    if substeps < 1 or abs(substeps * contact.timestep - control_period) > 1e-9 * control_period:
        raise ValueError(f"control_period {control_period} must be a whole number of MuJoCo timesteps "
                         f"({contact.timestep})")
    if options.enforce_friction:
        contact = MujocoContact(**{**asdict(contact), "friction": options.friction})
    gait: Gait = controller.gait
    w = MujocoWalker(plant.parameters, contact)
    m, d = w.model, w.data
    sensing, acting = options.sensing, options.actuators
    sensor = Sensor(sensing, control_period) if sensing.any() else None
    actuator = Actuator(acting) if acting.any() else None
    stance = 0
    w.place(np.asarray(q0, float), np.asarray(dq0, float), stance)
    rec: Dict[str, list] = {k: [] for k in ("t", "q", "dq", "u", "step", "lyapunov", "hip_x")}
    step_records: List[dict] = []
    stats = {"peak_torque": 0.0, "peak_friction_ratio": 0.0, "samples": 0, "saturated": 0}
    status, reason = "running", ""
    max_step = options.max_step_factor * gait.period
    theta_floor = gait.theta_plus - options.backward_margin
    current = _Step(0.0, w.foot(stance)[0])
    u = np.zeros(4)
    lyap = 0.0
    started = time.perf_counter()

    def control(kind: str) -> None:
        nonlocal u, lyap
        q, dq = w.read(stance)
        seen_q, seen_dq, relabel_u = q, dq, False
        if sensor is not None:
            if kind == "start":
                r = sensor.reset(q, dq)
            elif kind == "grid":
                r = sensor.sample(q, dq)
            else:
                predicted = controller.model.impact(sensor.last_reading, sensor.velocity).dq_plus \
                    if sensing.velocity != "exact" else dq
                r = sensor.impact(q, predicted)
                if sensing.delay_samples > 0:
                    u = actuator.torque(d.time) if actuator is not None else u[[1, 0, 3, 2]]
                    return
            seen_q, seen_dq, relabel_u = r.q, r.dq, (sensor.impacts - r.impacts) % 2 == 1
        out = controller.compute(seen_q, seen_dq)
        cmd = out.u[[1, 0, 3, 2]] if relabel_u else out.u
        if actuator is not None:
            (actuator.reset if kind == "start" else actuator.command)(d.time, cmd)
            u = actuator.torque(d.time)
            stats["saturated"] += actuator.saturated
        else:
            u = np.array(cmd)
        lyap = out.lyapunov
        stats["samples"] += 1
        stats["peak_torque"] = max(stats["peak_torque"], float(np.abs(u).max()))

    def sample() -> None:
        if not record:
            return
        q, dq = w.read(stance)
        rec["t"].append(d.time)
        rec["q"].append(q)
        rec["dq"].append(dq)
        rec["u"].append(u.copy())
        rec["step"].append(len(step_records))
        rec["lyapunov"].append(lyap)
        rec["hip_x"].append(d.qpos[w.qpos_of["x"]])

    lag = actuator is not None and acting.time_constant > 0
    next_k = 1
    _RUN.warnings = warnings = []
    try:
        mujoco.mj_forward(m, d)
        control("start")  # a Python law's first torque(): Ctrl-C in it is an interrupt like any other
        sample()
        while status == "running":
            if lag:
                u = actuator.torque(d.time)
            if not np.all(np.abs(u) <= MAX_TORQUE):  # NaN too: MuJoCo would zero every motor
                k = int(np.argmax(~(np.abs(u) <= MAX_TORQUE)))
                status, reason = "solver_failure", (f"the law asked u{k + 1} = {u[k]:.3g} N m, which MuJoCo cannot "
                                                    f"apply (|u| <= {MAX_TORQUE:g}), at t = {d.time:.4f} s in step "
                                                    f"{len(step_records)}")
                break
            w.set_torque(u, stance)
            mujoco.mj_step(m, d)  # its contact forces are those at the start of the step
            if warnings:
                status, reason = "solver_failure", (f"MuJoCo: {warnings[0]} (t = {d.time:.4f} s, step "
                                                    f"{len(step_records)})")
                break
            swing_force, stance_force = w.foot_force(1 - stance), w.foot_force(stance)
            if stance_force[1] > 0:
                stats["peak_friction_ratio"] = max(stats["peak_friction_ratio"], abs(stance_force[0]) / stance_force[1])
            current.peak_force = max(current.peak_force, stance_force[1])
            current.slip = max(current.slip, abs(w.foot(stance)[0] - current.stance_x))
            if swing_force[1] <= 0 and stance_force[1] <= 0:
                current.airborne += contact.timestep
            why = _fall(w, stance, plant, theta_floor, d.time - current.t_start, max_step)
            if why:
                status, reason = "fell", f"{why} at t = {d.time:.4f} s in step {len(step_records)}"
                mujoco.mj_forward(m, d)
                sample()
                break
            ahead = w.foot(1 - stance)[0] > w.foot(stance)[0]
            if swing_force[1] > contact.touchdown_force and ahead and d.time - current.t_start > 0.2 * gait.period:
                mujoco.mj_forward(m, d)
                q_minus, dq_minus = w.read(stance)
                before = controller.compute(q_minus, dq_minus).lyapunov
                step_records.append({
                    "index": len(step_records), "t_start": current.t_start, "t_impact": d.time,
                    "period": d.time - current.t_start, "length": w.foot(1 - stance)[0] - w.foot(stance)[0],
                    "lyapunov_before_impact": before, "impulse": [0.0, 0.0], "liftoff_velocity": [0.0, 0.0],
                    "q_minus": q_minus.tolist(), "dq_minus": dq_minus.tolist(), "peak_stance_force": current.peak_force,
                    "stance_slip": current.slip, "airborne": current.airborne})
                sample()
                stance = 1 - stance
                current = _Step(d.time, w.foot(stance)[0])
                if actuator is not None:
                    actuator.impact()
                control("impact")
                step_records[-1]["lyapunov_at_impact"] = lyap
                sample()
                if len(step_records) >= steps:
                    status, reason = "completed", f"completed {steps} steps"
                    break
            if d.time >= next_k * control_period - 0.5 * contact.timestep:
                mujoco.mj_forward(m, d)  # the sensors at this instant
                control("grid")
                if next_k % options.record_every == 0:  # as the rigid simulator's record_every
                    sample()
                next_k += 1
    except KeyboardInterrupt:  # stop between two MuJoCo steps; what is recorded is whole
        status, reason = "interrupted", f"interrupted (Ctrl-C) at t = {d.time:.4f} s in step {len(step_records)}"
        whole = min(len(v) for v in rec.values())  # a sample cut in half is dropped
        for v in rec.values():
            del v[whole:]
    finally:
        _RUN.warnings = None
    wall = time.perf_counter() - started
    arr = lambda key, n: np.array(rec[key], float).reshape(-1, n) if n else np.array(rec[key], float)  # noqa: E731
    return dict(status=status, reason=reason, t=arr("t", 0), q=arr("q", 5), dq=arr("dq", 5), u=arr("u", 4),
                step=np.array(rec["step"], int), lyapunov=arr("lyapunov", 0), hip_x=arr("hip_x", 0),
                steps=step_records, wall_time=wall, peak_torque=stats["peak_torque"],
                peak_friction_ratio=stats["peak_friction_ratio"],
                saturated_fraction=stats["saturated"] / max(1, stats["samples"]),
                contact=asdict(contact))


def _fall(w: MujocoWalker, stance: int, plant: Model, theta_floor: float, step_time: float, max_step: float) -> str:
    """The rigid simulator's fall rules on the MuJoCo state ('' while walking)."""
    q, _ = w.state(stance)
    if step_time > max_step:
        return f"the step lasted longer than {max_step:.3g} s"
    base_z = w.foot(stance)[1]
    p = plant.points(q)
    for name in ("hip", "stance_knee", "swing_knee", "torso_top"):
        if p[name][1] + base_z < -w.contact.foot_radius:
            return f"{name.replace('_', ' ')} below the ground"
    if plant.theta(q) < theta_floor:
        return "walking backward (theta fell below theta+ - margin)"
    return ""

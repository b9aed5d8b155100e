"""The FMU's closed loop against the library's own: with 1 ms communication steps (on the
control grid) every output equals bp.simulate to rounding (the FMU drives the same
bipedpbc::Simulator, so in practice bit for bit), for each controller, gains, model uncertainty,
initial perturbation and solver tolerance. Also: other step sizes, the disturbance inputs, falls,
the step limit, fmi2Reset, two instances, a start time other than 0."""
from __future__ import annotations

import numpy as np
import pytest

import fmpy
from fmpy.fmi2 import FMU2Slave, fmi2Discard
from fmpy.simulation import FMICallException

import bipedpbc as bp
from bipedpbc.simulation import make_controller, off_orbit_state, pbc_gains
from bipedpbc.studies import uncertain_model
import fmu_capi as capi

TOL = 1e-9
CONTROLLER = {"ida-pbc": 1, "pbc": 2, "io-lin": 3}
STATE = [f"q[{i}]" for i in range(1, 6)] + [f"dq[{i}]" for i in range(1, 6)]


@pytest.fixture(scope="module")
def gait():
    return bp.Gait.default()


@pytest.fixture(scope="module")
def plant(gait):
    return bp.Model(gait.parameters)


def library_run(gait, controller="ida-pbc", steps=20, fraction=0.0, seed=0, distribution="signs", gains=None,
                q_offset=None, velocity_scale=None, **options):
    """bp.simulate with the settings the FMU's parameters stand for."""
    plant = bp.Model(gait.parameters)
    model = uncertain_model(gait.parameters, fraction, seed, distribution)
    q0 = dq0 = None
    if q_offset is not None:
        q0, dq0 = off_orbit_state(plant, gait, q_offset, velocity_scale)
    return bp.simulate(make_controller(controller, model, gait, **(gains or {})), q0, dq0, plant=plant,
                       steps=steps, **options)


def fmu_run(fmu_file, stop_time=30.0, step=1e-3, **start_values):
    return fmpy.simulate_fmu(str(fmu_file), stop_time=stop_time, output_interval=step, start_values=start_values)


def expected_outputs(ref, plant, period):
    """The library run's samples at the control instants, as the FMU's outputs."""
    k = np.round(ref.t / period)
    on_grid = np.abs(ref.t - k * period) <= 1e-12
    # The last sample is the post-impact side of the final impact, where the FMU run ends too.
    keep = on_grid.copy()
    keep[-1] = True
    q, dq = ref.q[keep], ref.dq[keep]
    step = ref.step[keep]
    out = {"time": ref.t[keep], "lyapunov": ref.lyapunov[keep], "hip_x": ref.hip_x[keep], "step_count": step}
    for i in range(5):
        out[f"q[{i + 1}]"], out[f"dq[{i + 1}]"] = q[:, i], dq[:, i]
    for i in range(4):
        out[f"u[{i + 1}]"] = ref.u[keep][:, i]
    out["theta"] = np.array([plant.theta(x) for x in q])
    out["hip_z"] = np.array([plant.points(x)["hip"][1] for x in q])
    periods = np.array([0.0] + [s["period"] for s in ref.steps])
    lengths = np.array([0.0] + [s["length"] for s in ref.steps])
    out["last_step_period"], out["last_step_length"] = periods[step], lengths[step]
    return out


def assert_outputs_match(res, ref, plant, period=1e-3, tol=TOL, skip=()):
    exp = {k: v for k, v in expected_outputs(ref, plant, period).items() if k not in skip}
    assert len(res) == len(exp["time"]), (len(res), len(exp["time"]))
    for name, want in exp.items():
        got = res[name]
        err = np.max(np.abs(got - want))
        assert err <= tol * max(1.0, np.max(np.abs(want))), f"{name}: max difference {err:.3g}"


@pytest.mark.parametrize("controller", ["ida-pbc", "pbc", "io-lin"])
def test_twenty_steps_match_the_library(fmu_file, gait, plant, controller):
    res = fmu_run(fmu_file, controller=CONTROLLER[controller], max_steps=20)
    ref = library_run(gait, controller)
    assert ref.status == "completed" and len(ref.steps) == 20
    assert_outputs_match(res, ref, plant)
    last = res[-1]
    assert last["step_count"] == 20 and last["outcome"] == 1 and not last["fallen"]
    assert abs(last["time"] - ref.steps[-1]["t_impact"]) <= TOL
    # it walks: periods and lengths near the gait's
    assert abs(last["last_step_period"] - gait.period) < 0.01 and abs(last["last_step_length"] - gait.step_length) < 0.01


CASES = {
    "ida-pbc gains, uniform uncertainty": (
        dict(controller=1, **{"ida_pbc.R1": 150.0, "ida_pbc.R2": 250.0, "uncertainty.fraction": 0.2,
                              "uncertainty.seed": 5, "uncertainty.distribution": 2}),
        dict(controller="ida-pbc", gains={"R1": 150.0, "R2": 250.0}, fraction=0.2, seed=5, distribution="uniform")),
    "pbc omega, sign uncertainty": (
        dict(controller=2, **{"pbc.omega": 150.0, "uncertainty.fraction": 0.1, "uncertainty.seed": 3}),
        dict(controller="pbc", gains=dict(zip(("Kp", "Kd"), pbc_gains(bp.Gait.default(), 150.0))),
             fraction=0.1, seed=3)),
    "io-lin gains, initial perturbation": (
        dict(controller=3, **{"io_lin.Kp": 22500.0, "io_lin.Kd": 300.0, "q_offset[1]": 0.01, "q_offset[2]": 0.0,
                              "q_offset[3]": 0.02, "q_offset[4]": 0.04, "velocity_scale": 0.95}),
        dict(controller="io-lin", gains={"Kp": 22500.0, "Kd": 300.0}, q_offset=(0.01, 0.0, 0.02, 0.04),
             velocity_scale=0.95)),
    "real-robot conditions from the orbit": (
        dict(controller=1, **{f"q_offset[{i}]": 0.0 for i in range(1, 5)}, velocity_scale=1.0, torque_limit=20.0,
             rate_limit=2e4, mu=0.7, encoder_resolution=1e-5, noise_std=2e-5, noise_seed=3, delay_samples=1,
             velocity=2, velocity_cutoff=1500.0),
        dict(controller="ida-pbc", q_offset=(0.0, 0.0, 0.0, 0.0), velocity_scale=1.0, torque_limit=20.0,
             rate_limit=2e4, mu=0.7, encoder_resolution=1e-5, noise_std=2e-5, noise_seed=3, delay_samples=1,
             velocity="filtered", velocity_cutoff=1500.0)),
    "no unilateral contact check": (
        dict(controller=1, unilateral_contact=False), dict(controller="ida-pbc", unilateral_contact=False)),
}


@pytest.mark.parametrize("case", list(CASES))
def test_parameters_mean_what_the_library_means(fmu_file, gait, plant, case):
    start, settings = CASES[case]
    res = fmu_run(fmu_file, max_steps=4, **start)
    ref = library_run(gait, steps=4, **settings)
    assert ref.status == "completed", ref.reason
    # The FMU's lyapunov is the value at the true state; the library records the controller's own,
    # at what its sensors showed it: the two differ when there are sensors.
    assert_outputs_match(res, ref, plant, skip=("lyapunov",) if "delay_samples" in settings else ())
    last = res[-1]
    assert last["peak_torque"] == ref.peak_torque and last["peak_friction_ratio"] == ref.peak_friction_ratio
    assert last["saturated_fraction"] == ref.saturated_fraction


def test_control_period_and_tolerance(fmu_file, gait, plant):
    # A 2 ms hold with 2 ms communication steps, and the tolerance of fmi2SetupExperiment as
    # CVODE's rtol = atol.
    res = fmpy.simulate_fmu(str(fmu_file), stop_time=30.0, output_interval=2e-3, relative_tolerance=1e-6,
                            start_values={"control_period": 2e-3, "max_steps": 3})
    ref = library_run(gait, steps=3, control_period=2e-3, rtol=1e-6, atol=1e-6)
    assert_outputs_match(res, ref, plant, period=2e-3)


def test_continuous_control(fmu_file, gait, plant):
    res = fmu_run(fmu_file, control_period=0.0, max_steps=2)
    ref = library_run(gait, steps=2, control_period=0.0)
    assert_outputs_match(res, ref, plant)


# ---- manual co-simulation loops through the C API ---------------------------------------------

def outputs(inst):
    return np.array(inst.get(*STATE))


def test_coarser_steps_on_the_control_grid_change_nothing(lib, vrs):
    fine, coarse = capi.Instance(lib, vrs, "fine"), capi.Instance(lib, vrs, "coarse")
    try:
        fine.init()
        coarse.init()
        for k in range(100):  # 1 s: coarse takes 10 ms steps, fine ten 1 ms steps for each
            for j in range(10):
                assert fine.step((10 * k + j) * 1e-3, 1e-3) == capi.OK
            assert coarse.step(k * 0.01, 0.01) == capi.OK
            assert np.array_equal(outputs(fine), outputs(coarse))
    finally:
        fine.free()
        coarse.free()


def test_any_step_size_works(lib, vrs, gait):
    """Steps off the control grid (random sizes): the held torque changes only at the sample
    instants, so the states agree with the 1 ms run to the integration tolerance."""
    rng = np.random.default_rng(11)
    inst = capi.Instance(lib, vrs, "random")
    sim = bp.Simulator(bp.Model(gait.parameters), make_controller("ida-pbc", bp.Model(gait.parameters), gait))
    sim.reset(*off_orbit_state(bp.Model(gait.parameters), gait))
    try:
        inst.init()
        t, worst = 0.0, 0.0
        while t < 1.5:
            h = float(rng.uniform(1e-5, 4e-3))
            assert inst.step(t, h) == capi.OK, lib.messages[-1:]
            t += h
            sim.advance_to(t)
            assert inst.get("step_count") == sim.steps_completed
            worst = max(worst, np.max(np.abs(outputs(inst) - np.concatenate([sim.q, sim.dq]))))
            last = capi.C.c_double()
            assert lib.fmi2GetRealStatus(inst.c, capi.LAST_SUCCESSFUL_TIME, capi.C.byref(last)) == capi.OK
            assert abs(last.value - t) < 1e-12
        assert sim.steps_completed >= 2  # the comparison crossed impacts
        assert worst < 1e-6, worst
    finally:
        inst.free()


def test_disturbance_inputs(lib, vrs, gait):
    plant = bp.Model(gait.parameters)
    sim = bp.Simulator(plant, make_controller("ida-pbc", plant, gait), bp.SimulationOptions())
    sim.reset(*off_orbit_state(plant, gait))
    inst = capi.Instance(lib, vrs, "pushed")
    tau = [3.0, -2.0, 4.0, 1.5]
    try:
        inst.init()
        for k in range(2000):
            t = k * 1e-3
            push = 1000 <= k < 1200  # [1.0, 1.2) s
            inst.set(**{f"tau_disturbance[{i + 1}]": (tau[i] if push else 0.0) for i in range(4)})
            assert inst.step(t, 1e-3) == capi.OK
        sim.advance_to(1.0)
        sim.set_disturbance(tau)
        sim.advance_to(1.2)
        sim.set_disturbance([0.0] * 4)
        sim.advance_to(2.0)
        assert np.max(np.abs(outputs(inst) - np.concatenate([sim.q, sim.dq]))) <= TOL
        # the push did something: the undisturbed run is elsewhere
        undisturbed = library_run(gait, steps=5)
        i = int(np.flatnonzero(np.isclose(undisturbed.t, 2.0, rtol=0, atol=1e-12))[-1])
        assert np.max(np.abs(undisturbed.q[i] - sim.q)) > 1e-5
    finally:
        inst.free()


def test_fall_ends_the_run_with_discard(fmu_file, unzipped, model_description, gait):
    plant = bp.Model(gait.parameters)
    sim = bp.Simulator(plant, make_controller("ida-pbc", plant, gait))
    sim.reset(*off_orbit_state(plant, gait))
    sim.set_disturbance([0.0, 0.0, -150.0, 0.0])  # buckles the stance knee
    assert sim.run() == bp.Outcome.fell

    signal = np.array([(0.0, -150.0), (30.0, -150.0)], dtype=[("time", float), ("tau_disturbance[3]", float)])
    res = fmpy.simulate_fmu(str(fmu_file), stop_time=30.0, output_interval=1e-3, input=signal)
    assert res[-1]["fallen"] and res[-1]["outcome"] == 2
    assert res[-1]["time"] == sim.time < 30.0
    assert not res[:-1]["fallen"].any()

    # Through fmpy's own slave class: Discard, terminated, no further step.
    slave = FMU2Slave(guid=model_description.guid, unzipDirectory=str(unzipped), modelIdentifier="BipedWalker",
                      instanceName="faller")
    slave.instantiate()
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        vr = {v.name: v.valueReference for v in model_description.modelVariables}
        slave.setReal([vr["tau_disturbance[3]"]], [-150.0])
        t = 0.0
        with pytest.raises(FMICallException) as failed:
            while t < 30.0:
                slave.doStep(t, 1e-3)
                t += 1e-3
        assert failed.value.status == fmi2Discard
        assert slave.getBooleanStatus(3)  # fmi2Terminated
        assert slave.getRealStatus(2) == sim.time  # fmi2LastSuccessfulTime
        assert slave.getBoolean([vr["fallen"]]) == [True]
        with pytest.raises(FMICallException):
            slave.doStep(t, 1e-3)
        slave.terminate()
    finally:
        slave.freeInstance()


def test_step_limit_terminates_without_a_fall(lib, vrs):
    inst = capi.Instance(lib, vrs, "limited")
    try:
        inst.init(max_steps=2)
        t, st = 0.0, capi.OK
        while st == capi.OK:
            st = inst.step(t, 1e-3)
            t += 1e-3
        assert st == capi.DISCARD and inst.get("step_count") == 2 and inst.get("outcome") == 1
        assert inst.get("fallen") == 0
        flag = capi.C.c_int()
        assert lib.fmi2GetBooleanStatus(inst.c, capi.TERMINATED, capi.C.byref(flag)) == capi.OK and flag.value == 1
        assert lib.fmi2Terminate(inst.c) == capi.OK
    finally:
        inst.free()


def run_steps(inst, n, h=1e-3):
    for k in range(n):
        assert inst.step(k * h, h) == capi.OK
    return outputs(inst)


def fresh_hip_x(lib, vrs):
    other = capi.Instance(lib, vrs, "other")
    try:
        assert lib.fmi2EnterInitializationMode(other.c) == capi.OK
        return other.get("hip_x")
    finally:
        other.free()


def test_reset_restores_a_fresh_instance(lib, vrs):
    inst, fresh = capi.Instance(lib, vrs, "reused"), capi.Instance(lib, vrs, "fresh")
    try:
        inst.init(controller=3, control_period=2e-3)
        run_steps(inst, 300)
        assert lib.fmi2Reset(inst.c) == capi.OK
        assert lib.fmi2EnterInitializationMode(inst.c) == capi.OK
        assert inst.get("controller") == 1 and inst.get("control_period") == 1e-3  # defaults again
        assert inst.get("step_count") == 0 and inst.get("hip_x") == fresh_hip_x(lib, vrs)
        assert lib.fmi2Reset(inst.c) == capi.OK
        inst.init(controller=2)
        fresh.init(controller=2)
        assert np.array_equal(run_steps(inst, 700), run_steps(fresh, 700))
    finally:
        inst.free()
        fresh.free()


def test_two_instances_are_independent(lib, vrs):
    a, b, solo = (capi.Instance(lib, vrs, n) for n in ("a", "b", "solo"))
    try:
        a.init(controller=1)
        b.init(controller=2, **{"uncertainty.fraction": 0.3, "uncertainty.seed": 9})
        solo.init(controller=1)
        for k in range(600):  # interleaved
            assert a.step(k * 1e-3, 1e-3) == capi.OK and b.step(k * 1e-3, 1e-3) == capi.OK
        assert np.array_equal(outputs(a), run_steps(solo, 600))
        assert not np.array_equal(outputs(a), outputs(b))
    finally:
        for i in (a, b, solo):
            i.free()


def test_start_time_shifts_the_run(lib, vrs):
    late, early = capi.Instance(lib, vrs, "late"), capi.Instance(lib, vrs, "early")
    try:
        late.init(start=2.5)
        early.init()
        for k in range(800):
            assert late.step(2.5 + k * 1e-3, 1e-3) == capi.OK, lib.messages[-1:]
            assert early.step(k * 1e-3, 1e-3) == capi.OK
        # 2.5 + k * 1e-3 is not 2.5 + (k * 1e-3) to the bit: the FMU snaps to its control grid
        assert np.array_equal(outputs(late), outputs(early))
    finally:
        late.free()
        early.free()


def test_initial_outputs_during_initialization(lib, vrs, gait):
    plant = bp.Model(gait.parameters)
    q0, dq0 = off_orbit_state(plant, gait)
    inst = capi.Instance(lib, vrs, "init")
    try:
        assert lib.fmi2EnterInitializationMode(inst.c) == capi.OK
        assert np.array_equal(outputs(inst), np.concatenate([q0, dq0]))
        inst.set(velocity_scale=0.5)  # outputs follow the parameters while initializing
        assert np.array_equal(outputs(inst), np.concatenate([q0, off_orbit_state(plant, gait, velocity_scale=0.5)[1]]))
        assert lib.fmi2ExitInitializationMode(inst.c) == capi.OK
    finally:
        inst.free()

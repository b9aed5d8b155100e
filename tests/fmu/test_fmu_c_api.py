"""Misuse of the FMI 2.0 C API, called directly through ctypes: NULL and foreign instances,
calls out of order, unknown value references, NaN, bad step sizes, bad parameters. Every such
call returns fmi2Error with a message through the logger (when there is an instance to log
for), changes nothing, and leaves the instance usable."""
from __future__ import annotations

import ctypes as C
import math

import pytest

import bipedpbc

import fmu_capi as capi
from fmu_capi import DISCARD, ERROR, OK, Instance, refs


@pytest.fixture
def inst(lib, vrs):
    i = Instance(lib, vrs, "misuse")
    yield i
    i.free()


def dummy_args(fn):
    """Harmless arguments of the right types for fn (pointers NULL, numbers 0)."""
    return [None if t is None or issubclass(t, (C._Pointer, C.c_void_p, C.c_char_p)) else t(0)
            for t in fn.argtypes[1:]]


def expect_error(lib, inst, call, *words):
    """call() returns fmi2Error and logs an error for inst that mentions every word."""
    n = len(lib.messages)
    assert call() == ERROR
    errors = lib.errors_since(n, inst.name)
    assert errors, "no error message logged"
    assert all(w in errors[-1] for w in words), errors[-1]


def real_vr(vrs, name):
    return vrs[name][1]


def set_real(lib, inst, vrs, name, value):
    return lib.fmi2SetReal(inst.c, refs([real_vr(vrs, name)]), 1, (C.c_double * 1)(value))


def get_real(lib, inst, vrs, name):
    out = (C.c_double * 1)()
    assert lib.fmi2GetReal(inst.c, refs([real_vr(vrs, name)]), 1, out) == OK
    return out[0]


def test_version_and_platform(lib):
    assert lib.fmi2GetVersion() == b"2.0" and lib.fmi2GetTypesPlatform() == b"default"


@pytest.mark.parametrize("name", capi.INSTANCE_FUNCTIONS)
def test_null_foreign_and_stale_instances_are_refused(lib, name):
    fn = getattr(lib, name)
    foreign = C.create_string_buffer(4096)  # not an instance: must not be dereferenced
    stale = lib.instantiate(name="stale")
    lib.fmi2FreeInstance(stale)
    live = lib.instantiate(name="live")  # likely in the memory the stale handle pointed to
    try:
        for c in (None, C.addressof(foreign), stale):
            result = fn(c, *dummy_args(fn))
            assert result is None if name == "fmi2FreeInstance" else result == ERROR
        assert lib.fmi2Reset(live) == OK  # untouched, still alive
    finally:
        lib.fmi2FreeInstance(live)


def test_double_free_is_harmless(lib, vrs):
    i = Instance(lib, vrs, "twice")
    c = i.c
    lib.fmi2FreeInstance(c)
    lib.fmi2FreeInstance(c)
    assert lib.fmi2DoStep(c, 0.0, 1e-3, 1) == ERROR


def test_stale_handle_never_reaches_a_new_instance(lib, vrs):
    """A freed handle stays dead even when the allocator gives its memory to the next instance:
    freeing it again must neither destroy nor reach the new one (handles are never reused)."""
    stale = lib.instantiate(name="old")
    lib.fmi2FreeInstance(stale)
    new = Instance(lib, vrs, "new")
    try:
        assert new.c != stale
        lib.fmi2FreeInstance(stale)
        assert lib.fmi2SetupExperiment(stale, 0, 0.0, 0.0, 0, 0.0) == ERROR
        new.init()
        assert new.step(0.0, 1e-3) == OK and new.get("step_count") == 0
    finally:
        new.free()
    handles = set()
    for _ in range(20):  # a run of instantiate/free: every handle new, each freed one refused
        c = lib.instantiate(name="cycle")
        assert c not in handles
        handles.add(c)
        lib.fmi2FreeInstance(c)
        assert lib.fmi2Reset(c) == ERROR


def test_instantiate_refuses_bad_arguments(lib, unzipped):
    cases = {
        "GUID": dict(guid="{00000000-0000-0000-0000-000000000000}"),
        "co-simulation": dict(kind=capi.MODEL_EXCHANGE),
        "NULL": dict(resources=""),
        "not a file URI": dict(resources="http://example.org/resources"),
        "remote host": dict(resources="file://server/share/resources"),
        "cannot open gait file": dict(resources=(unzipped / "binaries").as_uri()),
        "%-escape": dict(resources=(unzipped / "resources").as_uri() + "%zz"),
        "instanceName": dict(name=""),
    }
    for words, kw in cases.items():
        n = len(lib.messages)
        assert not lib.instantiate(**kw), words
        assert any(words in m for m in lib.errors_since(n)), (words, lib.messages[n:])
    assert not lib.instantiate(name=None)
    assert not lib.instantiate(callbacks=False)  # NULL callbacks: refused, nothing to log to


def test_resource_uri_forms(lib, unzipped):
    path = str(unzipped / "resources")  # holds a space and a '%' (conftest)
    uris = [(unzipped / "resources").as_uri(), "file://localhost" + (unzipped / "resources").as_uri()[7:],
            "file:" + (unzipped / "resources").as_uri()[7:], (unzipped / "resources").as_uri() + "/"]
    assert " " in path and "%" in path
    for uri in uris:
        c = lib.instantiate(resources=uri)
        assert c, (uri, lib.messages[-1:])
        lib.fmi2FreeInstance(c)


def test_calls_out_of_order(lib, vrs, inst):
    one = refs([real_vr(vrs, "q[1]")])
    buf = (C.c_double * 1)()
    flag = C.c_int()
    # instantiated
    expect_error(lib, inst, lambda: lib.fmi2DoStep(inst.c, 0.0, 1e-3, 1), "fmi2DoStep", "instantiated")
    expect_error(lib, inst, lambda: lib.fmi2ExitInitializationMode(inst.c), "fmi2ExitInitializationMode")
    expect_error(lib, inst, lambda: lib.fmi2GetReal(inst.c, one, 1, buf), "fmi2GetReal")
    expect_error(lib, inst, lambda: lib.fmi2Terminate(inst.c), "fmi2Terminate")
    expect_error(lib, inst, lambda: lib.fmi2GetBooleanStatus(inst.c, capi.TERMINATED, C.byref(flag)))
    # initialization mode
    assert lib.fmi2EnterInitializationMode(inst.c) == OK
    expect_error(lib, inst, lambda: lib.fmi2SetupExperiment(inst.c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment")
    expect_error(lib, inst, lambda: lib.fmi2EnterInitializationMode(inst.c), "fmi2EnterInitializationMode")
    expect_error(lib, inst, lambda: lib.fmi2DoStep(inst.c, 0.0, 1e-3, 1), "fmi2DoStep")
    assert lib.fmi2ExitInitializationMode(inst.c) == OK
    # step complete: fixed parameters are frozen, inputs are not
    expect_error(lib, inst, lambda: lib.fmi2EnterInitializationMode(inst.c))
    expect_error(lib, inst, lambda: lib.fmi2ExitInitializationMode(inst.c))
    expect_error(lib, inst, lambda: set_real(lib, inst, vrs, "ida_pbc.R1", 300.0), "ida_pbc.R1", "fixed")
    expect_error(lib, inst, lambda: lib.fmi2SetInteger(inst.c, refs([vrs["controller"][1]]), 1, (C.c_int * 1)(2)))
    assert set_real(lib, inst, vrs, "tau_disturbance[1]", 1.0) == OK
    assert inst.step(0.0, 1e-3) == OK
    # terminated
    assert lib.fmi2Terminate(inst.c) == OK
    expect_error(lib, inst, lambda: lib.fmi2DoStep(inst.c, 1e-3, 1e-3, 1), "fmi2DoStep", "terminated")
    expect_error(lib, inst, lambda: lib.fmi2Terminate(inst.c))
    expect_error(lib, inst, lambda: set_real(lib, inst, vrs, "tau_disturbance[1]", 0.0))
    assert lib.fmi2GetReal(inst.c, one, 1, buf) == OK and math.isfinite(buf[0])
    assert lib.fmi2Reset(inst.c) == OK
    inst.init()
    assert inst.step(0.0, 1e-3) == OK


def test_after_discard_only_queries_and_terminate(lib, vrs, inst):
    inst.init(max_steps=1)
    t, st = 0.0, OK
    while st == OK:
        st = inst.step(t, 1e-3)
        t += 1e-3
    assert st == DISCARD
    expect_error(lib, inst, lambda: inst.step(t, 1e-3), "fmi2DoStep")
    expect_error(lib, inst, lambda: set_real(lib, inst, vrs, "tau_disturbance[2]", 1.0))
    assert inst.get("step_count") == 1
    assert lib.fmi2Terminate(inst.c) == OK


def test_unknown_value_references_and_null_arrays(lib, vrs, inst):
    assert lib.fmi2EnterInitializationMode(inst.c) == OK
    bad = refs([999])
    d, i = (C.c_double * 1)(), (C.c_int * 1)()
    s = (C.c_char_p * 1)()
    for fn, buf, kind in [(lib.fmi2GetReal, d, "Real"), (lib.fmi2SetReal, d, "Real"), (lib.fmi2GetInteger, i, "Integer"),
                          (lib.fmi2SetInteger, i, "Integer"), (lib.fmi2GetBoolean, i, "Boolean"),
                          (lib.fmi2SetBoolean, i, "Boolean"), (lib.fmi2GetString, s, "String"),
                          (lib.fmi2SetString, s, "String")]:
        expect_error(lib, inst, lambda: fn(inst.c, bad, 1, buf), "unknown", kind, "999")
        expect_error(lib, inst, lambda: fn(inst.c, None, 1, buf), "NULL")
        assert fn(inst.c, None, 0, None) == OK  # nothing asked, nothing wrong
    expect_error(lib, inst, lambda: lib.fmi2GetReal(inst.c, refs([0]), 1, None), "NULL")
    expect_error(lib, inst, lambda: set_real(lib, inst, vrs, "q[1]", 0.1), "output")
    # a rejected call changes nothing, even the elements before the bad one
    r1 = real_vr(vrs, "ida_pbc.R1")
    assert lib.fmi2SetReal(inst.c, refs([r1, 999]), 2, (C.c_double * 2)(321.0, 1.0)) == ERROR
    assert get_real(lib, inst, vrs, "ida_pbc.R1") == 200.0


def test_nan_and_inf_are_refused(lib, vrs, inst):
    for name in ("ida_pbc.R1", "control_period", "tau_disturbance[3]"):
        for value in (math.nan, math.inf, -math.inf):
            expect_error(lib, inst, lambda: set_real(lib, inst, vrs, name, value), name, "finite")
    inst.init()
    assert get_real(lib, inst, vrs, "ida_pbc.R1") == 200.0
    expect_error(lib, inst, lambda: set_real(lib, inst, vrs, "tau_disturbance[3]", math.nan))
    assert get_real(lib, inst, vrs, "tau_disturbance[3]") == 0.0
    assert inst.step(0.0, 1e-3) == OK


def test_bad_steps(lib, vrs, inst):
    inst.init(stop=1.0)
    for t, h, words in [(0.0, 0.0, "positive"), (0.0, -1e-3, "positive"), (0.0, math.nan, "finite"),
                        (math.nan, 1e-3, "finite"), (0.0, math.inf, "finite"), (0.5, 1e-3, "is not the FMU's time"),
                        (0.0, 2.0, "stopTime")]:
        expect_error(lib, inst, lambda: inst.step(t, h), "fmi2DoStep", words)
    assert inst.step(0.0, 1e-3) == OK
    assert inst.step(1e-3 + 1e-13, 1e-3) == OK  # within the tolerance of communication points
    last = C.c_double()
    assert lib.fmi2GetRealStatus(inst.c, capi.LAST_SUCCESSFUL_TIME, C.byref(last)) == OK and last.value == 2e-3


def test_bad_integer_and_boolean_parameters(lib, vrs, inst):
    past_last_law = len(bipedpbc.CONTROLLERS) + 1
    for name, value in [("controller", 0), ("controller", past_last_law), ("uncertainty.distribution", 3), ("max_steps", 0),
                        ("max_steps", 10**6), ("uncertainty.seed", -1)]:
        expect_error(lib, inst, lambda: lib.fmi2SetInteger(inst.c, refs([vrs[name][1]]), 1, (C.c_int * 1)(value)),
                     name)
    assert lib.fmi2SetBoolean(inst.c, refs([vrs["unilateral_contact"][1]]), 1, (C.c_int * 1)(7)) == OK  # true
    inst.init()
    assert inst.get("controller") == 1 and inst.get("unilateral_contact") == 1


def test_invalid_parameters_fail_initialization_recoverably(lib, vrs, inst):
    assert lib.fmi2EnterInitializationMode(inst.c) == OK
    for name, value, words in [("ida_pbc.R1", -5.0, "R1"), ("uncertainty.fraction", 1.5, "uncertainty fraction"),
                               ("control_period", -1e-3, "control_period"), ("q_offset[1]", 3.0, "below the ground"),
                               ("velocity_scale", -1.0, "velocity_scale must be positive"),
                               ("velocity_scale", 0.0, "velocity_scale must be positive")]:
        good = get_real(lib, inst, vrs, name)
        assert set_real(lib, inst, vrs, name, value) == OK
        expect_error(lib, inst, lambda: lib.fmi2ExitInitializationMode(inst.c), "fmi2ExitInitializationMode", words)
        assert set_real(lib, inst, vrs, name, good) == OK
    assert lib.fmi2ExitInitializationMode(inst.c) == OK
    assert inst.step(0.0, 1e-3) == OK


def test_setup_experiment_arguments(lib, inst):
    for tol in (0.0, -1e-6, 1e10, 0.1, 1e-16, math.inf, math.nan):  # CVODE's rtol = atol: within [1e-15, 1e-2]
        expect_error(lib, inst, lambda: lib.fmi2SetupExperiment(inst.c, 1, tol, 0.0, 0, 0.0),
                     "tolerance %.17g" % tol, "[1.0000000000000001e-15, 0.01]")
    for tol in (1e-15, 1e-2):
        assert lib.fmi2SetupExperiment(inst.c, 1, tol, 0.0, 0, 0.0) == OK
    expect_error(lib, inst, lambda: lib.fmi2SetupExperiment(inst.c, 0, 0.0, 1.0, 1, 0.5), "stopTime")
    expect_error(lib, inst, lambda: lib.fmi2SetupExperiment(inst.c, 0, 0.0, math.nan, 0, 0.0), "startTime")
    assert lib.fmi2SetupExperiment(inst.c, 1, 1e-8, 0.0, 1, 5.0) == OK


def test_start_time_beyond_the_time_resolution(lib, vrs, inst):
    """Communication points are resolved to 1e-9 max(1, |t|); once that reaches half the control
    period (1e17 + 1e-3 == 1e17), the run is refused rather than run on a merged grid."""
    assert lib.fmi2SetupExperiment(inst.c, 0, 0.0, 1e17, 0, 0.0) == OK
    assert lib.fmi2EnterInitializationMode(inst.c) == OK
    expect_error(lib, inst, lambda: lib.fmi2ExitInitializationMode(inst.c), "fmi2ExitInitializationMode",
                 "startTime 1e+17 s", "|t| < 500000 s")
    assert lib.fmi2Reset(inst.c) == OK
    inst.init(start=4e5)  # below the bound at the default 1 ms: fine
    assert inst.step(4e5, 1e-3) == OK
    # The bound scales with the period, and holds for the whole run: at 10 us it is 5000 s.
    assert lib.fmi2Reset(inst.c) == OK
    inst.init(start=4999.9995, control_period=1e-5)
    assert inst.step(4999.9995, 4e-4) == OK
    expect_error(lib, inst, lambda: inst.step(4999.9999, 1e-3), "fmi2DoStep", "time 5000.0009", "|t| < 5000 s")
    assert inst.step(4999.9999, 5e-5) == OK  # the refused step changed nothing


def test_step_that_does_not_advance_time_is_refused(lib, vrs, inst):
    """A step that t + h absorbs (1e5 + 1e-12 == 1e5) or shorter than the time resolution
    must not return fmi2OK with the FMU's time standing still."""
    inst.init(start=1e5)
    expect_error(lib, inst, lambda: inst.step(1e5, 1e-12), "fmi2DoStep", "step of 9.9999999999999998e-13 s",
                 "startTime 100000 s", "does not advance")
    assert inst.step(1e5, 1e-3) == OK
    assert lib.fmi2Reset(inst.c) == OK
    inst.init()
    expect_error(lib, inst, lambda: inst.step(0.0, 1e-12), "fmi2DoStep", "startTime 0 s", "does not advance")
    assert inst.step(0.0, 1e-3) == OK
    last = C.c_double()
    assert lib.fmi2GetRealStatus(inst.c, capi.LAST_SUCCESSFUL_TIME, C.byref(last)) == OK and last.value == 1e-3


def test_unsupported_functions(lib, inst):
    inst.init()
    state = C.c_void_p()
    size = C.c_size_t()
    calls = {
        "fmi2GetFMUstate": lambda: lib.fmi2GetFMUstate(inst.c, C.byref(state)),
        "fmi2SetFMUstate": lambda: lib.fmi2SetFMUstate(inst.c, None),
        "fmi2FreeFMUstate": lambda: lib.fmi2FreeFMUstate(inst.c, C.byref(state)),
        "fmi2SerializedFMUstateSize": lambda: lib.fmi2SerializedFMUstateSize(inst.c, None, C.byref(size)),
        "fmi2SerializeFMUstate": lambda: lib.fmi2SerializeFMUstate(inst.c, None, None, 0),
        "fmi2DeSerializeFMUstate": lambda: lib.fmi2DeSerializeFMUstate(inst.c, None, 0, C.byref(state)),
        "fmi2GetDirectionalDerivative": lambda: lib.fmi2GetDirectionalDerivative(inst.c, None, 0, None, 0, None, None),
        "fmi2SetRealInputDerivatives": lambda: lib.fmi2SetRealInputDerivatives(inst.c, None, 0, None, None),
        "fmi2GetRealOutputDerivatives": lambda: lib.fmi2GetRealOutputDerivatives(inst.c, None, 0, None, None),
        "fmi2CancelStep": lambda: lib.fmi2CancelStep(inst.c),
    }
    for name, call in calls.items():
        expect_error(lib, inst, call, name)
    assert inst.step(0.0, 1e-3) == OK


def test_status_queries(lib, inst):
    inst.init()
    st, real, flag, text = C.c_int(), C.c_double(), C.c_int(), C.c_char_p()
    assert lib.fmi2GetStatus(inst.c, capi.DO_STEP_STATUS, C.byref(st)) == DISCARD  # never pending
    assert lib.fmi2GetStringStatus(inst.c, capi.PENDING_STATUS, C.byref(text)) == DISCARD
    assert lib.fmi2GetIntegerStatus(inst.c, capi.LAST_SUCCESSFUL_TIME, C.byref(flag)) == DISCARD
    assert lib.fmi2GetBooleanStatus(inst.c, capi.TERMINATED, C.byref(flag)) == OK and flag.value == 0
    assert lib.fmi2GetRealStatus(inst.c, capi.LAST_SUCCESSFUL_TIME, C.byref(real)) == OK and real.value == 0.0
    expect_error(lib, inst, lambda: lib.fmi2GetRealStatus(inst.c, capi.LAST_SUCCESSFUL_TIME, None), "NULL")
    expect_error(lib, inst, lambda: lib.fmi2GetStatus(inst.c, 17, C.byref(st)), "status kind")


def test_debug_logging_categories(lib, vrs):
    inst = Instance(lib, vrs, "quiet", logging=False)
    try:
        expect_error(lib, inst, lambda: lib.fmi2SetDebugLogging(inst.c, 1, 1, (C.c_char_p * 1)(b"logNonsense")),
                     "logNonsense")
        expect_error(lib, inst, lambda: lib.fmi2SetDebugLogging(inst.c, 1, 1, None), "NULL")
        inst.init()
        n = len(lib.messages)
        for k in range(700):  # crosses the first impact
            assert inst.step(k * 1e-3, 1e-3) == OK
        assert not [m for m in lib.messages[n:] if m[0] == "quiet"]  # events are off
        assert lib.fmi2SetDebugLogging(inst.c, 1, 1, (C.c_char_p * 1)(b"logEvents")) == OK
        for k in range(700, 1300):
            assert inst.step(k * 1e-3, 1e-3) == OK
        events = [m for m in lib.messages[n:] if m[0] == "quiet" and m[2] == "logEvents"]
        assert len(events) == 1 and events[0][3].startswith("impact 1 at t = ")
    finally:
        inst.free()

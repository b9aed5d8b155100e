"""Tests of the controllers and the hybrid simulator from Python.

The C++ suite proves the closed-loop physics: tests/cpp/test_controllers.cpp (IDA-PBC's eq. 13,
18, 21, 22, [6]'s V and reduced dynamics, IO linearization, the checks of gains and gait) and
test_simulator.cpp (the zero-order hold, impacts, case study I, falls). Here: what the bindings
and bipedpbc.simulate hand over (shapes, types, errors naming the argument, the C++ results
reaching Python, the files written, determinism), and the checks that suite does not make, with
the independent SymPy reference (reference_model.py) as the plant: the outputs and error
variables of IDA-PBC and IO linearization, [6] with its default gains (full matrices), the
median of the energy balance, the Lyapunov value recorded at every sample, the impulses, the
reference controllers' default gains, theta above the walking-backward limit before a fall.

Time derivatives "along the flow" are taken by integrating the continuous closed loop
(controller torque -> reference plant) a tiny time +-h, +-2h with one classical RK4 step and
applying the 4th-order central difference. The laws' terms are rebuilt from the pH form
(model.ph_form), the mass matrix and the gait's h_d, with the ACTUAL theta acceleration of the
plant under the computed torque.
"""
import json
import re

import numpy as np
import pytest

import bipedpbc as bp

# model, gait, ref (the SymPy reference), start (off orbit), controller(name): conftest.py
BODY_POINTS = ("stance_knee", "hip", "torso_top", "swing_knee", "swing_foot")


def spd(seed, lo, hi):
    """A seeded, non-diagonal symmetric positive definite 4x4 with eigenvalues in [lo, hi]."""
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.standard_normal((4, 4)))
    return Q @ np.diag(np.linspace(lo, hi, 4)) @ Q.T


GENERAL_R1 = spd(1, 180.0, 260.0)
GENERAL_R2 = spd(2, 200.0, 240.0)


# --------------------------------------------------------------------- flow derivative helpers

class Flow:
    """The continuous closed loop x' = (dq, ddq) with u = controller.torque(q, dq) and ddq from the
    reference plant. rate(fun, x) is d/dt fun(x(t)) at t = 0 along the flow through x."""

    def __init__(self, controller, ref):
        self.c, self.ref = controller, ref

    def f(self, x):
        q, dq = x[:5], x[5:]
        u = self.c.torque(q, dq)
        return np.concatenate([dq, self.ref.forward_dynamics(q, dq, u)])

    def rk4(self, x, h):
        k1 = self.f(x)
        k2 = self.f(x + 0.5 * h * k1)
        k3 = self.f(x + 0.5 * h * k2)
        k4 = self.f(x + h * k3)
        return x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)

    def rate(self, fun, x, h=2e-5):
        # 4th-order stencil: truncation ~ h^4 |d^5 fun/dt^5| / 30, RK4's own error is O(h^5). With
        # closed-loop rates ~400/s, h = 2e-5 keeps it near 1e-9 relative; faster loops need a
        # smaller h (round-off ~ eps |fun| / h grows as h shrinks).
        vals = [np.asarray(fun(self.rk4(x, s * h)), dtype=float) for s in (2, 1, -1, -2)]
        return (-vals[0] + 8 * vals[1] - 8 * vals[2] + vals[3]) / (12 * h)


def ref_theta_terms(ref, q, dq):
    """theta, grad theta and dq' Hess(theta) dq from the reference (complex-step Hessian)."""
    h = 1e-30
    qc = np.asarray(q, dtype=complex) + 1j * h * np.asarray(dq, dtype=float)
    hess_dq = np.asarray(ref.f["theta_grad"](qc.tolist(), ref.p), dtype=complex).ravel().imag / h
    return ref.theta(q), ref.theta_gradient(q), float(np.asarray(dq) @ hess_dq)


def outputs(ref, gait, q, dq, ddq=None):
    """y = q_a - h_d(theta), dy, and (with ddq) ddy and the actual theta acceleration."""
    th, grad, curv = ref_theta_terms(ref, q, dq)
    hd, dhd, ddhd = gait.desired(th)
    dth = grad @ dq
    y, dy = q[:4] - hd, dq[:4] - dhd * dth
    if ddq is None:
        return y, dy
    ddth = grad @ ddq + curv
    return y, dy, ddq[:4] - ddhd * dth ** 2 - dhd * ddth, ddth


def rel(a, b):
    """|a - b| / |b| (norms), for rates that go to zero with the error."""
    a, b = np.atleast_1d(np.asarray(a, float)), np.atleast_1d(np.asarray(b, float))
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def sample_states(model, gait, controller, seed, cutoff):
    """States where the identities are checked: samples of the first step of a continuous-control
    run from the off-orbit start (while the controller's Lyapunov value is above `cutoff`, so
    the error is well above integration noise), plus seeded perturbations of the orbit across
    the whole step."""
    r = bp.simulate(controller, steps=1, control_period=0.0, rtol=1e-10, atol=1e-10)
    assert r.status == "completed", r.reason
    keep = np.flatnonzero((r.step == 0) & (r.lyapunov > cutoff))
    assert len(keep) >= 20, "too few samples above the cutoff"
    states = [np.concatenate([r.q[i], r.dq[i]]) for i in keep[::3]]
    rng = np.random.default_rng(seed)
    for th in np.linspace(gait.theta_plus + 0.02, gait.theta_minus - 0.02, 8):
        q, dq = bp.orbit_state(model, gait, th)
        q = q + np.append(0.03 * rng.standard_normal(4), 0.01 * rng.standard_normal())
        dq = dq + 0.3 * rng.standard_normal(5)
        states.append(np.concatenate([q, dq]))
    return states


@pytest.fixture(scope="module")
def ida_states(model, gait):
    return sample_states(model, gait, bp.make_controller("ida-pbc", model, gait), seed=11, cutoff=1e-6)


# ---------------------------------------------------------------------------------- IDA-PBC

def test_ida_pbc_error_variables(model, gait, ref, ida_states):
    """w1 = q~ = q_a - h_d(theta), w2 = T_aa^-1 R1 q~ + p~, p~ = p_a - T_aa^-1 dq_d, rebuilt here."""
    c = bp.IdaPbc(model, gait, GENERAL_R1, GENERAL_R2)
    for x in ida_states:
        q, dq = x[:5], x[5:]
        o = c.compute(q, dq)
        y, dy = outputs(ref, gait, q, dq)
        T = model.cholesky_factor(q)
        Taa = T[:4, :4]
        p = np.linalg.solve(T, dq)
        dqd = dq[:4] - dy  # h_d' dtheta
        p_tilde = p[:4] - np.linalg.solve(Taa, dqd)
        np.testing.assert_allclose(o.q_tilde, y, rtol=0, atol=1e-12)  # = w1
        np.testing.assert_allclose(o.p_tilde, p_tilde, rtol=0, atol=1e-10)
        np.testing.assert_allclose(o.w2, np.linalg.solve(Taa, GENERAL_R1 @ y) + p_tilde, rtol=0, atol=1e-9)
        np.testing.assert_allclose(o.y, y, rtol=0, atol=1e-12)
        np.testing.assert_allclose(o.dy, dy, rtol=0, atol=1e-10)


# ----------------------------------------------------------------- [6]: passivity-based HZD

def reduced_terms(ref, q, dq):
    """Mbar = M_aa - M_au M_ua / M_uu and Nbar = N_a - M_au N_u / M_uu (eq. 5) from the reference."""
    M = ref.mass_matrix(q)
    N = ref.coriolis_matrix(q, dq) @ dq + ref.gravity_vector(q)
    Mau, Muu = M[:4, 4], M[4, 4]
    return M[:4, :4] - np.outer(Mau, Mau) / Muu, N[:4] - Mau * N[4] / Muu


@pytest.fixture(scope="module")
def pbc_states(model, gait, controller):
    return sample_states(model, gait, controller("pbc"), seed=12, cutoff=1e-6)


def test_pbc_lyapunov_and_its_rate(controller, model, gait, ref, pbc_states):
    """V = 1/2 dy' Mbar dy + 1/2 y' Kp y (recomputed from M) and dV/dt = -dy' Kd dy along the flow."""
    c = controller("pbc")
    flow = Flow(c, ref)
    Kp, Kd = np.array(c.Kp), np.array(c.Kd)
    h = 5e-6  # the default gains make a stiffer loop (errors scale with h^4: 7e-6 at h = 2e-5)

    def V(x):
        return c.compute(x[:5], x[5:]).lyapunov

    for x in pbc_states:
        q, dq = x[:5], x[5:]
        o = c.compute(q, dq)
        y, dy = outputs(ref, gait, q, dq)
        Mbar, _ = reduced_terms(ref, q, dq)
        assert o.lyapunov == pytest.approx(0.5 * dy @ Mbar @ dy + 0.5 * y @ Kp @ y, rel=1e-10, abs=1e-14)
        rate = -(dy @ Kd @ dy)
        assert o.lyapunov_rate == pytest.approx(rate, rel=1e-9, abs=1e-14)
        measured = flow.rate(V, x, h)
        assert rel(measured, rate) <= 1e-6, f"dV/dt {measured:.9e} vs -dy' Kd dy {rate:.9e}"


def test_pbc_reduced_dynamics_and_law_with_actual_theta_acceleration(controller, model, gait, ref, pbc_states):
    """Mbar ddy + (L + Kd) dy + Kp y = 0 with L = 1/2 dMbar/dt (dMbar/dt along the flow), and
    u = Mbar hdd_d - (Kp y + (L + Kd) dy) + Nbar with hdd_d from the actual theta acceleration."""
    c = controller("pbc")
    flow = Flow(c, ref)
    Kp, Kd = np.array(c.Kp), np.array(c.Kd)
    for x in pbc_states:
        q, dq = x[:5], x[5:]
        u = c.torque(q, dq)
        ddq = ref.forward_dynamics(q, dq, u)
        y, dy, ddy, _ = outputs(ref, gait, q, dq, ddq)
        Mbar, Nbar = reduced_terms(ref, q, dq)
        L = 0.5 * flow.rate(lambda z: reduced_terms(ref, z[:5], z[5:])[0], x)
        terms = [Mbar @ ddy, (L + Kd) @ dy, Kp @ y]
        scale = max(np.abs(t).max() for t in terms)
        assert np.abs(sum(terms)).max() <= 1e-7 * scale, f"reduced dynamics residual {sum(terms)}"
        hdd = ddq[:4] - ddy  # h_d'' dtheta^2 + h_d' ddtheta with the actual ddtheta
        law = Mbar @ hdd - (Kp @ y + (L + Kd) @ dy) + Nbar
        np.testing.assert_allclose(u, law, rtol=0, atol=1e-7 * max(1.0, np.abs(u).max()))


# ----------------------------------------------------------------------- IO linearization

def test_io_linearization_output_dynamics_exact(controller, model, gait, ref):
    """ddy = -Kp y - Kd dy with ddy from the plant's accelerations under the computed torque."""
    c = controller("io-lin")
    Kp, Kd = np.array(c.Kp), np.array(c.Kd)
    for x in sample_states(model, gait, c, seed=13, cutoff=1e-8):
        q, dq = x[:5], x[5:]
        o = c.compute(q, dq)
        y, dy, ddy, _ = outputs(ref, gait, q, dq, ref.forward_dynamics(q, dq, o.u))
        np.testing.assert_allclose(o.y, y, rtol=0, atol=1e-12)
        np.testing.assert_allclose(o.dy, dy, rtol=0, atol=1e-10)
        # V is the law's own |y|^2 (the reference's y differs by rounding, ~1e-16, i.e. ~1e-12 of V
        # where |y| ~ 1e-4: compared above, with y).
        assert o.lyapunov == pytest.approx(o.y @ o.y, rel=1e-14, abs=1e-300)
        target = -Kp @ y - Kd @ dy
        np.testing.assert_allclose(ddy, target, rtol=0, atol=1e-8 * max(1.0, np.abs(target).max()))


# --------------------------------------------------------------- what the bindings hand over

@pytest.mark.parametrize("kind", bp.CONTROLLERS)
def test_controller_results_types_and_shapes(kind, controller, model, gait, start):
    """torque() and compute(): float64 arrays of fixed shape and plain floats; the output is
    y = q_a - h_d(theta); the controller keeps its model and gait; lists work as arrays; the same
    state gives the same torque bit for bit (no state kept between calls)."""
    c = controller(kind)
    q, dq = start
    u = c.torque(q, dq)
    o = c.compute(q, dq)
    assert c.name == kind
    np.testing.assert_array_equal(o.u, u)
    vectors = ["u", "y", "dy", "q_tilde", "p_tilde", "w2", "v_c", "v_t"]
    for name, value in [("torque", u)] + [(n, getattr(o, n)) for n in vectors]:
        assert isinstance(value, np.ndarray) and value.dtype == np.float64 and value.shape == (4,), name
    for name in ("R1", "R2") if kind == "ida-pbc" else ("Kp", "Kd"):
        assert getattr(c, name).shape == (4, 4), name
    assert type(o.lyapunov) is float and type(o.lyapunov_rate) is float
    np.testing.assert_allclose(o.y, q[:4] - gait.desired(model.theta(q))[0], rtol=0, atol=1e-12)
    assert c.model.parameters.to_json() == model.parameters.to_json() and c.gait.to_json() == gait.to_json()
    c.torque(*bp.orbit_state(model, gait))
    np.testing.assert_array_equal(c.torque(list(q), list(dq)), u)


def test_bad_arguments_raise_value_error_naming_them(model, gait, start, bad_values):
    """The bindings check every state, disturbance and gain matrix they are given, by name."""
    q, dq = start
    c = bp.make_controller("ida-pbc", model, gait)
    sim = bp.Simulator(model, c)
    calls = {"q": (5, lambda x: c.torque(x, dq)), "dq": (5, lambda x: c.torque(q, x)),
             "q0": (5, lambda x: sim.reset(x, dq)), "dq0": (5, lambda x: sim.reset(q, x)),
             "tau": (4, sim.set_disturbance)}
    for name, (n, call) in calls.items():
        for what, bad in bad_values(n).items():
            with pytest.raises(ValueError, match=rf"^{name}\b"):
                call(bad)
    for bad in (np.eye(3), np.ones(4), "abc"):
        with pytest.raises(ValueError, match=r"^R1\b"):
            bp.IdaPbc(model, gait, bad, 200.0)
        with pytest.raises(ValueError, match=r"^Kd\b"):
            bp.PassivityHzd(model, gait, 200.0, bad)


# ------------------------------------------------------------------------------------- gains

CONTROLLER_GAINS = [("IdaPbc", ("R1", "R2")), ("PassivityHzd", ("Kp", "Kd")), ("IoLinearization", ("Kp", "Kd"))]
GOOD = 200.0 * np.eye(4)
BAD_GAINS = {
    "non-symmetric": GOOD + np.triu(np.ones((4, 4)), 1),
    "indefinite": np.diag([200.0, 100.0, -1.0, 50.0]),
    "negative scalar": -5.0,
    "zero": 0.0,
}
NON_FINITE_GAINS = {
    "NaN scalar": float("nan"),
    "NaN entry": np.where(np.eye(4) > 0, np.nan, 0.0),
    "Inf entry": np.diag([np.inf, 1.0, 1.0, 1.0]),
}


def expect_gain_error(cls, names, bad, model, gait):
    for which in (0, 1):
        gains = [GOOD, GOOD]
        gains[which] = bad
        with pytest.raises(bp.Error) as info:
            getattr(bp, cls)(model, gait, *gains)
        message = str(info.value)
        assert re.search(rf"\b{names[which]}\b", message), message
        assert not re.search(rf"\b{names[1 - which]}\b", message), message


@pytest.mark.parametrize("bad", list(BAD_GAINS))
@pytest.mark.parametrize("cls,names", CONTROLLER_GAINS)
def test_bad_gain_raises_error_naming_it(cls, names, bad, model, gait):
    expect_gain_error(cls, names, BAD_GAINS[bad], model, gait)


@pytest.mark.parametrize("cls,names", CONTROLLER_GAINS)
def test_non_finite_gain_raises_error_naming_it(cls, names, model, gait):
    """NaN or Inf in a gain is a bipedpbc.Error naming the gain, as for the other bad gains."""
    for bad in NON_FINITE_GAINS.values():
        expect_gain_error(cls, names, bad, model, gait)


def test_good_gains_accepted_as_scalar_or_matrix(model, gait):
    a = bp.IdaPbc(model, gait, 150.0, GENERAL_R2)
    np.testing.assert_array_equal(a.R1, 150.0 * np.eye(4))
    np.testing.assert_array_equal(a.R2, GENERAL_R2)
    b = bp.PassivityHzd(model, gait, GENERAL_R1, 30.0)
    np.testing.assert_array_equal(b.Kd, 30.0 * np.eye(4))


# -------------------------------------------------------------------------------- simulator

def run_sim(model, controller, q0, dq0, disturbance=None, **options):
    opt = bp.SimulationOptions()
    for k, v in options.items():
        setattr(opt, k, v)
    sim = bp.Simulator(model, controller, opt)
    sim.reset(q0, dq0)
    if disturbance is not None:
        sim.set_disturbance(np.asarray(disturbance, float))
    sim.run()
    return sim, sim.trajectory()


@pytest.fixture(scope="module")
def hold_run(model, gait, start):
    """Case study I: IDA-PBC, nominal, off-orbit start, 20 steps, default options (1 ms hold)."""
    c = bp.make_controller("ida-pbc", model, gait)
    sim, tr = run_sim(model, c, *start)
    return sim, tr


def impact_rows(tr):
    """Indices i with (i, i + 1) the pre- and post-impact samples."""
    return np.flatnonzero(np.diff(tr["step"]) != 0)


def test_default_options():
    opt = bp.SimulationOptions()
    assert opt.control_period == 1e-3
    assert opt.steps == 20


def test_simulate_returns_what_the_simulator_recorded(model, gait, start):
    """bp.simulate hands over the C++ run unchanged: its arrays (dtypes and shapes as documented)
    and step records are those of a Simulator with the same options; record=False keeps the
    step records and drops the samples."""
    r = bp.simulate(bp.make_controller("ida-pbc", model, gait), *start, steps=2)
    sim, tr = run_sim(model, bp.make_controller("ida-pbc", model, gait), *start, steps=2)
    n = len(tr["t"])
    shapes = {"t": (n,), "q": (n, 5), "dq": (n, 5), "u": (n, 4), "step": (n,), "lyapunov": (n,), "hip_x": (n,)}
    assert {k: v.shape for k, v in tr.items()} == shapes and n > 100
    assert all(v.dtype == (np.int32 if k == "step" else np.float64) for k, v in tr.items())
    for k in shapes:
        np.testing.assert_array_equal(getattr(r, k), tr[k], err_msg=k)
    assert (r.status, r.reason, r.controller) == (sim.outcome.name, sim.reason, "ida-pbc")
    assert (r.solver_steps, r.rhs_evaluations, r.solver_restarts) == (sim.solver_steps, sim.rhs_evaluations,
                                                                      sim.solver_restarts)
    # The law read the root function's terms at all but the start's and the impacts' instants.
    assert sim.stats.samples - 3 <= sim.samples_on_root_terms < sim.stats.samples
    assert len(r.steps) == len(sim.steps) == 2
    for rec, s in zip(r.steps, sim.steps):
        assert (rec["index"], rec["t_start"], rec["t_impact"], rec["period"], rec["length"]) == \
            (s.index, s.t_start, s.t_impact, s.period, s.length)
        assert (rec["lyapunov_at_impact"], rec["lyapunov_before_impact"]) == (s.lyapunov_after, s.lyapunov_before)
        for key, size in (("impulse", 2), ("liftoff_velocity", 2), ("q_minus", 5), ("dq_minus", 5)):
            assert getattr(s, key).shape == (size,) and rec[key] == getattr(s, key).tolist(), key
        assert s.q_plus.shape == s.dq_plus.shape == (5,)
    bare = bp.simulate(bp.make_controller("ida-pbc", model, gait), *start, steps=2, record=False)
    assert len(bare.t) == 0 and bare.steps == r.steps


def test_simulate_hands_over_the_simulators_buffers_without_a_copy(model, gait, start):
    """The arrays own no data: they view the C++ record, moved out of the simulator
    (take_trajectory leaves it empty); trajectory() still gives copies."""
    r = bp.simulate(bp.make_controller("ida-pbc", model, gait), *start, steps=1)
    for k in ("t", "q", "dq", "u", "step", "lyapunov", "hip_x"):
        a = getattr(r, k)
        assert not a.flags.owndata and a.base is not None and a.flags.c_contiguous, k
    sim, tr = run_sim(model, bp.make_controller("ida-pbc", model, gait), *start, steps=1)
    np.testing.assert_array_equal(r.q, tr["q"])
    taken = sim.take_trajectory()
    np.testing.assert_array_equal(taken["q"], tr["q"])
    assert len(sim.take_trajectory()["t"]) == 0 and len(sim.trajectory()["t"]) == 0


def test_record_every_keeps_every_kth_instant_and_all_impacts(model, gait, start):
    c = bp.make_controller("ida-pbc", model, gait)
    full = bp.simulate(c, *start, steps=3)
    for k in (1, 7, 50):
        r = bp.simulate(c, *start, steps=3, record_every=k)
        assert r.steps == full.steps  # the walk is the same: only the record thins out
        rows = impact_rows({"step": full.step})
        regular = np.ones(len(full.t), bool)
        regular[rows] = regular[rows + 1] = False
        index = np.round(full.t / 1e-3).astype(int)
        keep = ~regular | (index % k == 0)
        np.testing.assert_array_equal(r.t, full.t[keep])
        np.testing.assert_array_equal(r.q, full.q[keep])
        np.testing.assert_array_equal(r.u, full.u[keep])
    for bad in (0, -2):
        with pytest.raises(bp.Error, match="record_every"):
            bp.simulate(c, *start, steps=1, record_every=bad)
    with pytest.raises(TypeError, match="record_every must be an integer"):
        bp.simulate(c, *start, steps=1, record_every=2.0)


def test_stream_writes_the_record_to_npy_files_as_the_run_goes(model, gait, start, tmp_path):
    c = bp.make_controller("ida-pbc", model, gait)
    full = bp.simulate(c, *start, steps=3)
    r = bp.simulate(c, *start, steps=3, stream=tmp_path / "run")
    names = sorted(p.name for p in (tmp_path / "run").iterdir())
    assert names == sorted(f"{k}.npy" for k in ("t", "q", "dq", "u", "step", "lyapunov", "hip_x"))
    for k in ("t", "q", "dq", "u", "step", "lyapunov", "hip_x"):
        assert isinstance(getattr(r, k), np.memmap), k
        np.testing.assert_array_equal(getattr(r, k), getattr(full, k), err_msg=k)
        np.testing.assert_array_equal(np.load(tmp_path / "run" / f"{k}.npy"), getattr(full, k), err_msg=k)
    assert r.steps == full.steps
    thin = bp.simulate(c, *start, steps=3, stream=tmp_path / "thin", record_every=10)
    np.testing.assert_array_equal(thin.q, bp.simulate(c, *start, steps=3, record_every=10).q)
    with pytest.raises(ValueError, match="record=True"):
        bp.simulate(c, *start, steps=1, stream=tmp_path / "none", record=False)


def test_stream_writes_whole_files_or_none(model, gait, start, tmp_path):
    """A stream that cannot finish (the law raises, a write fails as on a full disk) leaves no
    file behind, not a truncated .npy nor a .part; a path that is no folder is refused."""
    import subprocess
    import sys
    import textwrap

    c = bp.make_controller("ida-pbc", model, gait)
    for bad in ("", b"dir", 3):
        with pytest.raises(ValueError, match="stream must name a folder"):
            bp.simulate(c, *start, steps=1, stream=bad)
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="exists and is not a folder"):
        bp.simulate(c, *start, steps=1, stream=tmp_path / "file")

    gains = bp.controller_gains("pd", gait)

    class Failing(bp.Controller):  # a PD on the outputs that raises after 1.2 s, once a piece is streamed
        def __init__(self):
            super().__init__(model, gait, "failing")
            self.calls = 0

        def torque(self, q, dq):
            self.calls += 1
            if self.calls > 1200:
                raise RuntimeError("law failed")
            theta, dtheta = self.model.theta(q), float(self.model.theta_gradient(q) @ dq)
            hd, dhd, _ = self.gait.desired(theta)
            return -gains["Kp"] @ (q[:4] - hd) - gains["Kd"] @ (dq[:4] - dhd * dtheta)

    with pytest.raises(RuntimeError, match="law failed"):
        bp.simulate(Failing(), *start, steps=3, stream=tmp_path / "raised")
    assert list((tmp_path / "raised").iterdir()) == []

    # A write that fails part way (RLIMIT_FSIZE makes it fail as ENOSPC would): the limit lets
    # the raw rows of every key through and stops the largest .npy at its header's bytes.
    whole = bp.simulate(c, *start, steps=2, stream=tmp_path / "whole")
    limit = max(p.stat().st_size for p in (tmp_path / "whole").iterdir()) - 64
    script = textwrap.dedent(f"""
        import resource, signal, sys
        import bipedpbc as bp
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, ({limit}, {limit}))
        gait = bp.Gait.default()
        c = bp.make_controller("ida-pbc", bp.Model(gait.parameters), gait)
        try:
            bp.simulate(c, steps=2, stream=sys.argv[1])
        except OSError as e:
            print("refused:", e.strerror)
    """)
    r = subprocess.run([sys.executable, "-c", script, str(tmp_path / "full")], capture_output=True, text=True,
                       timeout=120)
    assert "refused: File too large" in r.stdout, r.stdout + r.stderr
    assert list((tmp_path / "full").iterdir()) == []
    assert len(whole.t) > 0


def test_energy_balance_over_each_hold_interval(hold_run, ref):
    """With u held on [t_k, t_k+1): E(t_k+1) - E(t_k) = u_k . (q_a(t_k+1) - q_a(t_k)) (power u . dq_a),
    to integration tolerance; E from the reference model. Intervals across an impact excluded."""
    sim, tr = hold_run
    q, dq, u, step = tr["q"], tr["dq"], tr["u"], tr["step"]
    E = np.array([ref.kinetic_energy(a, b) + ref.potential_energy(a) for a, b in zip(q, dq)])
    within = step[1:] == step[:-1]
    dE = np.diff(E)[within]
    work = np.einsum("ij,ij->i", u[:-1], np.diff(q[:, :4], axis=0))[within]
    rtol = bp.SimulationOptions().rtol  # hold_run uses the default options
    residual = np.abs(dE - work) / (rtol * (1.0 + np.abs(dE)))
    assert within.sum() > 9000
    assert residual.max() <= 1e4, f"worst interval residual {residual.max():.3g} x rtol (1 + |dE|)"
    assert np.median(residual) <= 20
    # The check can fail: the torque of the next sample does not balance the energy.
    shifted = np.einsum("ij,ij->i", u[1:], np.diff(q[:, :4], axis=0))[within]
    assert (np.abs(dE - shifted) / (rtol * (1.0 + np.abs(dE)))).max() > 1e5


def test_record_has_every_control_instant_and_both_sides_of_impacts(hold_run):
    sim, tr = hold_run
    t, step = tr["t"], tr["step"]
    for key in ("q", "dq", "u"):
        assert tr[key].shape[0] == t.shape[0]
    assert np.all(np.diff(t) >= 0)
    assert np.all(np.diff(step) >= 0) and np.all(np.diff(step) <= 1)
    rows = impact_rows(tr)
    assert len(rows) == len(sim.steps) == 20
    # Both sides of each impact: the same t twice, the step index going up by one.
    np.testing.assert_array_equal(t[rows], t[rows + 1])
    np.testing.assert_array_equal(t[rows], [s.t_impact for s in sim.steps])
    assert np.count_nonzero(np.diff(t) == 0) == len(rows)
    # All other samples are the control instants k * 1 ms, none missing.
    regular = np.ones(len(t), bool)
    regular[rows] = regular[rows + 1] = False
    k = np.round(t[regular] / 1e-3)
    np.testing.assert_allclose(t[regular], k * 1e-3, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(k, np.arange(len(k)))
    assert t[-1] == sim.steps[-1].t_impact  # the run ends on the post-impact sample of the last step


def test_held_torque_is_the_controller_output_at_each_sample(hold_run, model, gait):
    """u_k is what a fresh controller computes at the sample's state (also right after each
    impact, where the controller is sampled again); lyapunov is its value there."""
    sim, tr = hold_run
    fresh = bp.make_controller("ida-pbc", model, gait)
    rows = impact_rows(tr)
    pre = np.zeros(len(tr["t"]), bool)
    pre[rows] = True
    for i, (q, dq) in enumerate(zip(tr["q"], tr["dq"])):
        o = fresh.compute(q, dq)
        u = o.u
        if pre[i]:
            # the pre-impact sample carries the torque still held from the last control instant
            np.testing.assert_array_equal(tr["u"][i], tr["u"][i - 1])
            continue
        np.testing.assert_allclose(tr["u"][i], u, rtol=0, atol=1e-12 * max(1.0, np.abs(u).max()))
        assert tr["lyapunov"][i] == pytest.approx(o.lyapunov, rel=1e-12, abs=1e-300)


def test_impacts_on_the_ground_and_impact_map(hold_run, model):
    sim, tr = hold_run
    rows = impact_rows(tr)
    t_start = 0.0
    for k, (s, i) in enumerate(zip(sim.steps, rows)):
        assert s.index == k
        foot = model.swing_foot(s.q_minus)
        assert abs(foot[1]) <= 1e-9, f"step {k}: swing foot at z = {foot[1]:.3e} at the impact"
        assert foot[0] > 0
        assert s.length == pytest.approx(foot[0], abs=1e-12)
        q_plus, dq_plus = model.impact_map(s.q_minus, s.dq_minus)
        np.testing.assert_allclose(s.q_plus, q_plus, rtol=0, atol=1e-14)
        np.testing.assert_allclose(s.dq_plus, dq_plus, rtol=0, atol=1e-12)
        imp = model.impact(s.q_minus, s.dq_minus)
        assert s.impulse[1] > 0 and s.liftoff_velocity[1] > 0
        np.testing.assert_allclose(s.impulse, imp.impulse, rtol=0, atol=1e-12)
        # the pre- and post-impact samples are the step's q-/dq- and q+/dq+
        np.testing.assert_array_equal(tr["q"][i], s.q_minus)
        np.testing.assert_array_equal(tr["dq"][i], s.dq_minus)
        np.testing.assert_array_equal(tr["q"][i + 1], s.q_plus)
        np.testing.assert_array_equal(tr["dq"][i + 1], s.dq_plus)
        assert tr["step"][i] == k and tr["step"][i + 1] == k + 1
        assert s.t_start == t_start
        assert s.period == pytest.approx(s.t_impact - s.t_start, abs=1e-15)
        t_start = s.t_impact
    # between impacts the swing foot stays above the ground (the post-impact sample starts at 0)
    z = np.array([model.swing_foot(q)[1] for q in tr["q"]])
    assert z.min() >= -1e-9


def test_bitwise_deterministic(model, gait, start, hold_run):
    sim, tr = hold_run
    sim2, tr2 = run_sim(model, bp.make_controller("ida-pbc", model, gait), *start)
    assert set(tr) == set(tr2)
    for key in tr:
        assert np.array_equal(tr[key], tr2[key]), key
    for a, b in zip(sim.steps, sim2.steps):
        assert (a.t_impact, a.period, a.length, a.lyapunov_after) == (b.t_impact, b.period, b.length, b.lyapunov_after)
        assert np.array_equal(a.q_plus, b.q_plus) and np.array_equal(a.dq_plus, b.dq_plus)
    # Resetting the same simulator reproduces the run too.
    sim2.reset(*start)
    sim2.run()
    tr3 = sim2.trajectory()
    for key in tr:
        assert np.array_equal(tr[key], tr3[key]), key


@pytest.mark.parametrize("steps", [1, 3])
def test_number_of_steps_and_status(steps, model, gait, start):
    r = bp.simulate(bp.make_controller("ida-pbc", model, gait), *start, steps=steps)
    assert r.status == "completed"
    assert str(steps) in r.reason
    assert len(r.steps) == steps
    assert r.step[-1] == steps
    assert r.t[-1] == r.steps[-1]["t_impact"]
    assert bp.Outcome.completed.name == "completed"
    assert {o.name for o in bp.Outcome.__members__.values()} >= {"completed", "fell", "invalid_impact", "solver_failure"}


def test_advance_to_stops_and_continues(model, gait, start):
    """advance_to(t) stops at t mid-interval with the held torque unchanged; the outcome stays
    running until the steps are done."""
    c = bp.make_controller("ida-pbc", model, gait)
    opt = bp.SimulationOptions()
    opt.steps = 2
    sim = bp.Simulator(model, c, opt)
    sim.reset(*start)
    assert sim.advance_to(0.0104) == bp.Outcome.running
    assert sim.time == pytest.approx(0.0104, abs=1e-15)
    u_mid = np.array(sim.u)
    tr = sim.trajectory()
    assert tr["t"][-1] == pytest.approx(0.010, abs=1e-15)
    np.testing.assert_array_equal(u_mid, tr["u"][-1])
    assert sim.run() == bp.Outcome.completed
    assert sim.steps_completed == 2


def test_restart_at_samples_integrates_the_same_walk(model, gait, start):
    # Both ways of crossing the control instants (docs/simulation.md) give the same two steps to
    # integration accuracy; the default carries CVODE's history: about one step per 1 ms interval.
    carried = bp.simulate(bp.make_controller("ida-pbc", model, gait), *start, steps=2)
    restarted = bp.simulate(bp.make_controller("ida-pbc", model, gait), *start, steps=2, restart_at_samples=True)
    assert carried.settings["restart_at_samples"] is False and restarted.settings["restart_at_samples"] is True
    assert carried.status == restarted.status == "completed"
    assert len(carried.t) == len(restarted.t)
    np.testing.assert_allclose(carried.q, restarted.q, rtol=0, atol=1e-5)
    for a, b in zip(carried.steps, restarted.steps):
        assert a["t_impact"] == pytest.approx(b["t_impact"], abs=1e-5)
    intervals = carried.t[-1] / 1e-3
    assert carried.solver_steps < 1.5 * intervals < restarted.solver_steps / 3
    # CVODE restarts: the start and the first impact, against one per sample as well.
    assert carried.solver_restarts == 2
    assert restarted.solver_restarts > intervals
    assert carried.summary()["solver"]["restarts"] == 2


def test_saved_files_hold_the_documented_keys(tmp_path, model, gait, start):
    """SimulationResult.save writes summary.json (status, reason, controller, per-step records)
    and trajectory.npz (the recorded arrays), as the README's example says."""
    r = bp.simulate(bp.make_controller("ida-pbc", model, gait), *start, steps=2)
    out = r.save(tmp_path / "run")
    summary = json.loads((out / "summary.json").read_text())
    for key in ("status", "reason", "controller", "steps"):
        assert key in summary, key
    assert summary["status"] == "completed" and summary["controller"] == "ida-pbc"
    assert len(summary["steps"]) == 2
    for s, rec in zip(summary["steps"], r.steps):
        for key in ("period", "length", "lyapunov_at_impact", "t_impact"):
            assert key in s, key
            assert isinstance(s[key], float)
        assert s["t_impact"] == rec["t_impact"]
    with np.load(out / "trajectory.npz") as npz:
        for key in ("t", "q", "dq", "u", "step"):
            assert key in npz.files, key
        n = len(r.t)
        assert npz["q"].shape == (n, 5) and npz["dq"].shape == (n, 5) and npz["u"].shape == (n, 4)
        assert npz["t"].shape == (n,) and npz["step"].shape == (n,)
        assert np.array_equal(npz["q"], r.q)


# -------------------------------------------------------------------- physical plausibility

def stance_normal_force(model, q, dq, u):
    return model.stance_force(q, dq, model.forward_dynamics(q, dq, u))[1]


def assert_physically_right(model, gait, tr, disturbance=np.zeros(4), upto=None):
    """No body point below the ground, the stance foot pushing (F_n >= 0) at every sample."""
    n = len(tr["t"]) if upto is None else upto
    for i in range(n):
        q, dq, u = tr["q"][i], tr["dq"][i], tr["u"][i]
        pts = model.points(q)
        for name in BODY_POINTS:
            assert pts[name][1] >= -1e-9, f"{name} below the ground at t = {tr['t'][i]}"
        assert stance_normal_force(model, q, dq, u + disturbance) >= 0, f"pulling on the ground at t = {tr['t'][i]}"
        assert model.theta(q) >= gait.theta_plus - 0.3 - 1e-9


# ------------------------------------------------------------------------------ case study I

def test_case_study_1_hold_converges_to_the_gait(hold_run, model, gait):
    sim, tr = hold_run
    assert sim.outcome == bp.Outcome.completed, sim.reason
    assert sim.steps_completed == 20
    for s in sim.steps[-5:]:
        assert abs(s.period - 0.5) <= 0.005 * 0.5, s.period
        assert abs(s.length - 0.4) <= 0.005 * 0.4, s.length
    assert_physically_right(model, gait, tr)


@pytest.fixture(scope="module")
def continuous_run(model, gait, start):
    return bp.simulate(bp.make_controller("ida-pbc", model, gait), *start, steps=20, control_period=0.0, rtol=1e-10, atol=1e-10)


def test_case_study_1_continuous_lyapunov_at_impacts_decreasing(continuous_run):
    r = continuous_run
    assert r.status == "completed", r.reason
    seq = [r.lyapunov[0]] + [s["lyapunov_at_impact"] for s in r.steps]
    assert seq[0] > 1.0
    for k in range(len(seq) - 1):
        if seq[k] < 1e-12:
            break
        assert seq[k + 1] < seq[k], f"H_d at impact {k}: {seq[k + 1]:.3e} >= {seq[k]:.3e}"
    assert seq[1] < 1e-12 * seq[0]


@pytest.mark.parametrize("kind", ["pbc", "io-lin"])
def test_reference_controllers_complete_20_steps(kind, controller, model, gait, start):
    c = controller(kind)
    sim, tr = run_sim(model, c, *start)
    assert sim.outcome == bp.Outcome.completed, sim.reason
    assert sim.steps_completed == 20
    for s in sim.steps[-3:]:
        assert abs(s.period - 0.5) <= 0.01 * 0.5 and abs(s.length - 0.4) <= 0.01 * 0.4
    assert_physically_right(model, gait, tr)


# ------------------------------------------------------------------------------------ falls

FALL_RULES = {
    "hip below the ground": "hip",
    "stance knee below the ground": "stance_knee",
    "swing knee below the ground": "swing_knee",
    "torso below the ground": "torso_top",
}


def assert_reason_shown_by_last_sample(model, gait, sim, tr, disturbance=np.zeros(4)):
    """The status names a documented rule and the last recorded sample shows it."""
    reason = sim.reason
    assert reason, "empty reason"
    q, dq, u = tr["q"][-1], tr["dq"][-1], tr["u"][-1]
    t_step_start = sim.steps[-1].t_impact if sim.steps else 0.0
    if sim.outcome == bp.Outcome.fell:
        for rule, point in FALL_RULES.items():
            if rule in reason:
                assert abs(model.points(q)[point][1]) <= 1e-8, (reason, model.points(q)[point])
                return
        if "swing foot hit the ground behind" in reason:
            foot = model.swing_foot(q)
            assert abs(foot[1]) <= 1e-8 and foot[0] <= 0, (reason, foot)
        elif "pull on the ground" in reason:
            assert stance_normal_force(model, q, dq, u + disturbance) < 0, reason
        elif "walking backward" in reason:
            assert model.theta(q) == pytest.approx(gait.theta_plus - 0.3, abs=1e-8), reason
        elif "longer than" in reason:
            assert tr["t"][-1] - t_step_start > 3 * gait.period, reason
        else:
            pytest.fail(f"fell for an undocumented reason: {reason}")
    elif sim.outcome == bp.Outcome.invalid_impact:
        foot = model.swing_foot(q)
        assert abs(foot[1]) <= 1e-8, (reason, foot)
        imp = model.impact(q, dq)
        if "negative normal impulse" in reason:
            assert imp.impulse[1] <= 0
        elif "lift off" in reason:
            assert imp.liftoff_velocity[1] <= 0
        else:
            pytest.fail(f"invalid impact for an undocumented reason: {reason}")
    else:
        pytest.fail(f"unexpected outcome {sim.outcome.name}: {reason}")


@pytest.mark.parametrize("make_bad", [
    pytest.param(lambda m, g: bp.IdaPbc(m, g, 0.5, 0.5), id="ida-pbc-R0.5"),
    pytest.param(lambda m, g: bp.PassivityHzd(m, g, 0.01, 0.01), id="pbc-K0.01"),
])
def test_tiny_gains_fall_with_a_reason(make_bad, model, gait, start):
    sim, tr = run_sim(model, make_bad(model, gait), *start)
    assert sim.outcome in (bp.Outcome.fell, bp.Outcome.invalid_impact), sim.outcome
    assert sim.steps_completed < 20
    assert_reason_shown_by_last_sample(model, gait, sim, tr)
    assert_physically_right(model, gait, tr, upto=len(tr["t"]) - 1)


PUSHES = [
    pytest.param(dict(disturbance=[200.0, 0.0, 0.0, 0.0]), id="hip-torque-200"),
    pytest.param(dict(disturbance=[0.0, 0.0, 300.0, 0.0]), id="knee-torque-300"),
    pytest.param(dict(scale=0.2), id="dq0x0.2"),
    pytest.param(dict(scale=3.0), id="dq0x3"),
]


def push_run(push, model, gait, start):
    q0, dq0 = start
    dist = np.asarray(push.get("disturbance", np.zeros(4)), float)
    sim, tr = run_sim(model, bp.make_controller("ida-pbc", model, gait), q0, dq0 * push.get("scale", 1.0), disturbance=dist)
    return sim, tr, dist


@pytest.mark.parametrize("push", PUSHES)
def test_fall_reported_at_the_first_violating_sample(push, model, gait, start):
    """No sample before the last (with the torque applied from it on) has the stance foot
    pulling on the ground or a body point below it: a torque that makes the stance foot pull as
    soon as it is applied ends the run there, not one control period later."""
    sim, tr, dist = push_run(push, model, gait, start)
    assert_physically_right(model, gait, tr, disturbance=dist, upto=len(tr["t"]) - 1)


def test_simulate_reports_fall_status_and_reason(model, gait, start):
    r = bp.simulate(bp.IdaPbc(model, gait, 0.5, 0.5), *start)
    assert r.status in ("fell", "invalid_impact")
    assert r.reason
    assert r.summary()["status"] == r.status


def test_initial_swing_foot_below_ground_raises(model, gait):
    q = gait.configuration(gait.theta_minus + 0.05)
    assert model.swing_foot(q)[1] < -1e-6
    _, dq = bp.orbit_state(model, gait)
    sim = bp.Simulator(model, bp.make_controller("ida-pbc", model, gait), bp.SimulationOptions())
    with pytest.raises(bp.Error, match="swing foot"):
        sim.reset(q, dq)
    with pytest.raises(bp.Error, match="swing foot"):
        bp.simulate(bp.make_controller("ida-pbc", model, gait), q, dq, steps=1)


def test_bad_simulation_options_raise(model, gait):
    for name, value in [("control_period", -1e-3), ("steps", 0), ("rtol", 0.0), ("max_step_factor", 0.5)]:
        opt = bp.SimulationOptions()
        setattr(opt, name, value)
        with pytest.raises(bp.Error, match=name):
            bp.Simulator(model, bp.make_controller("ida-pbc", model, gait), opt)

"""Tests of the walking controllers (IDA-PBC, the passivity-based HZD controller of [6], IO
linearization) and of the hybrid simulator.

Oracles: the closed-loop identities of the theory, checked pointwise at states of simulated
trajectories and at seeded perturbations of the orbit. Time derivatives "along the flow" are
taken by integrating the continuous closed loop (controller torque -> plant) a tiny time +-h,
+-2h with one classical RK4 step and applying the 4th-order central difference; the plant in
these checks is the independent SymPy reference (reference_model.py), not the C++ model. The
law's own terms (eq. 18, 21, [6]'s eq. 6, the reduced dynamics) are rebuilt here from the pH form
(model.ph_form), the mass matrix and the gait's h_d, with the ACTUAL theta acceleration of the
plant under the computed torque: a law that lagged or estimated that acceleration fails them.

Simulator: energy balance over each hold interval, the record layout (a sample at every control
instant and on both sides of every impact), impacts, determinism, the files of DESIGN §6, case
study I, and falls with their reason and evidence in the last sample.
"""
import json
import re

import numpy as np
import pytest

import bipedpbc as bp
import reference_model as rm

DELTA = 2 * 200.0  # 2 min(lambda_min(R1), lambda_min(R2)) for the default gains R1 = R2 = 200 I
BODY_POINTS = ("stance_knee", "hip", "torso_top", "swing_knee", "swing_foot")


# ------------------------------------------------------------------------------------ fixtures

@pytest.fixture(scope="module")
def model():
    return bp.Model.rabbit()


@pytest.fixture(scope="module")
def gait():
    return bp.Gait.default()


@pytest.fixture(scope="module")
def ref():
    return rm.Reference(bp.Parameters.rabbit())


@pytest.fixture(scope="module")
def start(model, gait):
    """The documented off-orbit initial state of the case studies."""
    return bp.off_orbit_state(model, gait)


def spd(seed, lo, hi):
    """A seeded, non-diagonal symmetric positive definite 4x4 with eigenvalues in [lo, hi]."""
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.standard_normal((4, 4)))
    return Q @ np.diag(np.linspace(lo, hi, 4)) @ Q.T


GENERAL_R1 = spd(1, 180.0, 260.0)
GENERAL_R2 = spd(2, 200.0, 240.0)


def make(kind, model, gait):
    if kind == "ida-pbc":
        return bp.IdaPbc(model, gait)
    if kind == "ida-pbc-general":
        return bp.IdaPbc(model, gait, GENERAL_R1, GENERAL_R2)
    return bp.make_controller(kind, model, gait)  # the reference controllers with their default gains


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
    return sample_states(model, gait, bp.IdaPbc(model, gait), seed=11, cutoff=1e-6)


# ---------------------------------------------------------------------------------- IDA-PBC

@pytest.mark.parametrize("kind", ["ida-pbc", "ida-pbc-general"])
def test_ida_pbc_lyapunov_rate_along_the_flow(kind, model, gait, ref, ida_states):
    """dH_d/dt along the continuous nominal closed loop = -|w1|^2_R1 - |w2|^2_R2 (eq. 13)."""
    c = make(kind, model, gait)
    flow = Flow(c, ref)

    def H(x):
        c.torque(x[:5], x[5:])
        return c.lyapunov

    for x in ida_states:
        c.torque(x[:5], x[5:])
        w1, w2, Hd, rate = np.array(c.w1), np.array(c.w2), c.lyapunov, c.lyapunov_rate
        R1, R2 = np.array(c.R1), np.array(c.R2)
        assert Hd == pytest.approx(0.5 * (w1 @ w1 + w2 @ w2), rel=1e-12)
        assert rate == pytest.approx(-(w1 @ R1 @ w1) - (w2 @ R2 @ w2), rel=1e-12)
        assert rate < 0
        measured = flow.rate(H, x)
        assert rel(measured, rate) <= 1e-6, f"dH_d/dt {measured:.9e} vs -|w|^2_R {rate:.9e} (H_d = {Hd:.3e})"


def test_ida_pbc_error_variables(model, gait, ref, ida_states):
    """w1 = q~ = q_a - h_d(theta), w2 = T_aa^-1 R1 q~ + p~, p~ = p_a - T_aa^-1 dq_d, rebuilt here."""
    c = bp.IdaPbc(model, gait, GENERAL_R1, GENERAL_R2)
    for x in ida_states:
        q, dq = x[:5], x[5:]
        c.torque(q, dq)
        y, dy = outputs(ref, gait, q, dq)
        T = model.cholesky_factor(q)
        Taa = T[:4, :4]
        p = np.linalg.solve(T, dq)
        dqd = dq[:4] - dy  # h_d' dtheta
        p_tilde = p[:4] - np.linalg.solve(Taa, dqd)
        np.testing.assert_allclose(c.w1, y, rtol=0, atol=1e-12)
        np.testing.assert_allclose(c.q_tilde, y, rtol=0, atol=1e-12)
        np.testing.assert_allclose(c.p_tilde, p_tilde, rtol=0, atol=1e-10)
        np.testing.assert_allclose(c.w2, np.linalg.solve(Taa, GENERAL_R1 @ y) + p_tilde, rtol=0, atol=1e-9)
        np.testing.assert_allclose(c.output, y, rtol=0, atol=1e-12)
        np.testing.assert_allclose(c.output_rate, dy, rtol=0, atol=1e-10)


@pytest.mark.parametrize("kind", ["ida-pbc", "ida-pbc-general"])
def test_ida_pbc_closed_loop_is_eq_22(kind, model, gait, ref, ida_states):
    """dw/dt = [-R1, T_aa; -T_aa', S_aa - R2] w along the flow, pointwise (grad H_d = w)."""
    c = make(kind, model, gait)
    flow = Flow(c, ref)
    R1, R2 = np.array(c.R1), np.array(c.R2)

    def w(x):
        c.torque(x[:5], x[5:])
        return np.concatenate([c.w1, c.w2])

    for x in ida_states:
        q, dq = x[:5], x[5:]
        w0 = w(x)
        f = model.ph_form(q, model.momenta(q, dq))
        Taa, Saa = np.array(f.T_aa), np.array(f.S_aa)
        J = np.block([[-R1, Taa], [-Taa.T, Saa - R2]])
        expected = J @ w0
        measured = flow.rate(w, x)
        assert rel(measured, expected) <= 1e-6, f"dw/dt {measured} vs (22) {expected}"


def test_ida_pbc_v_c_is_eq_18_and_torque_is_T_aa_inverse_transpose_v(model, gait, ida_states):
    c = bp.IdaPbc(model, gait)
    for x in ida_states:
        q, dq = x[:5], x[5:]
        u = c.torque(q, dq)
        p = model.momenta(q, dq)
        f = model.ph_form(q, p)
        T, S, gV = np.array(f.T), np.array(f.S), np.array(f.grad_V)
        # T_au: the coupling row T[4, 0:4]; S_au: the column S[0:4, 4].
        v_c = T[4, :4] * gV[4] - S[:4, 4] * p[4]
        np.testing.assert_allclose(c.v_c, v_c, rtol=0, atol=1e-10 * max(1.0, np.abs(v_c).max()))
        v = np.asarray(c.v_c) + np.asarray(c.v_t)
        np.testing.assert_allclose(u, np.linalg.solve(T[:4, :4].T, v), rtol=0, atol=1e-9 * max(1.0, np.abs(u).max()))


def eq_21(c, model, gait, ref, q, dq, ddq):
    """v_t of eq. (21), rebuilt with the theta acceleration implied by ddq."""
    R1, R2 = np.array(c.R1), np.array(c.R2)
    p = model.momenta(q, dq)
    f = model.ph_form(q, p)
    T, S, gV, dT = np.array(f.T), np.array(f.S), np.array(f.grad_V), np.array(f.dT)
    Taa, Saa = T[:4, :4], S[:4, :4]
    Ti = np.linalg.inv(Taa)
    th, grad, curv = ref_theta_terms(ref, q, dq)
    hd, dhd, ddhd = gait.desired(th)
    dth = grad @ dq
    ddth = grad @ ddq + curv
    qt = q[:4] - hd
    dqd = dhd * dth
    ddqd = ddhd * dth ** 2 + dhd * ddth
    pd = Ti @ dqd
    pt = p[:4] - pd
    dTaa = np.einsum("ijk,i->jk", dT[:, :4, :4], dq[:4])
    dTi = -Ti @ dTaa @ Ti  # d/dt T_aa^-1
    dpd = dTi @ dqd + Ti @ ddqd
    return (-dTi @ R1 @ qt + dpd - Saa @ pd - Taa.T @ (qt - gV[:4]) + (Saa - R2) @ Ti @ R1 @ qt
            - Ti @ R1 @ Taa @ pt - R2 @ pt)


@pytest.mark.parametrize("kind", ["ida-pbc", "ida-pbc-general"])
def test_ida_pbc_implicit_theta_acceleration_solved_exactly(kind, model, gait, ref, ida_states):
    """(21) holds with the plant's actual theta acceleration under the computed torque (no lag),
    and the test can tell: the same law with the zero-torque theta acceleration is far off."""
    c = make(kind, model, gait)
    for x in ida_states:
        q, dq = x[:5], x[5:]
        u = c.torque(q, dq)
        v_c, v_t = np.array(c.v_c), np.array(c.v_t)
        ddq = ref.forward_dynamics(q, dq, u)
        expected = eq_21(c, model, gait, ref, q, dq, ddq)
        scale = max(1.0, np.abs(expected).max())
        np.testing.assert_allclose(v_t, expected, rtol=0, atol=1e-8 * scale)
        Taa = np.array(model.cholesky_factor(q))[:4, :4]
        np.testing.assert_allclose(Taa.T @ u, v_c + expected, rtol=0, atol=1e-8 * scale)
        lagged = eq_21(c, model, gait, ref, q, dq, ref.forward_dynamics(q, dq, np.zeros(4)))
        assert np.abs(lagged - v_t).max() > 1e-4 * scale


# ----------------------------------------------------------------- [6]: passivity-based HZD

def reduced_terms(ref, q, dq):
    """Mbar = M_aa - M_au M_ua / M_uu and Nbar = N_a - M_au N_u / M_uu (eq. 5) from the reference."""
    M = ref.mass_matrix(q)
    N = ref.coriolis_matrix(q, dq) @ dq + ref.gravity_vector(q)
    Mau, Muu = M[:4, 4], M[4, 4]
    return M[:4, :4] - np.outer(Mau, Mau) / Muu, N[:4] - Mau * N[4] / Muu


@pytest.fixture(scope="module")
def pbc_states(model, gait):
    return sample_states(model, gait, make("pbc", model, gait), seed=12, cutoff=1e-6)


def test_pbc_lyapunov_and_its_rate(model, gait, ref, pbc_states):
    """V = 1/2 dy' Mbar dy + 1/2 y' Kp y (recomputed from M) and dV/dt = -dy' Kd dy along the flow."""
    c = make("pbc", model, gait)
    flow = Flow(c, ref)
    Kp, Kd = np.array(c.Kp), np.array(c.Kd)
    h = 5e-6  # the default gains make a stiffer loop (errors scale with h^4: 7e-6 at h = 2e-5)

    def V(x):
        c.torque(x[:5], x[5:])
        return c.lyapunov

    for x in pbc_states:
        q, dq = x[:5], x[5:]
        c.torque(q, dq)
        y, dy = outputs(ref, gait, q, dq)
        Mbar, _ = reduced_terms(ref, q, dq)
        assert c.lyapunov == pytest.approx(0.5 * dy @ Mbar @ dy + 0.5 * y @ Kp @ y, rel=1e-10, abs=1e-14)
        rate = -(dy @ Kd @ dy)
        assert c.lyapunov_rate == pytest.approx(rate, rel=1e-9, abs=1e-14)
        measured = flow.rate(V, x, h)
        assert rel(measured, rate) <= 1e-6, f"dV/dt {measured:.9e} vs -dy' Kd dy {rate:.9e}"


def test_pbc_reduced_dynamics_and_law_with_actual_theta_acceleration(model, gait, ref, pbc_states):
    """Mbar ddy + (L + Kd) dy + Kp y = 0 with L = 1/2 dMbar/dt (dMbar/dt along the flow), and
    u = Mbar hdd_d - (Kp y + (L + Kd) dy) + Nbar with hdd_d from the actual theta acceleration."""
    c = make("pbc", model, gait)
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

def test_io_linearization_output_dynamics_exact(model, gait, ref):
    """ddy = -Kp y - Kd dy with ddy from the plant's accelerations under the computed torque."""
    c = make("io-lin", model, gait)
    Kp, Kd = np.array(c.Kp), np.array(c.Kd)
    for x in sample_states(model, gait, c, seed=13, cutoff=1e-8):
        q, dq = x[:5], x[5:]
        u = c.torque(q, dq)
        y, dy, ddy, _ = outputs(ref, gait, q, dq, ref.forward_dynamics(q, dq, u))
        np.testing.assert_allclose(c.output, y, rtol=0, atol=1e-12)
        np.testing.assert_allclose(c.output_rate, dy, rtol=0, atol=1e-10)
        assert c.lyapunov == pytest.approx(y @ y, rel=1e-12, abs=1e-300)
        target = -Kp @ y - Kd @ dy
        np.testing.assert_allclose(ddy, target, rtol=0, atol=1e-8 * max(1.0, np.abs(target).max()))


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


@pytest.mark.parametrize("cls,names", CONTROLLER_GAINS)
@pytest.mark.parametrize("shift", [0.0, -0.05])
def test_gait_with_theta_minus_not_above_theta_plus_rejected(cls, names, shift, model):
    g = bp.Gait.default()
    g.theta_minus = g.theta_plus + shift
    with pytest.raises(bp.Error, match="theta"):
        getattr(bp, cls)(model, g, GOOD, GOOD)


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
    c = bp.IdaPbc(model, gait)
    sim, tr = run_sim(model, c, *start)
    return sim, tr


def impact_rows(tr):
    """Indices i with (i, i + 1) the pre- and post-impact samples."""
    return np.flatnonzero(np.diff(tr["step"]) != 0)


def test_default_options():
    opt = bp.SimulationOptions()
    assert opt.control_period == 1e-3
    assert opt.steps == 20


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
    fresh = bp.IdaPbc(model, gait)
    rows = impact_rows(tr)
    pre = np.zeros(len(tr["t"]), bool)
    pre[rows] = True
    for i, (q, dq) in enumerate(zip(tr["q"], tr["dq"])):
        u = fresh.torque(q, dq)
        if pre[i]:
            # the pre-impact sample carries the torque still held from the last control instant
            np.testing.assert_array_equal(tr["u"][i], tr["u"][i - 1])
            continue
        np.testing.assert_allclose(tr["u"][i], u, rtol=0, atol=1e-12 * max(1.0, np.abs(u).max()))
        assert tr["lyapunov"][i] == pytest.approx(fresh.lyapunov, rel=1e-12, abs=1e-300)


def test_recorded_lyapunov_is_the_value_at_the_sample_state(hold_run, model, gait):
    """The lyapunov column at both sides of each impact is the controller's value at that state
    (the pre-impact one is the step record's lyapunov_before)."""
    sim, tr = hold_run
    fresh = bp.IdaPbc(model, gait)
    for s, i in zip(sim.steps, impact_rows(tr)):
        fresh.torque(tr["q"][i], tr["dq"][i])
        assert s.lyapunov_before == pytest.approx(fresh.lyapunov, rel=1e-12)
        assert tr["lyapunov"][i] == pytest.approx(fresh.lyapunov, rel=1e-9), f"pre-impact sample of step {s.index}"
        fresh.torque(tr["q"][i + 1], tr["dq"][i + 1])
        assert s.lyapunov_after == pytest.approx(fresh.lyapunov, rel=1e-12)
        assert tr["lyapunov"][i + 1] == pytest.approx(fresh.lyapunov, rel=1e-12)


def test_continuous_record_torque_is_the_controller_output(model, gait, start):
    """Under continuous control the recorded u at every sample (both sides of each impact
    included) is the torque acting there: the controller's output at that state."""
    c = bp.IdaPbc(model, gait)
    sim, tr = run_sim(model, c, *start, control_period=0.0, steps=3)
    assert sim.outcome == bp.Outcome.completed
    fresh = bp.IdaPbc(model, gait)
    bad = []
    for i, (q, dq, u) in enumerate(zip(tr["q"], tr["dq"], tr["u"])):
        expected = fresh.torque(q, dq)
        if np.abs(u - expected).max() > 1e-9 * max(1.0, np.abs(expected).max()):
            bad.append((i, float(tr["t"][i]), float(np.abs(u - expected).max())))
    assert not bad, f"stale torques at samples (index, t, |du|): {bad}"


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
    sim2, tr2 = run_sim(model, bp.IdaPbc(model, gait), *start)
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
    r = bp.simulate(bp.IdaPbc(model, gait), *start, steps=steps)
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
    c = bp.IdaPbc(model, gait)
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
    carried = bp.simulate(bp.IdaPbc(model, gait), *start, steps=2)
    restarted = bp.simulate(bp.IdaPbc(model, gait), *start, steps=2, restart_at_samples=True)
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


def test_saved_files_hold_design_keys(tmp_path, model, gait, start):
    r = bp.simulate(bp.IdaPbc(model, gait), *start, steps=2)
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
    return bp.simulate(bp.IdaPbc(model, gait), *start, steps=20, control_period=0.0, rtol=1e-10, atol=1e-10)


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


def first_step_decay(controller, start, delta, equality):
    """H_d(t)/H_d(0) <= exp(-delta t) (1 + 1e-6) in the first swing phase of a continuous-control
    run, compared while H_d(0) exp(-delta t) >= 1e-6. At that relative accuracy the integration
    error of w matters: rtol = atol = 1e-12 keeps it near 1e-8 (at 1e-10 it reaches ~1e-6 by
    H_d ~ 1e-6). equality: also not slower than the bound (R1 = R2 = r I gives dH_d/dt = -2r H_d)."""
    r = bp.simulate(controller, *start, steps=1, control_period=0.0, rtol=1e-12, atol=1e-12)
    assert r.status == "completed", r.reason
    first = r.step == 0
    t, H = r.t[first], r.lyapunov[first]
    bound = H[0] * np.exp(-delta * t)
    cmp = bound >= 1e-6
    assert cmp.sum() >= 20
    ratio = H[cmp] / bound[cmp]
    assert ratio.max() <= 1 + 1e-6, f"H_d above the bound by {ratio.max() - 1:.3e} at t = {t[cmp][np.argmax(ratio)]}"
    if equality:
        assert ratio.min() >= 1 - 1e-6, f"H_d below exp(-delta t) by {1 - ratio.min():.3e}"


def test_case_study_1_continuous_exponential_decay_in_first_step(model, gait, start):
    first_step_decay(bp.IdaPbc(model, gait), start, DELTA, equality=True)


def test_continuous_exponential_decay_general_gains(model, gait, start):
    """Non-diagonal gains: delta = 2 min(lambda_min(R1), lambda_min(R2)) still bounds the decay."""
    delta = 2 * min(np.linalg.eigvalsh(GENERAL_R1).min(), np.linalg.eigvalsh(GENERAL_R2).min())
    first_step_decay(bp.IdaPbc(model, gait, GENERAL_R1, GENERAL_R2), start, delta, equality=False)


@pytest.mark.parametrize("kind", ["pbc", "io-lin"])
def test_reference_controllers_complete_20_steps(kind, model, gait, start):
    c = make(kind, model, gait)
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
    sim, tr = run_sim(model, bp.IdaPbc(model, gait), q0, dq0 * push.get("scale", 1.0), disturbance=dist)
    return sim, tr, dist


@pytest.mark.parametrize("push", PUSHES)
def test_large_push_does_not_complete_and_says_why(push, model, gait, start):
    sim, tr, dist = push_run(push, model, gait, start)
    assert sim.outcome != bp.Outcome.completed
    assert sim.outcome in (bp.Outcome.fell, bp.Outcome.invalid_impact, bp.Outcome.solver_failure)
    assert_reason_shown_by_last_sample(model, gait, sim, tr, disturbance=dist)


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
    sim = bp.Simulator(model, bp.IdaPbc(model, gait), bp.SimulationOptions())
    with pytest.raises(bp.Error, match="swing foot"):
        sim.reset(q, dq)
    with pytest.raises(bp.Error, match="swing foot"):
        bp.simulate(bp.IdaPbc(model, gait), q, dq, steps=1)


def test_bad_simulation_options_raise(model, gait):
    for name, value in [("control_period", -1e-3), ("steps", 0), ("rtol", 0.0), ("max_step_factor", 0.5)]:
        opt = bp.SimulationOptions()
        setattr(opt, name, value)
        with pytest.raises(bp.Error, match=name):
            bp.Simulator(model, bp.IdaPbc(model, gait), opt)

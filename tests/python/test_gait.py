"""Tests of the virtual constraints (Bezier, Gait), the hybrid zero dynamics, the gait file and
the gait optimizer.

Oracles: an independent Bernstein-basis Bezier (numpy polynomials and math.comb), finite
differences, scipy's solve_ivp on the 2-D zero dynamics, and the SymPy reference model
(reference_model.py) for everything dynamic: the manifold q(theta), q'(theta), q''(theta) is
rebuilt from the reference's theta(q) and its Hessian, and the torques, the unactuated row of the
dynamics, the angular momentum and the ground reaction are recomputed with the reference.
Random data are seeded.
"""
import json
import math
import time

import numpy as np
import pytest
from numpy.polynomial import Polynomial
from scipy.integrate import solve_ivp

import bipedpbc as bp
import reference_model as rm
from bipedpbc.gait_design import (DesignSpec, GaitDesignError, design_gait, initial_guess,
                                  verify_gait)

SWAP = [1, 0, 3, 2]  # relabelling of the actuated coordinates


# ---------------------------------------------------------------- helpers / independent oracles

def assert_close(actual, expected, rtol, what="", scale=None):
    actual = np.asarray(actual, dtype=float)
    expected = np.asarray(expected, dtype=float)
    assert actual.shape == expected.shape, f"{what}: shape {actual.shape} != {expected.shape}"
    if scale is None:
        scale = max(1.0, float(np.abs(expected).max()))
    err = float(np.abs(actual - expected).max())
    assert err <= rtol * scale, f"{what}: error {err:.3e} > {rtol:.0e} * {scale:.3g}"


def bernstein(alpha, s):
    """Value, d/ds, d2/ds2 of sum_k alpha_k C(n,k) s^k (1-s)^(n-k), from the Bernstein basis
    polynomials themselves (numpy Polynomial, differentiated exactly) -- no coefficient
    differences as in the C++ code."""
    alpha = np.asarray(alpha, dtype=float)
    n = alpha.shape[1] - 1
    out = [np.zeros(alpha.shape[0]) for _ in range(3)]
    for k in range(n + 1):
        basis = math.comb(n, k) * Polynomial([0.0, 1.0]) ** k * Polynomial([1.0, -1.0]) ** (n - k)
        for order in range(3):
            out[order] = out[order] + alpha[:, k] * basis.deriv(order)(s)
    return tuple(out)


def complex_step(ref, name, q, direction, h=1e-30):
    """d/de f(q + e direction) at e = 0 for the reference's lambdified function `name`, by
    complex step: exact to rounding (no subtraction)."""
    qc = np.asarray(q, dtype=complex) + 1j * h * np.asarray(direction, dtype=float)
    return np.asarray(ref.f[name](qc.tolist(), ref.p), dtype=complex).imag / h


def ref_theta_hessian(ref, q):
    return np.column_stack([complex_step(ref, "theta_grad", q, e).ravel() for e in np.eye(5)])


def reference_manifold(ref, gait, theta):
    """q(theta), dq/dtheta, d2q/dtheta2 on the gait's manifold, from the Bernstein Bezier and the
    reference's theta(q), gradient and Hessian: theta(q(theta)) = theta differentiated twice."""
    span = gait.theta_minus - gait.theta_plus
    b, b1, b2 = bernstein(gait.alpha, (theta - gait.theta_plus) / span)
    h, dh, ddh = b, b1 / span, b2 / span ** 2
    q = np.append(h, 0.0)
    q[4] = theta - ref.theta(q)  # theta = q5 + beta(q_a)
    grad = ref.theta_gradient(q)
    H = ref_theta_hessian(ref, q)
    dq = np.append(dh, (1.0 - grad[:4] @ dh) / grad[4])
    ddq = np.append(ddh, -(grad[:4] @ ddh + dq @ H @ dq) / grad[4])
    return q, dq, ddq


def ref_joint_forces(ref, q, dq, ddq):
    """M ddq + C dq + G from the reference (= B u on a solution)."""
    return ref.mass_matrix(q) @ ddq + ref.coriolis_matrix(q, dq) @ dq + ref.gravity_vector(q)


def ref_com_acceleration(ref, q, dq, ddq):
    """J_c(q) ddq + (dJ_c/dt) dq, with dJ_c/dt by complex step of the reference CoM Jacobian."""
    J = ref.center_of_mass_jacobian(q)
    dJ = complex_step(ref, "com_jac", q, dq)
    return J @ ddq + dJ @ dq


def fd(f, x, h):
    return (np.asarray(f(x + h)) - np.asarray(f(x - h))) / (2 * h)


# ---------------------------------------------------- fixtures (model, gait, ref: conftest.py)

@pytest.fixture(scope="module")
def zd(model, gait):
    return bp.ZeroDynamics(model, gait)


def perturbed_free(model, seed=7, scale=0.02):
    free = initial_guess(model, DesignSpec())
    return free + scale * np.random.default_rng(seed).standard_normal(free.shape)


@pytest.fixture(scope="module", params=["default", "perturbed"])
def any_gait(request, model):
    if request.param == "default":
        return bp.Gait.default()
    return bp.Gait.from_free_coefficients(model, perturbed_free(model))


# ----------------------------------------------------------------------------- 1. Bezier

def test_bezier_against_bernstein_formula_and_finite_differences():
    rng = np.random.default_rng(1)
    for _ in range(5):
        alpha = rng.standard_normal((4, 7))
        for s in [0.0, 1.0, 0.5, *rng.uniform(0, 1, 4), -0.1, 1.1]:
            value, d1, d2 = bp.bezier(alpha, s)
            e_value, e_d1, e_d2 = bernstein(alpha, s)
            assert_close(value, e_value, 1e-13, "bezier value")
            assert_close(d1, e_d1, 1e-12, "bezier d1")
            assert_close(d2, e_d2, 1e-11, "bezier d2")
            h = 1e-5
            assert_close(d1, fd(lambda x: bp.bezier(alpha, x)[0], s, h), 1e-8, "d1 vs FD")
            assert_close(d2, fd(lambda x: bp.bezier(alpha, x)[1], s, h), 1e-7, "d2 vs FD")
        v0, d0, _ = bp.bezier(alpha, 0.0)
        v1, d1, _ = bp.bezier(alpha, 1.0)
        np.testing.assert_array_equal(v0, alpha[:, 0])
        np.testing.assert_array_equal(v1, alpha[:, 6])
        assert_close(d0, 6 * (alpha[:, 1] - alpha[:, 0]), 1e-14, "slope at s = 0")
        assert_close(d1, 6 * (alpha[:, 6] - alpha[:, 5]), 1e-14, "slope at s = 1")


def test_bezier_rejects_bad_alpha():
    with pytest.raises(ValueError, match="alpha"):
        bp.bezier(np.zeros((4, 6)), 0.5)
    bad = np.zeros((4, 7))
    bad[2, 3] = np.nan
    with pytest.raises(ValueError, match="alpha"):
        bp.bezier(bad, 0.5)


def test_desired_is_bezier_with_chain_rule(gait):
    tp, tm = gait.theta_plus, gait.theta_minus
    span = tm - tp
    for theta in np.linspace(tp, tm, 7):
        s = (theta - tp) / span
        assert gait.phase(theta) == pytest.approx(s, abs=1e-15)
        b, b1, b2 = bernstein(gait.alpha, s)
        hd, dhd, ddhd = gait.desired(theta)
        assert_close(hd, b, 1e-13, "h_d")
        assert_close(dhd, b1 / span, 1e-12, "dh_d/dtheta")
        assert_close(ddhd, b2 / span ** 2, 1e-11, "d2h_d/dtheta2")
        h = 1e-6
        assert_close(dhd, fd(lambda x: gait.desired(x)[0], theta, h), 1e-8, "dh_d vs FD")
        assert_close(ddhd, fd(lambda x: gait.desired(x)[1], theta, h), 1e-6, "d2h_d vs FD")
    # The ends of the step hold the end coefficients.
    np.testing.assert_allclose(gait.desired(tp)[0], gait.alpha[:, 0], atol=1e-15)
    np.testing.assert_allclose(gait.desired(tm)[0], gait.alpha[:, 6], atol=1e-14)


# ------------------------------------------------------------- 2. the manifold q(theta)

@pytest.mark.parametrize("params", ["rabbit", "other"])
def test_manifold_point(params, gait, other_parameters):
    p = bp.Parameters.rabbit() if params == "rabbit" else other_parameters()
    model, ref = bp.Model(p), rm.Reference(p)
    thetas = np.linspace(gait.theta_plus, gait.theta_minus, 6)
    curvature_seen = 0.0
    for theta in thetas:
        q, dq, ddq = gait.manifold_point(theta, model)
        np.testing.assert_allclose(gait.configuration(theta, model), q, rtol=0, atol=0)
        assert model.theta(q) == pytest.approx(theta, abs=1e-13)
        assert ref.theta(q) == pytest.approx(theta, abs=1e-13)
        assert_close(q[:4], gait.desired(theta)[0], 1e-15, "q_a = h_d")
        h = 1e-5
        assert_close(dq, fd(lambda x: gait.configuration(x, model), theta, h), 1e-8, "dq/dtheta vs FD")
        assert_close(ddq, fd(lambda x: gait.manifold_point(x, model)[1], theta, h), 1e-7,
                     "d2q/dtheta2 vs FD of dq/dtheta")
        q2 = (gait.configuration(theta + h, model) - 2 * q + gait.configuration(theta - h, model)) / h ** 2
        assert_close(ddq, q2, 1e-4, "d2q/dtheta2 vs second difference")
        # theta stays theta along the manifold: grad . q' = 1.
        assert model.theta_gradient(q) @ dq == pytest.approx(1.0, abs=1e-13)
        # The independent reference construction.
        rq, rdq, rddq = reference_manifold(ref, gait, theta)
        assert_close(q, rq, 1e-12, "q vs reference")
        assert_close(dq, rdq, 1e-11, "dq/dtheta vs reference")
        assert_close(ddq, rddq, 1e-10, "d2q/dtheta2 vs reference")
        curvature_seen = max(curvature_seen, abs(dq @ ref_theta_hessian(ref, q) @ dq))
    if params == "other":
        assert curvature_seen > 1e-3  # the curvature term was exercised
    # Without a model argument the gait's own parameters are used.
    np.testing.assert_array_equal(gait.configuration(0.01), gait.configuration(0.01, bp.Model(gait.parameters)))


def test_theta_curvature_if_bound(other_parameters):
    """model.theta_curvature(q, v) = v' Hess(theta) v (bound in newer builds); the manifold test
    above covers it indirectly in any case."""
    model, ref = bp.Model(other_parameters()), rm.Reference(other_parameters())
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, v = 0.5 * rng.standard_normal(5), rng.standard_normal(5)
        expected = v @ ref_theta_hessian(ref, q) @ v
        h = 1e-4
        second = (model.theta(q + h * v) - 2 * model.theta(q) + model.theta(q - h * v)) / h ** 2
        assert second == pytest.approx(expected, abs=1e-5 * max(1, abs(expected)))
        if hasattr(model, "theta_curvature"):
            assert model.theta_curvature(q, v) == pytest.approx(expected, abs=1e-12 * max(1, abs(expected)))


# -------------------------------------------------------------- 3. hybrid invariance

def test_hybrid_invariance(any_gait, model, ref):
    g = any_gait
    alpha = g.alpha
    np.testing.assert_allclose(alpha[:, 0], alpha[SWAP, 6], rtol=0, atol=1e-15)
    q_minus, dq_dtheta_minus, _ = g.manifold_point(g.theta_minus)
    np.testing.assert_allclose(q_minus[:4], alpha[:, 6], atol=1e-15)
    foot = model.swing_foot(q_minus)
    assert abs(foot[1]) < 1e-12, f"swing foot height at theta- is {foot[1]:.3e}"
    assert foot[0] > 0.1, "the swing foot lands ahead of the stance foot"
    assert abs(ref.swing_foot(q_minus)[1]) < 1e-12
    assert model.theta(model.relabel(q_minus)) == pytest.approx(g.theta_plus, abs=1e-12)

    q_plus_gait, dq_dtheta_plus, _ = g.manifold_point(g.theta_plus)
    zd = bp.ZeroDynamics(model, g)
    a = zd.analysis
    dtheta_minus = math.sqrt(2 * a.zeta_minus) / zd.inertia(g.theta_minus) if a.periodic else 1.3
    dq_minus = dq_dtheta_minus * dtheta_minus
    lib, oracle = model.impact(q_minus, dq_minus), ref.impact(q_minus, dq_minus)
    for q_plus, dq_plus in ((lib.q_plus, lib.dq_plus), (oracle["q_plus"], oracle["dq_plus"])):
        assert_close(q_plus, q_plus_gait, 1e-12, "post-impact configuration on the gait")
        # dq+ parallel to q'(theta+), in the forward direction.
        along = dq_plus @ dq_dtheta_plus / (dq_dtheta_plus @ dq_dtheta_plus)
        residual = np.linalg.norm(dq_plus - along * dq_dtheta_plus) / np.linalg.norm(dq_plus)
        assert residual < 1e-9, f"post-impact velocity off the manifold: residual {residual:.2e}"
        assert along > 0
    assert a.invariance_error < 1e-9


def test_from_free_coefficients_structure(model):
    free = perturbed_free(model, seed=11)
    g = bp.Gait.from_free_coefficients(model, free)
    np.testing.assert_array_equal(g.alpha[:, 2:], free)
    assert g.theta_minus > g.theta_plus
    assert g.step_length == pytest.approx(model.swing_foot(g.configuration(g.theta_minus))[0], abs=1e-12)
    g.check_against(model, 1e-10)
    zd = bp.ZeroDynamics(model, g)
    assert zd.analysis.step_length == pytest.approx(g.step_length, abs=1e-12)
    np.testing.assert_allclose(zd.analysis.q_minus, g.configuration(g.theta_minus), atol=1e-15)
    with pytest.raises(ValueError, match="free"):
        bp.Gait.from_free_coefficients(model, np.zeros((4, 4)))


# ----------------------------------------------- 4. zero dynamics vs direct integration

def test_zero_dynamics_integration_matches_quadrature(zd, gait):
    a = zd.analysis
    assert a.periodic
    tp, tm = gait.theta_plus, gait.theta_minus
    dtheta_plus = math.sqrt(2 * a.zeta_plus) / zd.inertia(tp)

    def rhs(t, y):
        return [y[1], zd.acceleration(y[0], y[1])]

    def reach(t, y):
        return y[0] - tm
    reach.terminal, reach.direction = True, 1
    sol = solve_ivp(rhs, (0.0, 2.0), [tp, dtheta_plus], method="DOP853", rtol=1e-12, atol=1e-12,
                    events=reach, dense_output=True)
    assert sol.status == 1 and len(sol.t_events[0]) == 1, "theta- not reached"
    t_end = sol.t_events[0][0]
    assert t_end == pytest.approx(a.period, rel=1e-8)
    dtheta_end = sol.y_events[0][0][1]
    assert dtheta_end == pytest.approx(math.sqrt(2 * a.zeta_minus) / zd.inertia(tm), rel=1e-8)
    # The sampled orbit: times, dtheta, ddtheta and zeta agree with the integrated solution.
    d = zd.sample(41)
    assert d["t"][0] == 0.0 and d["t"][-1] == pytest.approx(a.period, rel=1e-12)
    y = sol.sol(d["t"])
    assert_close(d["theta"], y[0], 1e-8, "theta(t)")
    assert_close(d["dtheta"], y[1], 1e-8, "dtheta(t)")
    assert_close(d["ddtheta"], [zd.acceleration(th, w) for th, w in zip(d["theta"], d["dtheta"])], 1e-12,
                 "ddtheta")
    assert_close(d["zeta"], [zd.zeta(th, a.zeta_plus) for th in d["theta"]], 1e-12, "zeta")
    assert d["zeta"][0] == pytest.approx(a.zeta_plus, rel=1e-12)
    assert d["zeta"][-1] == pytest.approx(a.zeta_minus, rel=1e-10)
    assert a.zeta_plus == pytest.approx(a.delta2 * a.zeta_minus, rel=1e-12)
    assert a.zeta_minus == pytest.approx(-a.w_minus / (1 - a.delta2), rel=1e-12)
    # Panel count barely matters for a smooth integrand.
    assert bp.ZeroDynamics(bp.Model.rabbit(), gait, 16).analysis.period == pytest.approx(a.period, rel=1e-10)


def test_zero_dynamics_against_reference_dynamics(zd, gait, model, ref):
    a = zd.analysis
    thetas = list(np.linspace(gait.theta_plus, gait.theta_minus, 5)) + [0.013]
    s = zd.sample_at_thetas(thetas)
    for i, theta in enumerate(thetas):
        q, q1, q2 = reference_manifold(ref, gait, theta)
        zeta = zd.zeta(theta, a.zeta_plus)
        dtheta = math.sqrt(2 * zeta) / zd.inertia(theta)
        ddtheta = zd.acceleration(theta, dtheta)
        dq, ddq = q1 * dtheta, q1 * ddtheta + q2 * dtheta ** 2
        tau = ref_joint_forces(ref, q, dq, ddq)
        g5 = ref.gravity_vector(q)[4]
        assert abs(tau[4]) < 1e-9 * max(1.0, abs(g5)), f"unactuated row residual {tau[4]:.3e} at theta {theta}"
        assert_close(s["u"][i], tau[:4], 1e-11, "torque vs reference")
        assert_close(s["q"][i], q, 1e-12, "sample q")
        assert_close(s["dq"][i], dq, 1e-10, "sample dq")
        assert_close(s["ddq"][i], ddq, 1e-11, "sample ddq")
        assert s["dtheta"][i] == pytest.approx(dtheta, rel=1e-13)
        # Angular momentum about the stance foot: sigma = I(theta) dtheta, sigma^2/2 = zeta.
        sigma = model.angular_momentum(q, dq)
        assert sigma == pytest.approx(zd.inertia(theta) * dtheta, rel=1e-12)
        assert sigma == pytest.approx(ref.angular_momentum(q, dq), rel=1e-11)
        assert 0.5 * sigma ** 2 == pytest.approx(zeta, rel=1e-11)
        # d sigma/dt = -G_5 : sigma = M_5 . dq, so d sigma/dt = M_5 . ddq + (dM/dt)_5 . dq.
        dM = np.einsum("ijk,i->jk", ref.mass_matrix_partials(q), dq)
        dsigma = ref.mass_matrix(q)[4] @ ddq + dM[4] @ dq
        assert dsigma == pytest.approx(-g5, abs=1e-9 * max(1.0, abs(g5)))


def test_angular_momentum_rate_along_sampled_orbit(zd, model):
    d = zd.sample(3001)
    sigma = np.array([model.angular_momentum(q, dq) for q, dq in zip(d["q"], d["dq"])])
    g5 = np.array([model.gravity_vector(q)[4] for q in d["q"]])
    rate = np.gradient(sigma, d["t"], edge_order=2)
    scale = np.abs(g5).max()
    err = np.abs(rate + g5)[1:-1].max()
    assert err < 1e-5 * scale, f"d sigma/dt + G_5 up to {err:.3e}"
    # dtheta from the time stamps too.
    assert_close(np.gradient(d["theta"], d["t"], edge_order=2)[1:-1], d["dtheta"][1:-1], 1e-6, "dtheta vs FD")


def test_poincare_map(zd):
    a = zd.analysis
    z = a.zeta_minus
    assert zd.poincare_map(z) == pytest.approx(z, rel=1e-12)
    h = 1e-3 * z
    slope = (zd.poincare_map(z + h) - zd.poincare_map(z - h)) / (2 * h)
    assert slope == pytest.approx(a.delta2, rel=1e-9)
    x = 1.2 * z
    for _ in range(60):
        nxt = zd.poincare_map(x)
        assert abs(nxt - z) < abs(x - z)  # contraction at every step
        x = nxt
    assert x == pytest.approx(z, rel=1e-10)
    # Far too slow a step: theta stops before theta- and the map says so.
    assert math.isnan(zd.poincare_map(1e-3 * z))


def test_periodic_implies_theta_increasing(model):
    """HzdAnalysis.periodic promises theta increasing over the whole step. A gait on which the
    ZD inertia I(theta) = sigma/dtheta changes sign cannot be followed (dtheta = sigma/I passes
    through infinity and turns negative), so it must not be reported periodic. The free matrix
    below is where SLSQP lands after its first step from initial_guess(knee=0.4, torso=0.05,
    swing_knee_lift=0.9) with DesignSpec(nodes=21, panels=16)."""
    free = np.array([
        [3.1925339582239745, 0.6400184146773588, -1.1408151808529146, -0.12406177385427111, 0.034231309159924825],
        [6.387559781060626, 0.3183396862945984, -0.5972281443385767, 0.6524207170265663, 0.621100088719541],
        [-0.7088522764391177, 1.0416201111404049, -0.7691359880263378, 0.3931810796916672, 0.2901633300161428],
        [6.348132742122927, 5.99728651509206, -2.8325515721118704, 0.8421077351623559, 0.43616522665064567]])
    g = bp.Gait.from_free_coefficients(model, free)
    for panels in (16, 64):
        zd = bp.ZeroDynamics(model, g, panels)
        if zd.analysis.periodic:
            inertia = np.array([zd.inertia(t) for t in np.linspace(g.theta_plus, g.theta_minus, 2001)])
            assert inertia.min() > 0, (f"analysis.periodic is True (period {zd.analysis.period:.4f} s) but "
                                       f"I(theta) ranges over [{inertia.min():.2f}, {inertia.max():.2f}]")
            assert zd.sample(201)["dtheta"].min() > 0


# --------------------------------------------------------------- 5. stance force

def test_stance_force_against_reference(zd, model, ref):
    d = zd.sample(101)
    p = model.parameters
    mtot, grav = p.total_mass, p.gravity
    assert mtot == pytest.approx(32.0, rel=1e-15)
    for i in range(0, 101, 5):
        q, dq, ddq = d["q"][i], d["dq"][i], d["ddq"][i]
        expected = mtot * (ref_com_acceleration(ref, q, dq, ddq) + np.array([0.0, grav]))
        assert_close(d["stance_force"][i], expected, 1e-12, "stance force vs reference")
        if hasattr(model, "stance_force"):
            assert_close(model.stance_force(q, dq, ddq), expected, 1e-12, "model.stance_force")
    # And from the time derivative of the reference CoM velocity along the samples.
    d = zd.sample(3001)
    vc = np.array([ref.center_of_mass_jacobian(q) @ dq for q, dq in zip(d["q"], d["dq"])])
    acc = np.gradient(vc, d["t"], axis=0, edge_order=2)
    F = mtot * (acc + np.array([0.0, grav]))
    assert_close(F[1:-1], d["stance_force"][1:-1], 1e-5, "stance force vs FD of CoM velocity",
                 scale=mtot * grav)


# ------------------------------------------------------------------ 6. the shipped gait

def test_shipped_gait_verify(model, gait):
    checks = verify_gait(model, gait)
    assert len(checks) >= 15
    failed = {k: v for k, v in checks.items() if not v["ok"]}
    assert not failed, failed
    gait.check_against(model)


def test_shipped_gait_on_fine_grid(model, ref, gait, zd):
    a = zd.analysis
    assert a.periodic
    assert a.period == pytest.approx(0.5, abs=1e-6)
    assert a.step_length == pytest.approx(0.4, abs=1e-6)
    assert gait.period == pytest.approx(a.period, abs=1e-6)
    assert gait.step_length == pytest.approx(a.step_length, abs=1e-6)
    assert 0 < a.delta2 < 1
    n = 2400
    d = zd.sample(n)
    assert len(d["theta"]) == n and d["theta"][0] == gait.theta_plus and d["theta"][-1] == gait.theta_minus
    assert np.all(np.diff(d["t"]) > 0)
    u = np.empty((n, 4))
    F = np.empty((n, 2))
    foot = np.empty(n)
    for i in range(n):
        q, dq, ddq = d["q"][i], d["dq"][i], d["ddq"][i]
        u[i] = ref_joint_forces(ref, q, dq, ddq)[:4]
        F[i] = model.parameters.total_mass * (ref_com_acceleration(ref, q, dq, ddq) + [0.0, model.parameters.gravity])
        foot[i] = ref.swing_foot(q)[1]
    assert_close(u, d["u"], 1e-11, "torques vs reference on the grid")
    assert np.abs(u).max() <= 150.0
    assert F[:, 1].min() > 0
    assert np.all(np.abs(F[:, 0]) <= 0.6 * F[:, 1])
    assert np.all(foot[1:-1] > 0), "swing foot touches the ground between the impacts"
    assert abs(foot[0]) < 1e-12 and abs(foot[-1]) < 1e-12
    mid = reference_manifold(ref, gait, 0.5 * (gait.theta_plus + gait.theta_minus))[0]
    assert ref.swing_foot(mid)[1] >= 0.05
    assert d["q"][:, 2:4].min() > 0, "knees bend the physical way"
    assert d["dtheta"].min() > 0
    # Impact on the orbit, recomputed with the reference.
    imp = ref.impact(a.q_minus, a.dq_minus)
    assert_close(a.impact.impulse, imp["impulse"], 1e-11, "impact impulse vs reference")
    In, It = imp["impulse"][1], imp["impulse"][0]
    assert In > 0 and abs(It) <= 0.6 * In
    assert imp["liftoff_velocity"][1] > 0
    assert_close(a.dq_minus, d["dq"][-1], 1e-10, "pre-impact velocity = last sample")


# -------------------------------------------------------------------- 7. the gait file

def test_gait_file_round_trip(tmp_path, gait, other_parameters):
    path = tmp_path / "gait.json"
    gait.save(path)
    back = bp.Gait.load(path)
    np.testing.assert_array_equal(back.alpha, gait.alpha)
    assert (back.theta_plus, back.theta_minus) == (gait.theta_plus, gait.theta_minus)
    assert (back.period, back.step_length) == (gait.period, gait.step_length)
    assert back.description == gait.description
    assert back.parameters.to_json() == gait.parameters.to_json()
    assert json.loads(back.design_json) == json.loads(gait.design_json)
    assert back.to_json() == gait.to_json()
    assert bp.Gait.load(str(path)).to_json() == gait.to_json()
    # A non-RABBIT gait too (its parameters travel with it).
    g = bp.Gait.from_free_coefficients(bp.Model(other_parameters()), perturbed_free(bp.Model(other_parameters())))
    g.save(tmp_path / "other.json")
    back = bp.Gait.load(tmp_path / "other.json")
    np.testing.assert_array_equal(back.alpha, g.alpha)
    assert back.parameters.femur.length == 0.43 and back.parameters.gravity == 9.7


def _edit(gait, change):
    j = json.loads(gait.to_json())
    change(j)
    return json.dumps(j)


def _set(key, value):
    def change(j):
        j[key] = value
    return change


def _alpha_entry(r, c, value):
    def change(j):
        j["alpha"][r][c] = value
    return change


BAD_FILES = [
    ("wrong format", _set("format", "bipedpbc-parameters"), r'"format"'),
    ("wrong version", _set("version", 2), r'"version"'),
    ("version as text", _set("version", "1"), r'"version"'),
    ("alpha 3 rows", lambda j: j["alpha"].pop(), r'"alpha".*4 x 7'),
    ("alpha row of 6", lambda j: j["alpha"][2].pop(), r'"alpha" row 2'),
    ("alpha not an array", _set("alpha", 1.0), r'"alpha"'),
    ("alpha entry text", _alpha_entry(1, 3, "x"), r'"alpha" entries must be numbers'),
    ("alpha entry null", _alpha_entry(0, 2, None), r'"alpha" entries must be numbers'),
    ("theta_plus text", _set("theta_plus", "0.1"), r'"theta_plus" must be a number'),
    ("theta_minus missing", lambda j: j.pop("theta_minus"), r'"theta_minus" is missing'),
    ("theta_minus <= theta_plus", lambda j: j.update(theta_plus=j["theta_minus"], theta_minus=j["theta_plus"]),
     r"theta_minus .* greater than theta_plus"),
    ("theta_minus == theta_plus", lambda j: j.update(theta_minus=j["theta_plus"]), r"theta_minus"),
    ("alpha_0 not relabelled alpha_6", _alpha_entry(2, 0, 0.5), r"alpha_0 is not the relabelled alpha_6"),
    ("parameters missing", lambda j: j.pop("parameters"), r'"parameters"'),
    ("negative mass", lambda j: j["parameters"]["torso"].update(mass=-1.0), r"torso.*mass|mass.*torso"),
    ("parameters field missing", lambda j: j["parameters"]["tibia"].pop("inertia"), r"tibia.inertia"),
    ("unknown key", _set("alfa", 1), r'unknown key "alfa"'),
]


@pytest.mark.parametrize("name,change,pattern", BAD_FILES, ids=[b[0] for b in BAD_FILES])
def test_gait_file_errors(tmp_path, gait, name, change, pattern):
    text = _edit(gait, change)
    with pytest.raises(bp.Error, match=pattern):
        bp.Gait.from_json(text)
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(bp.Error, match=pattern) as info:
        bp.Gait.load(path)
    assert "bad.json" in str(info.value), "the message names the file"
    assert isinstance(info.value, ValueError)


def test_gait_file_io_errors(tmp_path):
    with pytest.raises(bp.Error, match="cannot open gait file") as info:
        bp.Gait.load(tmp_path / "missing.json")
    assert "missing.json" in str(info.value)
    (tmp_path / "broken.json").write_text('{"format": "bipedpbc-gait", "version": 1,')
    with pytest.raises(bp.Error, match="not valid JSON"):
        bp.Gait.load(tmp_path / "broken.json")
    with pytest.raises(bp.Error, match="JSON object"):
        bp.Gait.from_json("[1, 2, 3]")
    with pytest.raises(bp.Error, match="cannot write gait file"):
        bp.Gait.default().save(tmp_path / "no_such_dir" / "g.json")


def test_check_against_and_setters(model):
    g = bp.Gait.default()
    g.check_against(model)
    g.theta_minus += 0.01
    g.validate()  # still a consistent file...
    with pytest.raises(bp.Error, match="swing foot"):
        g.check_against(model)  # ...but the swing foot is no longer on the ground at theta-
    g = bp.Gait.default()
    g.theta_plus -= 0.01
    with pytest.raises(bp.Error, match="theta_plus"):
        g.check_against(model)
    g = bp.Gait.default()
    with pytest.raises(ValueError, match="alpha"):
        g.alpha = np.zeros((4, 6))
    bad = g.alpha.copy()
    bad[1, 4] = np.nan
    with pytest.raises(ValueError, match="alpha"):
        g.alpha = bad
    with pytest.raises(ValueError, match="alpha"):
        g.alpha = [["a"] * 7] * 4
    with pytest.raises(ValueError, match="theta_plus"):
        g.theta_plus = float("nan")
    np.testing.assert_array_equal(g.alpha, bp.Gait.default().alpha)  # the failed sets changed nothing
    # Setting alpha that breaks alpha_0 = relabel(alpha_6) is caught by validate / ZeroDynamics.
    a = g.alpha.copy()
    a[0, 0] += 0.1
    g.alpha = a
    with pytest.raises(bp.Error, match="alpha_0"):
        g.validate()
    with pytest.raises(bp.Error, match="alpha_0"):
        bp.ZeroDynamics(model, g)


# ------------------------------------------------------------------- 8. the optimizer

def _design(model, nodes, panels, **guess):
    spec = DesignSpec(nodes=nodes, panels=panels)
    started = time.perf_counter()
    g = design_gait(model, spec, initial=initial_guess(model, spec, **guess), max_iter=150,
                    progress=lambda s: None)
    return g, time.perf_counter() - started


def _assert_design_verified(model, g):
    checks = verify_gait(model, g)
    failed = {k: v for k, v in checks.items() if not v["ok"]}
    assert not failed, failed
    assert g.period == pytest.approx(0.5, abs=1e-6) and g.step_length == pytest.approx(0.4, abs=1e-6)
    g.check_against(model)
    record = json.loads(g.design_json)
    assert record["optimizer"] == "scipy SLSQP" and record["spec"]["nodes"] == 21


def test_design_converges_from_other_initial_guess(model):
    """The brief's case: a knee-bent, more upright initial guess. SLSQP loses its way before any
    point is feasible and goes on from the least infeasible one it saw (~30 s)."""
    g, _ = _design(model, 21, 16, knee=0.4, torso=0.05, swing_knee_lift=0.9)
    _assert_design_verified(model, g)


def test_design_converges_small_problem(model):
    """A different initial guess that converges on the small problem (~13 s)."""
    g, _ = _design(model, 21, 16, knee=0.4, swing_knee_lift=0.9)  # speed is bench/'s business, not a test's
    _assert_design_verified(model, g)
    assert not np.allclose(g.alpha, bp.Gait.default().alpha, atol=1e-3)  # really a new design


def test_design_impossible_spec_raises(model):
    spec = DesignSpec(period=0.5, step_length=0.4, max_torque=1.0, nodes=21, panels=16)
    with pytest.raises(GaitDesignError, match="infeasible") as info:
        design_gait(model, spec, max_iter=10, progress=lambda s: None)
    assert "violation" in str(info.value)

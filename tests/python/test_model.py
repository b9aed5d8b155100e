"""Physics tests of the C++ biped model, its pH form and the impact map.

The C++ model is compared with the independent SymPy reference (reference_model.py), and its
analytic derivatives with finite differences. States are seeded: q ~ 0.5 N(0, 1), dq ~ N(0, 1).
"""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import bipedpbc as bp
import reference_model as rm

TOL = 1e-10  # C++ vs reference, relative to max(1, largest reference entry)


def assert_close(actual, expected, rtol=TOL, what=""):
    actual = np.asarray(actual, dtype=float)
    expected = np.asarray(expected, dtype=float)
    assert actual.shape == expected.shape, f"{what}: shape {actual.shape} != {expected.shape}"
    scale = max(1.0, float(np.abs(expected).max()))
    err = float(np.abs(actual - expected).max())
    assert err <= rtol * scale, f"{what}: error {err:.3e} > {rtol:.0e} * {scale:.3g}"


@pytest.fixture(scope="module", params=["rabbit", "other"])
def pair(request, other_parameters):
    """(C++ model, reference) for the same parameter set."""
    params = bp.Parameters.rabbit() if request.param == "rabbit" else other_parameters()
    return bp.Model(params), rm.Reference(params)


def random_states(seed, n=8):
    rng = np.random.default_rng(seed)
    return [(0.5 * rng.standard_normal(5), rng.standard_normal(5)) for _ in range(n)]


def fd(f, x, h=1e-6):
    """Central differences of f at x; returns d f / d x_i stacked on the last axis."""
    cols = []
    for i in range(len(x)):
        e = np.zeros(len(x))
        e[i] = h
        cols.append((np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2 * h))
    return np.stack(cols, axis=-1)


def contact_state(ref, rng, rigid=False):
    """A pre-impact state with the swing foot on the ground ahead of the stance foot, moving
    down. Stance leg tilted forward, swing knee bent; q2 solved for swing-foot height 0 on the
    branch where the swing femur is ahead of its lowest position (phi = -q4/2), so the root is
    unique and the foot is ahead.
    rigid=True: mostly a forward rotation about the stance foot (dq ~ e5), as when walking."""
    q1, q3, q4, q5 = np.array([-0.3, 0.1, 0.2, 0.05]) + 0.03 * rng.standard_normal(4)
    q2 = brentq(lambda s: ref.swing_foot([q1, s, q3, q4, q5])[1], q5 + q4 / 2, q5 + 1.2,
               xtol=1e-15)
    q = np.array([q1, q2, q3, q4, q5])
    if rigid:
        dq = np.array([0, 0, 0, 0, 1.0]) + 0.2 * rng.standard_normal(5)
    else:
        dq = rng.standard_normal(5)
    if not rigid and ref.swing_foot_jacobian(q)[1] @ dq > 0:
        dq = -dq  # flipping all velocities flips the foot velocity
    foot, vfoot = ref.swing_foot(q), ref.swing_foot_jacobian(q) @ dq
    assert abs(foot[1]) < 1e-12 and foot[0] > 0.1 and vfoot[1] < 0
    return q, dq


# ---- C++ vs reference -----------------------------------------------------------------------

def test_dynamics_match_reference(pair):
    model, ref = pair
    u = np.array([3.0, -2.0, 1.5, -4.0])
    for q, dq in random_states(1):
        M = ref.mass_matrix(q)
        assert_close(model.mass_matrix(q), M, what="M")
        assert_close(model.mass_matrix_partials(q), ref.mass_matrix_partials(q)[:4], what="dM/dq")
        assert_close(model.coriolis_matrix(q, dq), ref.coriolis_matrix(q, dq), what="C")
        assert_close(model.coriolis_vector(q, dq), ref.coriolis_matrix(q, dq) @ dq, what="C dq")
        assert_close(model.gravity_vector(q), ref.gravity_vector(q), what="G")
        assert_close(model.potential_energy(q), ref.potential_energy(q), what="V")
        assert_close(model.kinetic_energy(q, dq), ref.kinetic_energy(q, dq), what="KE")
        assert_close(model.forward_dynamics(q, dq, u), ref.forward_dynamics(q, dq, u), what="ddq")


def test_kinematics_match_reference(pair):
    model, ref = pair
    for q, dq in random_states(2):
        assert_close(model.theta(q), ref.theta(q), what="theta")
        assert_close(model.theta_gradient(q), ref.theta_gradient(q), what="theta_gradient")
        points, ref_points = model.points(q), ref.points(q)
        assert set(points) == set(rm.POINT_NAMES)
        for name in rm.POINT_NAMES:
            assert_close(points[name], ref_points[name], what=name)
        assert_close(model.hip(q), ref_points["hip"], what="hip")
        assert_close(model.swing_foot(q), ref_points["swing_foot"], what="swing_foot")
        assert_close(model.swing_foot_jacobian(q), ref.swing_foot_jacobian(q), what="J_foot")
        assert_close(model.swing_foot_velocity(q, dq), ref.swing_foot_jacobian(q) @ dq,
                     what="v_foot")
        assert_close(model.center_of_mass(q), ref.center_of_mass(q), what="CoM")
        assert_close(model.center_of_mass_jacobian(q), ref.center_of_mass_jacobian(q), what="J_CoM")
        assert_close(model.angular_momentum(q, dq), ref.angular_momentum(q, dq), what="sigma")


def test_impact_matches_reference(pair):
    model, ref = pair
    rng = np.random.default_rng(3)
    states = [contact_state(ref, rng) for _ in range(4)] + random_states(4, n=4)
    for q, dq in states:
        r, expected = model.impact(q, dq), ref.impact(q, dq)  # impact() raises unless the status is ok
        for field in ("q_plus", "dq_plus", "impulse", "liftoff_velocity"):
            assert_close(getattr(r, field), expected[field], what=field)
        q_plus, dq_plus = model.impact_map(q, dq)
        np.testing.assert_array_equal(q_plus, r.q_plus)
        np.testing.assert_array_equal(dq_plus, r.dq_plus)


def test_theta_conventions(model):
    assert model.theta(np.zeros(5)) == 0.0
    # Straight legs, the whole robot rotated forward by q5: the hip is ahead, theta = q5 > 0.
    assert model.theta([0, 0, 0, 0, 0.1]) == pytest.approx(0.1, abs=1e-15)
    for q, _ in random_states(5):
        # theta = q5 + beta(q1, q3)
        assert model.theta_gradient(q)[4] == pytest.approx(1.0, abs=1e-12)


def test_rabbit_defaults_match_design():
    # The reference's RABBIT set, written out independently of the library; rotors off by default.
    p = bp.Parameters.rabbit()
    for link in ("torso", "femur", "tibia"):
        k = getattr(p, link)
        assert (k.mass, k.length, k.com, k.inertia) == rm.RABBIT[link]
    assert p.gravity == rm.RABBIT["gravity"] and p.rotor_inertia == 0.0
    assert p.total_mass == pytest.approx(32.0)
    np.testing.assert_array_equal(rm.param_vector(p), rm.param_vector(None))


def test_rotor_inertia_adds_reflected_inertia_on_joints():
    p = bp.Parameters()
    p.rotor_inertia, p.gear_ratio = 0.000332, 50.0
    q = random_states(6, n=1)[0][0]
    extra = bp.Model(p).mass_matrix(q) - rm.Reference(p).mass_matrix(q)
    assert_close(extra, np.diag([0.83, 0.83, 0.83, 0.83, 0.0]), rtol=1e-12, what="rotor")


# ---- structure of the Lagrangian dynamics ---------------------------------------------------

def test_mass_matrix_spd_and_independent_of_q5(pair):
    model, _ = pair
    for q, _ in random_states(7):
        M = model.mass_matrix(q)
        np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-14 * np.abs(M).max())
        assert np.linalg.eigvalsh(M).min() > 1e-3
        for shift in (-2.0, 0.7, 3.0):
            np.testing.assert_allclose(model.mass_matrix(q + [0, 0, 0, 0, shift]), M, rtol=0,
                                       atol=1e-13 * np.abs(M).max())


def test_mdot_minus_2c_is_skew(pair):
    model, _ = pair
    h = 1e-6
    for q, dq in random_states(8):
        Mdot = (model.mass_matrix(q + h * dq) - model.mass_matrix(q - h * dq)) / (2 * h)
        N = Mdot - 2 * model.coriolis_matrix(q, dq)
        scale = np.abs(Mdot).max() + 1.0
        assert np.abs(N + N.T).max() < 1e-8 * scale
        # dq' N dq = 0 is what makes the passive dynamics conserve energy.
        assert abs(dq @ N @ dq) < 1e-8 * scale * (dq @ dq)


def test_passive_dynamics_conserve_energy(pair):
    # DOP853 (8th order) at rtol = atol = 1e-11 over 3 s takes a few hundred steps; the robot
    # falls freely about the pinned foot (no ground), reaching ~50 rad/s. Measured drift is
    # ~5e-12 of the energy scale; the bound allows 100 rtol (global error of a few hundred
    # steps at local tolerance rtol), while a modelling error (e.g. a wrong Coriolis term or
    # an asymmetric M) drifts by an O(1) fraction of the scale.
    model, _ = pair
    u0 = np.zeros(4)

    def rhs(t, x):
        return np.concatenate([x[5:], model.forward_dynamics(x[:5], x[5:], u0)])

    for q, dq in random_states(9, n=2):
        sol = solve_ivp(rhs, (0.0, 3.0), np.concatenate([q, dq]), method="DOP853", rtol=1e-11,
                        atol=1e-11)
        assert sol.success
        K = np.array([model.kinetic_energy(x[:5], x[5:]) for x in sol.y.T])
        V = np.array([model.potential_energy(x[:5]) for x in sol.y.T])
        scale = K.max() + np.abs(V).max()
        E = K + V
        assert np.ptp(V) > 0.2 * scale  # the robot really falls and swings
        assert np.abs(E - E[0]).max() < 100 * 1e-11 * scale


def test_derivatives_match_finite_differences(pair):
    model, _ = pair
    rtol = 1e-7  # central differences with h = 1e-6: truncation ~1e-12, rounding ~1e-10
    for q, _ in random_states(10, n=4):
        dM = fd(model.mass_matrix, q)  # (5, 5, 5), last axis = q_i
        assert_close(model.mass_matrix_partials(q), np.moveaxis(dM, -1, 0)[:4], rtol, "dM/dq")
        assert_close(dM[..., 4], np.zeros((5, 5)), rtol, "dM/dq5")
        assert_close(model.gravity_vector(q), fd(model.potential_energy, q), rtol, "G = dV/dq")
        assert_close(model.theta_gradient(q), fd(model.theta, q), rtol, "theta_gradient")
        assert_close(model.swing_foot_jacobian(q), fd(model.swing_foot, q), rtol, "J_foot")
        assert_close(model.center_of_mass_jacobian(q), fd(model.center_of_mass, q), rtol, "J_CoM")


def test_angular_momentum_about_stance_foot(pair):
    # Sign: the reference sums m (z vx - x vz) + I dphi, positive for rotation from +z toward
    # +x, i.e. in the sense of increasing q5 (the robot pitching forward about its foot).
    model, ref = pair
    for q, dq in random_states(11):
        assert_close(model.angular_momentum(q, dq), ref.angular_momentum(q, dq), what="sigma")
    # Upright robot rotating rigidly forward (dq = e5): the hip moves toward +x, sigma = M55 > 0.
    q0, e5 = np.zeros(5), np.array([0, 0, 0, 0, 1.0])
    assert (fd(model.hip, q0) @ e5)[0] > 0
    assert model.angular_momentum(q0, e5) == pytest.approx(model.mass_matrix(q0)[4, 4], rel=1e-14)
    assert model.angular_momentum(q0, e5) > 0


# ---- port-Hamiltonian form ------------------------------------------------------------------

def test_cholesky_factor(pair):
    model, ref = pair
    for q, dq in random_states(12):
        T = model.cholesky_factor(q)
        Minv = np.linalg.inv(ref.mass_matrix(q))
        assert np.all(np.triu(T, 1) == 0) and np.all(np.diag(T) > 0)
        assert_close(T @ T.T, Minv, what="T T' = M^-1")
        # The lower factor with positive diagonal is unique: the Cholesky factor of M^-1.
        assert_close(T, np.linalg.cholesky(Minv), what="T")
        assert_close(model.momenta(q, dq), np.linalg.solve(T, dq), what="p = T^-1 dq")
        assert_close(model.cholesky_factor(q + [0, 0, 0, 0, 1.3]), T, rtol=1e-13, what="T(q5)")


def test_ph_form_structure(pair):
    model, _ = pair
    for q, dq in random_states(13):
        p = model.momenta(q, dq)
        f = model.ph_form(q, p)
        np.testing.assert_array_equal(f.T, model.cholesky_factor(q))
        assert_close(f.grad_V, model.gravity_vector(q), what="grad V")
        assert_close(f.S + f.S.T, np.zeros((5, 5)), rtol=1e-14, what="S skew")
        assert f.dT.shape == (4, 5, 5)
        assert_close(f.dT, np.moveaxis(fd(model.cholesky_factor, q), -1, 0)[:4], 1e-7, "dT")
        # The blocks of hamiltonian.hpp.
        np.testing.assert_array_equal(f.T_aa, f.T[:4, :4])
        np.testing.assert_array_equal(f.T_au, f.T[4, :4])
        assert f.t_uu == f.T[4, 4]
        np.testing.assert_array_equal(f.S_aa, f.S[:4, :4])
        np.testing.assert_array_equal(f.S_au, f.S[:4, 4])
        assert np.all(f.T[:4, 4] == 0)  # why T' B u = [T_aa' u; 0]


def test_ph_dynamics_pointwise(pair):
    # Along the Lagrangian flow, d/dt (T^-1 dq) (central differences along (dq, ddq)) equals dp.
    model, ref = pair
    u = np.array([4.0, -3.0, 2.0, 5.0])
    h = 1e-6
    for q, dq in random_states(14):
        p = model.momenta(q, dq)
        dq_ph, dp = model.ph_dynamics(q, p, u)
        assert_close(dq_ph, dq, rtol=1e-12, what="dq = T p")
        ddq = ref.forward_dynamics(q, dq, u)
        dp_fd = (model.momenta(q + h * dq, dq + h * ddq)
                 - model.momenta(q - h * dq, dq - h * ddq)) / (2 * h)
        assert_close(dp, dp_fd, rtol=1e-7, what="dp")
        f = model.ph_form(q, p)
        expected = -f.T.T @ f.grad_V + f.S @ p + np.concatenate([f.T_aa.T @ u, [0.0]])
        assert_close(dp, expected, rtol=1e-12, what="dp formula")


def test_ph_flow_equals_lagrangian_flow(pair):
    model, _ = pair
    u = np.array([4.0, -3.0, 2.0, 5.0])
    q0, dq0 = random_states(15, n=1)[0]
    t_eval = np.linspace(0.0, 1.0, 21)
    opts = dict(method="DOP853", rtol=1e-11, atol=1e-11, t_eval=t_eval)

    def lagrange(t, x):
        return np.concatenate([x[5:], model.forward_dynamics(x[:5], x[5:], u)])

    def hamilton(t, y):
        return np.concatenate(model.ph_dynamics(y[:5], y[5:], u))

    lag = solve_ivp(lagrange, (0.0, 1.0), np.concatenate([q0, dq0]), **opts)
    ham = solve_ivp(hamilton, (0.0, 1.0), np.concatenate([q0, model.momenta(q0, dq0)]), **opts)
    assert lag.success and ham.success
    for x, y in zip(lag.y.T, ham.y.T):
        assert_close(y[:5], x[:5], rtol=1e-8, what="q(t)")
        assert_close(y[5:], model.momenta(x[:5], x[5:]), rtol=1e-8, what="p(t)")
    assert np.abs(lag.y[:5, -1] - q0).max() > 0.5  # the torque moved the robot


# ---- impact ---------------------------------------------------------------------------------

def test_impact_physics(pair):
    # Checks the C++ result itself; the reference only supplies the extended-coordinate model.
    model, ref = pair
    rng = np.random.default_rng(16)
    mtot = model.parameters.total_mass
    for k in range(6):
        q, dq = contact_state(ref, rng, rigid=k % 2 == 0)
        r = model.impact(q, dq)
        foot = model.swing_foot(q)
        # Extended velocities (q, x0, z0) right after the impact, before relabelling.
        dqe_minus = np.concatenate([dq, [0.0, 0.0]])
        dqe_plus = np.concatenate([bp.Model.relabel(r.dq_plus), r.liftoff_velocity])
        # The striking foot sticks: its velocity J dq+ + (dx0, dz0)+ is zero.
        E = np.hstack([ref.swing_foot_jacobian(q), np.eye(2)])
        assert_close(E @ dqe_plus, np.zeros(2), what="striking foot velocity")
        # After relabelling the old stance foot is the swing foot, at -foot from the new stance.
        assert_close(model.swing_foot(r.q_plus), -foot, what="old stance foot position")
        assert_close(model.swing_foot_velocity(r.q_plus, r.dq_plus), r.liftoff_velocity,
                     what="lift-off velocity")
        # Angular momentum about the impact point is conserved (the impulse acts there).
        sigma_minus = ref.angular_momentum(q, dq, about=foot)
        sigma_plus = ref.angular_momentum(q, dqe_plus[:5], about=foot, foot_velocity=dqe_plus[5:])
        assert_close(sigma_plus, sigma_minus, what="sigma about impact point")
        assert_close(model.angular_momentum(r.q_plus, r.dq_plus), sigma_minus, what="sigma+")
        # Kinetic energy: the new stance foot is at rest, so the model's KE is the true one;
        # the loss is the kinetic energy of the velocity jump (perfectly plastic impact).
        ke_minus, ke_plus = model.kinetic_energy(q, dq), model.kinetic_energy(r.q_plus, r.dq_plus)
        assert_close(ke_plus, ref.kinetic_energy(q, dqe_plus[:5], dqe_plus[5:]), what="KE+")
        jump = dqe_plus - dqe_minus
        assert ke_plus < ke_minus
        assert_close(ke_minus - ke_plus, 0.5 * jump @ ref.extended_mass_matrix(q) @ jump,
                     what="KE loss")
        # Impulse = change of linear momentum, which fixes its order (tangential x, normal z).
        v_com_minus = model.center_of_mass_jacobian(q) @ dq
        v_com_plus = model.center_of_mass_jacobian(r.q_plus) @ r.dq_plus
        assert_close(r.impulse, mtot * (v_com_plus - v_com_minus), what="impulse")
        if k % 2 == 0:
            assert r.impulse[1] > 0  # a foot coming down is pushed up


def test_relabel(model):
    x = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    np.testing.assert_array_equal(bp.Model.relabel(x), [2.0, 1.0, 4.0, 3.0, 5.0])
    for q, _ in random_states(17, n=4):
        np.testing.assert_array_equal(bp.Model.relabel(bp.Model.relabel(q)), q)
        # Relabelling is the same robot seen from the other foot: points shift by -foot.
        foot, before = model.swing_foot(q), model.points(q)
        after = model.points(bp.Model.relabel(q))
        for new, old in [("stance_knee", "swing_knee"), ("swing_knee", "stance_knee"),
                         ("hip", "hip"), ("torso_top", "torso_top"), ("swing_foot", "stance_foot")]:
            assert_close(after[new], before[old] - foot, what=new)


# ---- bad input ------------------------------------------------------------------------------

Q, DQ, U = np.full(5, 0.1), np.full(5, 0.2), np.ones(4)
CALLS = {
    "q": [lambda m, x: m.mass_matrix(x), lambda m, x: m.theta(x), lambda m, x: m.impact(x, DQ),
          lambda m, x: m.cholesky_factor(x), lambda m, x: bp.Model.relabel(x)],
    "dq": [lambda m, x: m.coriolis_matrix(Q, x), lambda m, x: m.kinetic_energy(Q, x),
           lambda m, x: m.impact_map(Q, x), lambda m, x: m.momenta(Q, x)],
    "p": [lambda m, x: m.ph_form(Q, x), lambda m, x: m.ph_dynamics(Q, x, U)],
    "u": [lambda m, x: m.forward_dynamics(Q, DQ, x), lambda m, x: m.ph_dynamics(Q, DQ, x)],
}
CASES = [(name, call) for name, calls in CALLS.items() for call in calls]


@pytest.mark.parametrize("name, call", CASES)
def test_bad_arguments_raise_value_error_naming_them(model, bad_values, name, call):
    n = 4 if name == "u" else 5
    call(model, [0.1] * n)  # a list of floats is fine
    for what, bad in bad_values(n).items():
        with pytest.raises(ValueError, match=rf"^{name}\b") as info:
            call(model, bad)
        if what in ("nan", "inf"):
            assert "NaN or Inf" in str(info.value)


def test_error_is_value_error():
    assert issubclass(bp.Error, ValueError)


@pytest.mark.parametrize("link", ["torso", "femur", "tibia"])
@pytest.mark.parametrize("field, value", [("mass", 0.0), ("mass", -1.0), ("length", 0.0),
                                          ("com", -0.01), ("com", 5.0), ("inertia", -0.1),
                                          ("mass", float("nan")), ("inertia", float("inf"))])
def test_invalid_link_parameters(link, field, value):
    p = bp.Parameters()
    setattr(getattr(p, link), field, value)  # nested assignment must reach p
    assert getattr(getattr(p, link), field) == value or np.isnan(value)
    with pytest.raises(bp.Error, match=rf"{link}\.{field}"):
        p.validate()
    with pytest.raises(bp.Error, match=rf"{link}\.{field}"):
        bp.Model(p)


@pytest.mark.parametrize("field, value, named", [("gravity", -9.81, "gravity"),
                                                 ("rotor_inertia", -1e-4, "rotor.inertia"),
                                                 ("gear_ratio", 0.0, "rotor.gear_ratio")])
def test_invalid_scalar_parameters(field, value, named):
    p = bp.Parameters()
    setattr(p, field, value)
    with pytest.raises(bp.Error, match=named):
        bp.Model(p)


def parameter_document(**changes):
    doc = {"format": "bipedpbc-parameters", "version": 1,
           "torso": {"mass": 12.0, "length": 0.625, "com": 0.24, "inertia": 1.33},
           "femur": {"mass": 6.8, "length": 0.4, "com": 0.11, "inertia": 0.47},
           "tibia": {"mass": 3.2, "length": 0.4, "com": 0.24, "inertia": 0.2},
           "gravity": 9.81, "rotor": {"inertia": 0, "gear_ratio": 50}}
    doc.update(changes)
    return doc


def test_load_valid_file(tmp_path):
    path = tmp_path / "rabbit.json"
    path.write_text(json.dumps(parameter_document()))
    p = bp.Parameters.load(str(path))
    assert p.torso.mass == 12.0 and p.tibia.com == 0.24 and p.total_mass == pytest.approx(32.0)


@pytest.mark.parametrize("text, message", [
    ("{ not json", "not valid JSON"),
    ("[1, 2]", "JSON object"),
    (json.dumps(parameter_document(colour="red")), "unknown parameter colour"),
    (json.dumps(parameter_document(torso={"mass": 12.0, "length": 0.625, "com": 0.24,
                                          "inertia": 1.33, "colour": 1})), r"torso\.colour"),
    (json.dumps(parameter_document(rotor={"inertia": 0, "backlash": 1})), r"rotor\.backlash"),
    (json.dumps(parameter_document(format="other")), '"format"'),
    (json.dumps({k: v for k, v in parameter_document().items() if k != "format"}), '"format"'),
    (json.dumps(parameter_document(version=2)), '"version"'),
    (json.dumps(parameter_document(version="1")), '"version"'),
    (json.dumps({k: v for k, v in parameter_document().items() if k != "femur"}),
     "femur is missing"),
    (json.dumps(parameter_document(tibia={"mass": 3.2, "length": 0.4, "com": 0.24})),
     r"tibia\.inertia is missing"),
    (json.dumps(parameter_document(gravity="9.81")), "gravity must be a number"),
    (json.dumps(parameter_document(femur={"mass": 6.8, "length": 0.4, "com": 0.5,
                                          "inertia": 0.47})),
     r"femur\.com"),
])
def test_load_rejects_bad_files(tmp_path, text, message):
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(bp.Error, match=message) as info:
        bp.Parameters.load(str(path))
    assert str(path) in str(info.value)  # the message says which file


def test_load_missing_file(tmp_path):
    with pytest.raises(bp.Error, match="cannot open"):
        bp.Parameters.load(str(tmp_path / "nowhere.json"))


def test_save_load_round_trip(tmp_path, other_parameters):
    p = other_parameters()
    p.rotor_inertia, p.gear_ratio = 2.5e-4, 40.0
    path = tmp_path / "params.json"
    p.save(str(path))
    doc = json.loads(path.read_text())
    assert doc["format"] == "bipedpbc-parameters" and doc["version"] == 1
    loaded = bp.Parameters.load(str(path))
    for link in ("torso", "femur", "tibia"):
        for field in ("mass", "length", "com", "inertia"):
            assert getattr(getattr(loaded, link), field) == getattr(getattr(p, link), field)
    assert (loaded.gravity, loaded.rotor_inertia, loaded.gear_ratio) == (9.7, 2.5e-4, 40.0)
    assert loaded.to_json() == p.to_json()
    q = random_states(18, n=1)[0][0]
    np.testing.assert_array_equal(bp.Model(loaded).mass_matrix(q), bp.Model(p).mass_matrix(q))


def test_the_cores_sin_cos_and_atan_polynomials_are_the_fit_tools():
    # math.cpp's coefficients come from tools/fit_math_polynomials.py: the tool fits them again
    # (mpmath, which sympy brings) and compares them with the source, bit for bit.
    root = Path(__file__).resolve().parents[2]
    r = subprocess.run([sys.executable, str(root / "tools" / "fit_math_polynomials.py"),
                        "--check", str(root / "cpp" / "src" / "control" / "math.cpp")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr

"""Independent SymPy reference of the planar five-link biped (tests only).

Derived from link geometry, not from the C++ code's D-matrix / phi = A q form:
each link's CoM position and absolute angle is written from the conventions in
cpp/include/bipedpbc/model.hpp, the kinetic energy is summed link by link, and
M (Hessian of the kinetic energy), G = dV/dq and theta' follow by symbolic
differentiation; C comes from the Christoffel symbols of M, whose partials are taken by
complex-step differentiation of the lambdified M (exact to rounding, and it keeps the
derivation at ~3 s). The impact map uses an extended model (q, x0, z0) with the
stance foot free, and a Schur-complement formula rather than the C++ block solve.

Conventions (model.hpp): x forward, z up, stance foot at the origin. Absolute
link angles are measured from the upward vertical, positive toward +x, for the
direction lower end -> upper end of the link:
  stance tibia q5 - q1 + q3, stance femur q5 - q1, torso q5,
  swing femur q5 - q2,       swing tibia q5 - q2 + q4.
Angular momentum is positive in the sense of increasing q5 (rotation from +z
toward +x): for a point r = (x, z) with velocity v, r x v = z*vx - x*vz.
"""
from __future__ import annotations

import numpy as np
import sympy as sp

# Parameter vector order used by every lambdified function.
PARAM_NAMES = ("mT", "lT", "cT", "IT", "mF", "lF", "cF", "IF", "mS", "lS", "cS", "IS", "g")

# RABBIT's parameters, written out here rather than read from the library (docs/files.md shows
# the same set as its example parameter file): (mass, length, com, inertia) per link, gravity.
RABBIT = {
    "torso": (12.0, 0.625, 0.24, 1.33),
    "femur": (6.8, 0.4, 0.11, 0.47),
    "tibia": (3.2, 0.4, 0.24, 0.20),
    "gravity": 9.81,
}

POINT_NAMES = ("stance_foot", "stance_knee", "hip", "torso_top", "swing_knee", "swing_foot")


def param_vector(params=None) -> np.ndarray:
    """Accepts None (RABBIT), a dict like RABBIT, or any object with torso/femur/tibia
    (mass, length, com, inertia) and gravity attributes, e.g. bipedpbc.Parameters. Rotor
    inertia is not part of the reference (it models the rotor-free robot)."""
    if params is None:
        params = RABBIT
    if isinstance(params, dict):
        links = [params[k] for k in ("torso", "femur", "tibia")]
        g = params["gravity"]
    else:
        links = [(k.mass, k.length, k.com, k.inertia)
                 for k in (params.torso, params.femur, params.tibia)]
        g = params.gravity
    return np.array([v for link in links for v in link] + [g], dtype=float)


def _derive():
    q = sp.symbols("q1:6")
    dq = sp.symbols("dq1:6")
    x0, z0, dx0, dz0 = sp.symbols("x0 z0 dx0 dz0")
    mT, lT, cT, IT, mF, lF, cF, IF, mS, lS, cS, IS, g = P = sp.symbols(PARAM_NAMES)
    q1, q2, q3, q4, q5 = q

    def e(phi):  # unit vector of a link pointing from its lower to its upper end
        return sp.Matrix([sp.sin(phi), sp.cos(phi)])

    # Absolute angles: femur = torso angle minus hip flexion, tibia = femur plus knee flexion.
    ph_t1, ph_f1, ph_T = q5 - q1 + q3, q5 - q1, q5
    ph_f2, ph_t2 = q5 - q2, q5 - q2 + q4

    # Points, walking up the stance leg and down the swing leg.
    knee1 = lS * e(ph_t1)
    hip = knee1 + lF * e(ph_f1)
    top = hip + lT * e(ph_T)
    knee2 = hip - lF * e(ph_f2)
    foot2 = knee2 - lS * e(ph_t2)
    points = [sp.zeros(2, 1), knee1, hip, top, knee2, foot2]

    # Links: (mass, inertia, CoM, angle). Tibia CoM is cS from the knee; femur CoM cF below
    # the hip; torso CoM cT above the hip.
    links = [
        (mS, IS, knee1 - cS * e(ph_t1), ph_t1),
        (mF, IF, hip - cF * e(ph_f1), ph_f1),
        (mT, IT, hip + cT * e(ph_T), ph_T),
        (mF, IF, hip - cF * e(ph_f2), ph_f2),
        (mS, IS, knee2 - cS * e(ph_t2), ph_t2),
    ]
    mtot = 2 * mS + 2 * mF + mT

    qv = sp.Matrix(q)
    # Extended coordinates: the whole robot translated by the stance-foot position (x0, z0).
    qe = list(q) + [x0, z0]
    dqe = sp.Matrix(list(dq) + [dx0, dz0])
    p0 = sp.Matrix([x0, z0])
    KE = 0
    V = 0
    for m, I, c, phi in links:
        v = (p0 + c).jacobian(qe) * dqe
        dphi = sum(sp.diff(phi, qi) * dqi for qi, dqi in zip(q, dq))
        KE += m * (v[0] ** 2 + v[1] ** 2) / 2 + I * dphi ** 2 / 2
        V += m * g * c[1]  # potential energy with the stance foot at z = 0
    Me = sp.hessian(KE, list(dqe))  # 7x7 extended mass matrix: KE is quadratic in dqe
    G = sp.Matrix([sp.diff(V, qi) for qi in q])
    theta = sp.atan2(hip[0], hip[1])
    theta_grad = sp.Matrix([sp.diff(theta, qi) for qi in q])
    com = sum((m * c for m, _, c, _ in links), sp.zeros(2, 1)) / mtot

    lam = lambda args, expr: sp.lambdify(args, expr, modules="numpy", cse=True)  # noqa: E731
    qa = [list(q), list(P)]
    return {
        "Me": lam(qa, Me),
        "G": lam(qa, G),
        "V": lam(qa, V),
        "theta": lam(qa, theta),
        "theta_grad": lam(qa, theta_grad),
        "points": lam(qa, sp.Matrix.hstack(*points)),
        "foot_jac": lam(qa, foot2.jacobian(qv)),
        "com": lam(qa, com),
        "com_jac": lam(qa, com.jacobian(qv)),
        # Per-link data for the numeric kinetic energy and angular momentum.
        "link_com": lam(qa, sp.Matrix.hstack(*[c for _, _, c, _ in links])),
        "link_jac": lam(qa, [c.jacobian(qv).tolist() for _, _, c, _ in links]),
        "link_angle_rows": np.array([[float(sp.diff(phi, qi)) for qi in q]
                                     for _, _, _, phi in links]),
        "link_mass": lam([list(P)], [m for m, _, _, _ in links]),
        "link_inertia": lam([list(P)], [I for _, I, _, _ in links]),
    }


_FUNCS: dict | None = None  # lambdified functions, derived once per process


def funcs() -> dict:
    global _FUNCS
    if _FUNCS is None:
        _FUNCS = _derive()
    return _FUNCS


def relabel(x) -> np.ndarray:
    """Swap the legs: q1 <-> q2, q3 <-> q4, q5 kept."""
    x = np.asarray(x, dtype=float)
    return x[[1, 0, 3, 2, 4]]


class Reference:
    """Numeric front end of the symbolic model for one parameter set."""

    def __init__(self, params=None):
        self.p = param_vector(params)
        self.f = funcs()
        self.m = np.array(self.f["link_mass"](self.p), dtype=float)
        self.I = np.array(self.f["link_inertia"](self.p), dtype=float)

    def _call(self, name, q):
        return np.asarray(self.f[name](np.asarray(q, dtype=float).tolist(), self.p), dtype=float)

    def extended_mass_matrix(self, q):
        return self._call("Me", q)

    def mass_matrix(self, q):
        return self._call("Me", q)[:5, :5]

    def mass_matrix_partials(self, q):
        """dM/dq_i, i = 1..5, shape (5, 5, 5), by complex-step differentiation of the symbolic
        M: Im M(q + i h e_i) / h is exact to rounding (no subtraction), and much cheaper than
        differentiating the unsimplified M symbolically."""
        h = 1e-30
        q = np.asarray(q, dtype=complex)
        out = np.empty((5, 5, 5))
        for i in range(5):
            qi = q.copy()
            qi[i] += 1j * h
            out[i] = np.asarray(self.f["Me"](qi.tolist(), self.p), dtype=complex)[:5, :5].imag / h
        return out

    def coriolis_matrix(self, q, dq):
        # Christoffel symbols of the first kind: C_kj = sum_i 1/2 (M_kj,i + M_ki,j - M_ij,k) dq_i.
        d = self.mass_matrix_partials(q)  # d[i, k, j] = dM_kj/dq_i
        dq = np.asarray(dq, dtype=float)
        return 0.5 * (np.einsum("ikj,i->kj", d, dq) + np.einsum("jki,i->kj", d, dq)
                      - np.einsum("kij,i->kj", d, dq))

    def gravity_vector(self, q):
        return self._call("G", q).ravel()

    def potential_energy(self, q):
        return float(self._call("V", q))

    def link_velocities(self, q, dq, foot_velocity=(0.0, 0.0)):
        """CoM velocities (5, 2) and angular rates (5,) of the links (stance tibia, stance
        femur, torso, swing femur, swing tibia); the stance foot moves with foot_velocity."""
        J = self._call("link_jac", q)  # (5 links, 2, 5)
        v = J @ np.asarray(dq, dtype=float) + np.asarray(foot_velocity, dtype=float)
        return v, self.f["link_angle_rows"] @ np.asarray(dq, dtype=float)

    def kinetic_energy(self, q, dq, foot_velocity=(0.0, 0.0)):
        """sum 1/2 m |v|^2 + 1/2 I dphi^2, straight from the link velocities."""
        v, w = self.link_velocities(q, dq, foot_velocity)
        return float(0.5 * self.m @ np.sum(v * v, axis=1) + 0.5 * self.I @ (w * w))

    def angular_momentum(self, q, dq, about=(0.0, 0.0), foot_velocity=(0.0, 0.0)):
        """sum m (r - about) x v + I dphi, with r x v = z vx - x vz: positive toward +x (the
        sense of increasing q5). The stance foot is at the origin, moving with foot_velocity."""
        r = self._call("link_com", q).T - np.asarray(about, dtype=float)  # (5, 2)
        v, w = self.link_velocities(q, dq, foot_velocity)
        return float(self.m @ (r[:, 1] * v[:, 0] - r[:, 0] * v[:, 1]) + self.I @ w)

    def theta(self, q):
        return float(self._call("theta", q))

    def theta_gradient(self, q):
        return self._call("theta_grad", q).ravel()

    def points(self, q):
        P = self._call("points", q)
        return {name: P[:, i] for i, name in enumerate(POINT_NAMES)}

    def swing_foot(self, q):
        return self.points(q)["swing_foot"]

    def swing_foot_jacobian(self, q):
        return self._call("foot_jac", q)

    def center_of_mass(self, q):
        return self._call("com", q).ravel()

    def center_of_mass_jacobian(self, q):
        return self._call("com_jac", q)

    def forward_dynamics(self, q, dq, u):
        rhs = -self.coriolis_matrix(q, dq) @ np.asarray(dq, float) - self.gravity_vector(q)
        rhs[:4] += u
        return np.linalg.solve(self.mass_matrix(q), rhs)

    def impact(self, q, dq):
        """Rigid impact of the swing foot in extended coordinates (q, x0, z0).

        Me (dqe+ - dqe-) = E' F, E dqe+ = 0 with E = d(swing foot)/dqe = [J, I2], solved by
        eliminating F: F = -(E Me^-1 E')^-1 E dqe-. Returns the relabelled state and, for
        further checks, the extended velocities before relabelling."""
        Me = self.extended_mass_matrix(q)
        E = np.hstack([self.swing_foot_jacobian(q), np.eye(2)])
        dqe_minus = np.concatenate([np.asarray(dq, float), [0.0, 0.0]])
        MiEt = np.linalg.solve(Me, E.T)
        F = -np.linalg.solve(E @ MiEt, E @ dqe_minus)
        dqe_plus = dqe_minus + MiEt @ F
        return {
            "q_plus": relabel(q),
            "dq_plus": relabel(dqe_plus[:5]),
            "impulse": F,  # (tangential x, normal z) on the striking foot
            "liftoff_velocity": dqe_plus[5:],  # old stance foot, right after the impact
            "dqe_plus": dqe_plus,
            "dqe_minus": dqe_minus,
        }

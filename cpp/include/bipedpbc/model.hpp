#pragma once
// The planar five-link biped in single support (stance foot pinned at the origin).
//
// Coordinates (docs/conventions.md has the figure): q = (q1, q2, q3, q4, q5),
//   q1, q2  hip angles of the stance / swing femur relative to the torso (flexion positive:
//           the knee moves forward of the torso line),
//   q3, q4  knee angles of the stance / swing leg (flexion positive; > 0 is the physical bend),
//   q5      absolute torso angle from the upward vertical, positive leaning forward (+x).
// Every link's absolute angle phi (the direction from its lower to its upper end, from the
// upward vertical, positive toward +x) is linear in q: phi = A q, with
//   phi_stance_tibia = q5 - q1 + q3, phi_stance_femur = q5 - q1, phi_torso = q5,
//   phi_swing_femur  = q5 - q2,      phi_swing_tibia  = q5 - q2 + q4.
// Swing phase: M(q_a) ddq + C(q, dq) dq + G(q) = B u, B = [I4; 0].
#include <array>

#include "bipedpbc/errors.hpp"
#include "bipedpbc/parameters.hpp"
#include "bipedpbc/types.hpp"

namespace bipedpbc {

/// Named points of the robot, (x, z) with the stance foot at the origin.
struct Points {
  Vec2 stance_foot, stance_knee, hip, torso_top, swing_knee, swing_foot;
};

/// Result of the rigid impact of the swing foot, after relabelling (old swing leg = new stance).
struct ImpactResult {
  Vec5 q_plus;             ///< relabelled configuration (5)
  Vec5 dq_plus;            ///< relabelled velocities right after the impact (5)
  Vec2 impulse;            ///< ground impulse on the striking foot (tangential x, normal z), N s
  Vec2 liftoff_velocity;   ///< velocity of the old stance foot right after the impact (x, z), m/s
  Status status = Status::kOk;
};

class Model {
 public:
  /// Validates the parameters (throws Error naming the bad field).
  explicit Model(const Parameters& parameters = Parameters::rabbit());

  static Model rabbit() { return Model(Parameters::rabbit()); }
  const Parameters& parameters() const noexcept { return params_; }
  /// The constant matrix A of phi = A q (rows: stance tibia, stance femur, torso, swing femur,
  /// swing tibia).
  const Mat5& angle_map() const noexcept { return A_; }

  // ---- kinematics ------------------------------------------------------------------------
  Vec5 absolute_angles(const Vec5& q) const noexcept { return A_ * q; }
  Points points(const Vec5& q) const noexcept;
  Vec2 hip(const Vec5& q) const noexcept;
  Vec2 swing_foot(const Vec5& q) const noexcept;
  /// d(swing foot position)/dq (2x5); the foot velocity is J dq.
  Mat25 swing_foot_jacobian(const Vec5& q) const noexcept;
  Vec2 swing_foot_velocity(const Vec5& q, const Vec5& dq) const noexcept;
  Vec2 center_of_mass(const Vec5& q) const noexcept;
  Mat25 center_of_mass_jacobian(const Vec5& q) const noexcept;
  /// CoM acceleration (x, z) for joint accelerations ddq (5).
  Vec2 center_of_mass_acceleration(const Vec5& q, const Vec5& dq, const Vec5& ddq) const noexcept;
  /// Ground reaction force (tangential x, normal z) on the stance foot in single support:
  /// F = m_total (CoM acceleration + g e_z).
  Vec2 stance_force(const Vec5& q, const Vec5& dq, const Vec5& ddq) const noexcept;
  /// theta(q): angle from the upward vertical to the line stance foot -> hip, positive when the
  /// hip is ahead (+x) of the stance foot. theta = q5 + beta(q1, q3), so d theta/d q5 = 1.
  double theta(const Vec5& q) const noexcept;
  Vec5 theta_gradient(const Vec5& q) const noexcept;
  /// v' (d^2 theta/dq^2) v: the second derivative of theta along direction v (5). With it,
  /// d^2 theta/dt^2 = theta_gradient(q) . ddq + theta_curvature(q, dq).
  double theta_curvature(const Vec5& q, const Vec5& v) const noexcept;

  // ---- dynamics --------------------------------------------------------------------------
  /// M(q_a) (5x5), symmetric positive definite; independent of q5.
  Mat5 mass_matrix(const Vec5& q) const noexcept;
  /// dM/dq_i for i = 1..4 (dM/dq5 = 0), in dM[0..3].
  void mass_matrix_partials(const Vec5& q, std::array<Mat5, 4>& dM) const noexcept;
  /// Coriolis/centrifugal matrix C(q, dq) (5x5) with dM/dt - 2C skew-symmetric.
  Mat5 coriolis_matrix(const Vec5& q, const Vec5& dq) const noexcept;
  /// C(q, dq) dq (5), cheaper than forming C.
  Vec5 coriolis_vector(const Vec5& q, const Vec5& dq) const noexcept;
  /// G(q) = dV/dq (5).
  Vec5 gravity_vector(const Vec5& q) const noexcept;
  double kinetic_energy(const Vec5& q, const Vec5& dq) const noexcept;
  double potential_energy(const Vec5& q) const noexcept;
  double energy(const Vec5& q, const Vec5& dq) const noexcept {
    return kinetic_energy(q, dq) + potential_energy(q);
  }
  /// Angular momentum about the stance foot, positive in the sense of increasing q5 (toward +x):
  /// sigma = (M dq)_5, since q5 rotates the whole robot rigidly about the foot.
  double angular_momentum(const Vec5& q, const Vec5& dq) const noexcept;
  /// ddq from M ddq = B u - C dq - G. Returns kNotPositiveDefinite if M cannot be factored.
  Status forward_dynamics(const Vec5& q, const Vec5& dq, const Vec4& u, Vec5& ddq) const noexcept;
  /// The same, and the ground force on the stance foot that goes with it (stance_force()).
  Status forward_dynamics(const Vec5& q, const Vec5& dq, const Vec4& u, Vec5& ddq,
                          Vec2& stance_force) const noexcept;
  /// ddq and its time derivative dddq along the motion with u held (the jerk).
  Status jerk(const Vec5& q, const Vec5& dq, const Vec4& u, Vec5& ddq, Vec5& dddq) const noexcept;
  /// What a step of the joint torques from u_before to u_after does at (q, dq), u held on both
  /// sides: the acceleration and stance force after it, and the jumps of the time derivatives
  /// x', x'' and x''' of x = (q, dq) (positions first, then velocities). The jumps of x' and x''
  /// are exact (M ddq + h = B u and its time derivative are affine in u); the velocity part of
  /// the x''' jump is a forward difference of the jerk along the two motions that leave x.
  struct TorqueStep {
    Vec5 ddq = Vec5::Zero();
    Vec2 stance_force = Vec2::Zero();
    Vec10 d1 = Vec10::Zero(), d2 = Vec10::Zero(), d3 = Vec10::Zero();
    Status status = Status::kOk;  ///< kNotPositiveDefinite if M cannot be factored
  };
  TorqueStep torque_step(const Vec5& q, const Vec5& dq, const Vec4& u_before,
                         const Vec4& u_after) const noexcept;

  // ---- impact ----------------------------------------------------------------------------
  /// Rigid impact of the swing foot at (q, dq): the striking foot sticks, the old stance foot is
  /// released; the result is relabelled. Validity data (impulse, lift-off velocity) is returned
  /// for the caller to judge; status is kNotFinite if the impact system is singular.
  ImpactResult impact(const Vec5& q, const Vec5& dq) const noexcept;
  /// Relabelling: swap the legs (q1 <-> q2, q3 <-> q4), keep q5. Involutive.
  static Vec5 relabel(const Vec5& q) noexcept;

 private:
  // Internal fast paths, not API. Every hot function computes the sines and cosines of phi once
  // (trig()) and evaluates its terms from them with the *_at helpers; the pH form
  // (hamiltonian.cpp) and the control laws (controllers.cpp) do the same through these friends.
  friend struct PhFormTerms;
  friend struct ControlTerms;

  struct Trig {
    Vec5 s, c;  // sin and cos of the absolute angles phi
  };
  Trig trig(const Vec5& q) const noexcept;
  /// Only s[0..1], c[0..1] (the stance leg, all that the hip and theta need); the rest are 0.
  static Trig hip_trig(const Vec5& q) noexcept;
  Mat25 point_jacobian(const Vec5& coeff, const Trig& t) const noexcept;
  Vec2 point_position(const Vec5& coeff, const Trig& t) const noexcept;

  // The public dynamics and theta functions, from precomputed trig().
  Mat5 mass_matrix_at(const Trig& t) const noexcept;
  void mass_matrix_partials_at(const Trig& t, std::array<Mat5, 4>& dM) const noexcept;
  /// dM/dt = sum_i dM/dq_i dq_i, with one congruence instead of four.
  Mat5 mass_matrix_rate_at(const Trig& t, const Vec5& dq) const noexcept;
  Vec5 coriolis_vector_at(const Trig& t, const Vec5& dq) const noexcept;
  Vec5 gravity_vector_at(const Trig& t) const noexcept;
  /// C dq + G.
  Vec5 bias_forces_at(const Trig& t, const Vec5& dq) const noexcept;
  /// m_total times the CoM acceleration, and the stance force m_total (c'' + g e_z).
  Vec2 weighted_com_acceleration_at(const Trig& t, const Vec5& dq, const Vec5& ddq) const noexcept;
  Vec2 stance_force_at(const Trig& t, const Vec5& dq, const Vec5& ddq) const noexcept;
  /// theta, its gradient and its curvature v' Hess v from the stance-leg entries of t.
  struct ThetaTerms {
    double theta;
    Vec5 grad;
    double curvature;
  };
  ThetaTerms theta_terms_at(const Trig& t, const Vec5& v) const noexcept;
  /// D_jk sin(phi_j - phi_k) (antisymmetric).
  Mat5 sine_weights(const Trig& t) const noexcept;

  // The constant map A (A_ below) without multiplications: phi = A q, A' v and A' X A.
  // A_ stays the documented source; the constructor checks these against it (debug builds).
  static Vec5 angles(const Vec5& q) noexcept;
  static Vec5 angles_transpose(const Vec5& v) noexcept;
  static Mat5 congruence(const Mat5& X) noexcept;

  /// M = L D L' for a 5x5 SPD matrix (the square-root-free Cholesky factorization): L unit lower
  /// triangular (its strict lower triangle is stored), D = diag(1 / inv_d). Only the lower
  /// triangle of M is read.
  struct Ldlt {
    Mat5 L;
    Vec5 inv_d;
  };
  /// false if a pivot d_k is <= 0 (the test of Eigen::LLT, whose pivots before the square root
  /// are the same d_k).
  static bool ldlt(const Mat5& M, Ldlt& f) noexcept;
  /// x with M x = b.
  static Vec5 ldlt_solve(const Ldlt& f, const Vec5& b) noexcept;
  /// ddq from M ddq = B u - h at trig(q) = t; f receives the factorization of M.
  Status forward_dynamics_at(const Trig& t, const Vec5& dq, const Vec4& u, Vec5& ddq, Ldlt& f) const noexcept;
  /// The same with M already factored (f), and the jerk from t, f, Sd = sine_weights(t), dq, ddq.
  Vec5 acceleration_at(const Trig& t, const Ldlt& f, const Vec5& dq, const Vec4& u) const noexcept;
  Vec5 jerk_at(const Trig& t, const Ldlt& f, const Mat5& Sd, const Vec5& dq, const Vec5& ddq) const noexcept;
  /// The terms of (dM/dt) ddq + dh/dt linear in ddq, from Sd, A dq, A ddq, and the others, from
  /// t and A dq (model.cpp).
  static Vec5 rate_terms_linear_in_ddq(const Mat5& Sd, const Vec5& dphi, const Vec5& ddphi) noexcept;
  Vec5 rate_terms_free_of_ddq(const Trig& t, const Vec5& dphi) const noexcept;

  Parameters params_;
  Mat5 A_;        // phi = A q
  Mat5 D_;        // M_phi = D o cos(phi_j - phi_k) + diag(I)
  Vec5 I_;        // link inertias about their CoM, in phi order
  Vec5 b_;        // V = g * sum_k b_k cos(phi_k)
  Vec5 rotor_;    // reflected rotor inertia on the joints (diagonal of M)
  // Coefficients of the named points: position = sum_k coeff_k (sin phi_k, cos phi_k).
  Vec5 knee1_, hip_, top_, knee2_, foot2_;
};

}  // namespace bipedpbc

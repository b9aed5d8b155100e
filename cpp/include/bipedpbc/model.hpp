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

#include "bipedpbc/status.hpp"
#include "bipedpbc/factorizations.hpp"
#include "bipedpbc/parameters.hpp"
#include "bipedpbc/types.hpp"

namespace bipedpbc {

/// Named points of the robot, (x, z) with the stance foot at the origin.
struct Points {
  Vec2 stance_foot, stance_knee, hip, torso_top, swing_knee, swing_foot;
};

/// Result of the rigid impact of the swing foot, after relabelling (old swing leg = new stance).
struct ImpactResult {
  VecQ q_plus;             ///< relabelled configuration (5)
  VecQ dq_plus;            ///< relabelled velocities right after the impact (5)
  Vec2 impulse;            ///< ground impulse on the striking foot (tangential x, normal z), N s
  Vec2 liftoff_velocity;   ///< velocity of the old stance foot right after the impact (x, z), m/s
};

/// Sines and cosines of the absolute link angles phi = A q (Model::angle_map() gives the
/// order): evaluated once per state and shared by every term computed there.
template <int N>
struct BasicLinkTrig {
  VecN<N> s, c;
};
using LinkTrig = BasicLinkTrig<kDof>;

template <int N>
struct BasicModelTerms;
using ModelTerms = BasicModelTerms<kDof>;

class Model {
 public:
  static constexpr int kDof = bipedpbc::kDof;  // as RobotModel<N>'s, for code written for both
  using Impact = ImpactResult;
  /// RABBIT.
  Model() noexcept { setup(Parameters::rabbit()); }
  /// Validates the parameters (throws Error naming the bad field; full library).
  explicit Model(const Parameters& parameters);
  /// The embedded way: kInvalidArgument (and the model unchanged) unless parameters.check() passes.
  Status init(const Parameters& parameters) noexcept;

  static Model rabbit() noexcept { return Model(); }
  const Parameters& parameters() const noexcept { return params_; }
  /// The constant matrix A of phi = A q (rows: stance tibia, stance femur, torso, swing femur,
  /// swing tibia).
  const MatQ& angle_map() const noexcept { return A_; }

  // ---- kinematics ------------------------------------------------------------------------
  VecQ absolute_angles(const VecQ& q) const noexcept { return A_ * q; }
  Points points(const VecQ& q) const noexcept;
  Vec2 hip(const VecQ& q) const noexcept;
  Vec2 swing_foot(const VecQ& q) const noexcept;
  /// d(swing foot position)/dq (2x5); the foot velocity is J dq.
  Mat2Q swing_foot_jacobian(const VecQ& q) const noexcept;
  Vec2 swing_foot_velocity(const VecQ& q, const VecQ& dq) const noexcept;
  Vec2 center_of_mass(const VecQ& q) const noexcept;
  Mat2Q center_of_mass_jacobian(const VecQ& q) const noexcept;
  /// CoM acceleration (x, z) for joint accelerations ddq (5).
  Vec2 center_of_mass_acceleration(const VecQ& q, const VecQ& dq, const VecQ& ddq) const noexcept;
  /// Ground reaction force (tangential x, normal z) on the stance foot in single support:
  /// F = m_total (CoM acceleration + g e_z).
  Vec2 stance_force(const VecQ& q, const VecQ& dq, const VecQ& ddq) const noexcept;
  /// theta(q): angle from the upward vertical to the line stance foot -> hip, positive when the
  /// hip is ahead (+x) of the stance foot. theta = q5 + beta(q1, q3), so d theta/d q5 = 1.
  double theta(const VecQ& q) const noexcept;
  VecQ theta_gradient(const VecQ& q) const noexcept;
  /// v' (d^2 theta/dq^2) v: the second derivative of theta along direction v (5). With it,
  /// d^2 theta/dt^2 = theta_gradient(q) . ddq + theta_curvature(q, dq).
  double theta_curvature(const VecQ& q, const VecQ& v) const noexcept;

  // ---- dynamics --------------------------------------------------------------------------
  /// M(q_a) (5x5), symmetric positive definite; independent of q5.
  MatQ mass_matrix(const VecQ& q) const noexcept;
  /// dM/dq_i for i = 1..4 (dM/dq5 = 0), in dM[0..3].
  void mass_matrix_partials(const VecQ& q, std::array<MatQ, kActuated>& dM) const noexcept;
  /// Coriolis/centrifugal matrix C(q, dq) (5x5) with dM/dt - 2C skew-symmetric.
  MatQ coriolis_matrix(const VecQ& q, const VecQ& dq) const noexcept;
  /// C(q, dq) dq (5), cheaper than forming C.
  VecQ coriolis_vector(const VecQ& q, const VecQ& dq) const noexcept;
  /// G(q) = dV/dq (5).
  VecQ gravity_vector(const VecQ& q) const noexcept;
  double kinetic_energy(const VecQ& q, const VecQ& dq) const noexcept;
  double potential_energy(const VecQ& q) const noexcept;
  double energy(const VecQ& q, const VecQ& dq) const noexcept {
    return kinetic_energy(q, dq) + potential_energy(q);
  }
  /// Angular momentum about the stance foot, positive in the sense of increasing q5 (toward +x):
  /// sigma = (M dq)_5, since q5 rotates the whole robot rigidly about the foot.
  double angular_momentum(const VecQ& q, const VecQ& dq) const noexcept;
  /// ddq from M ddq = B u - C dq - G. Returns kNotPositiveDefinite if M cannot be factored.
  Status forward_dynamics(const VecQ& q, const VecQ& dq, const VecU& u, VecQ& ddq) const noexcept;
  /// The same, and the ground force on the stance foot that goes with it (stance_force()).
  Status forward_dynamics(const VecQ& q, const VecQ& dq, const VecU& u, VecQ& ddq,
                          Vec2& stance_force) const noexcept;
  /// ddq and its time derivative dddq along the motion with u held (the jerk).
  Status jerk(const VecQ& q, const VecQ& dq, const VecU& u, VecQ& ddq, VecQ& dddq) const noexcept;
  /// What a step of the joint torques from u_before to u_after does at (q, dq), u held on both
  /// sides: the acceleration and stance force after it, and the jumps of the time derivatives
  /// x', x'' and x''' of x = (q, dq) (positions first, then velocities). The jumps of x' and x''
  /// are exact (M ddq + h = B u and its time derivative are affine in u), and so is that of x'''
  /// (the snap equation's terms that change with u, written out: no second evaluation).
  struct TorqueStep {
    VecQ ddq = VecQ::Zero();
    Vec2 stance_force = Vec2::Zero();
    VecX d1 = VecX::Zero(), d2 = VecX::Zero(), d3 = VecX::Zero();
  };
  /// kNotPositiveDefinite if M cannot be factored, kNotFinite if a jump is not finite.
  Status torque_step(const VecQ& q, const VecQ& dq, const VecU& u_before, const VecU& u_after,
                     TorqueStep& out) const noexcept;
  /// The same from terms at (q, dq) with kTorqueStep (at least).
  Status torque_step_at(const ModelTerms& terms, const VecQ& dq, const VecU& u_before, const VecU& u_after,
                        TorqueStep& out) const noexcept;

  // ---- impact ----------------------------------------------------------------------------
  /// Rigid impact of the swing foot at (q, dq): the striking foot sticks, the old stance foot is
  /// released; the result is relabelled. Validity data (impulse, lift-off velocity) is returned
  /// for the caller to judge. kNotFinite if the impact system is singular.
  Status impact(const VecQ& q, const VecQ& dq, ImpactResult& out) const noexcept;
  /// Relabelling: swap the legs (q1 <-> q2, q3 <-> q4), keep q5. Involutive.
  static VecQ relabel(const VecQ& q) noexcept;

  // ---- terms at one state, for callers that evaluate several -------------------------------
  // Every hot function above computes trig() once and evaluates its terms from it; these are
  // the same terms from a trig() the caller already has (the pH form, the control laws and the
  // simulator's root functions share one per state).
  LinkTrig trig(const VecQ& q) const noexcept;
  /// Only s[0..1], c[0..1] (the stance leg, all that the hip and theta need); the rest are 0.
  static LinkTrig hip_trig(const VecQ& q) noexcept;
  /// The terms `need` (ModelTerms::Need flags, or-ed) at (q, dq); the trig always.
  ModelTerms terms(const VecQ& q, const VecQ& dq, unsigned need) const noexcept;
  /// Adds to m, the terms `have` of (q, dq) (m.trig set), those `need` adds: the same bits as
  /// terms(q, dq, have | need). `need` with kMassFactor but `have` with kMass only factors m.M.
  void complete_terms(ModelTerms& m, const VecQ& dq, unsigned have, unsigned need) const noexcept;
  /// ddq from M ddq = B u - bias with the factor and the bias of m (kBias | kMassFactor, factored).
  static VecQ acceleration_at(const ModelTerms& m, const VecU& u) noexcept;
  Points points_at(const LinkTrig& t) const noexcept;
  MatQ mass_matrix_at(const LinkTrig& t) const noexcept;
  void mass_matrix_partials_at(const LinkTrig& t, std::array<MatQ, kActuated>& dM) const noexcept;
  /// dM/dt = sum_i dM/dq_i dq_i, with one congruence instead of four.
  MatQ mass_matrix_rate_at(const LinkTrig& t, const VecQ& dq) const noexcept;
  /// The same from the sine weights Sd = sine_weights(t).
  static MatQ mass_matrix_rate_at(const MatQ& Sd, const VecQ& dq) noexcept;
  VecQ coriolis_vector_at(const LinkTrig& t, const VecQ& dq) const noexcept;
  VecQ gravity_vector_at(const LinkTrig& t) const noexcept;
  /// C dq + G.
  VecQ bias_forces_at(const LinkTrig& t, const VecQ& dq) const noexcept;
  /// The same with the sine weights Sd = sine_weights(t) at hand.
  VecQ bias_forces_at(const LinkTrig& t, const MatQ& Sd, const VecQ& dq) const noexcept;
  /// m_total times the CoM acceleration, and the stance force m_total (c'' + g e_z).
  Vec2 weighted_com_acceleration_at(const LinkTrig& t, const VecQ& dq, const VecQ& ddq) const noexcept;
  Vec2 stance_force_at(const LinkTrig& t, const VecQ& dq, const VecQ& ddq) const noexcept;
  /// theta, its gradient and its curvature v' Hess v from the stance-leg entries of t.
  struct ThetaTerms {
    double theta;
    VecQ grad;
    double curvature;
  };
  ThetaTerms theta_terms_at(const LinkTrig& t, const VecQ& v) const noexcept;
  /// theta alone from the stance-leg entries of t.
  double theta_at(const LinkTrig& t) const noexcept;
  /// Sd_jk = D_jk sin(phi_j - phi_k) (antisymmetric): dM_phi/dq_i = Sd D_i - D_i Sd with
  /// D_i = diag(A e_i), so the partials of M need Sd and products with A only.
  MatQ sine_weights(const LinkTrig& t) const noexcept;
  /// ddq from M ddq = B u - h at trig(q) = t; f receives the factorization of M.
  Status forward_dynamics_at(const LinkTrig& t, const VecQ& dq, const VecU& u, VecQ& ddq,
                             Ldlt<kDof>& f) const noexcept;
  /// The same with M already factored (f).
  VecQ acceleration_at(const LinkTrig& t, const Ldlt<kDof>& f, const VecQ& dq, const VecU& u) const noexcept;
  /// The jerk from t, f, Sd = sine_weights(t), dq, ddq.
  VecQ jerk_at(const LinkTrig& t, const Ldlt<kDof>& f, const MatQ& Sd, const VecQ& dq, const VecQ& ddq) const noexcept;

  // The constant map A (angle_map()) without multiplications: phi = A q, A' v and A' X A.
  // angle_map() stays the documented source; the constructor checks these against it (debug
  // builds). They hard-code RABBIT's A: the five-link specialization.
  // Inline: the hot paths call them on columns and rows many times a step. A is
  //      q1  q2  q3  q4  q5
  //     -1,  0,  1,  0,  1    stance tibia  (phi index 0)
  //     -1,  0,  0,  0,  1    stance femur  (1)
  //      0,  0,  0,  0,  1    torso         (2)
  //      0, -1,  0,  0,  1    swing femur   (3)
  //      0, -1,  0,  1,  1    swing tibia   (4)
  static VecQ angles(const VecQ& q) noexcept {
    VecQ phi;
    phi[1] = q[4] - q[0];
    phi[0] = phi[1] + q[2];
    phi[2] = q[4];
    phi[3] = q[4] - q[1];
    phi[4] = phi[3] + q[3];
    return phi;
  }
  static VecQ angles_transpose(const VecQ& v) noexcept {
    VecQ r;
    r << -v[0] - v[1], -v[3] - v[4], v[0], v[4], v.sum();
    return r;
  }
  static MatQ congruence(const MatQ& X) noexcept;

 private:
  void setup(const Parameters& parameters) noexcept;  // the constants of the equations
  Mat2Q point_jacobian(const VecQ& coeff, const LinkTrig& t) const noexcept;
  /// ddq = M^-1 (B u - bias) with M factored in f.
  static VecQ solve_dynamics(const Ldlt<kDof>& f, const VecQ& bias, const VecU& u) noexcept;
  Vec2 point_position(const VecQ& coeff, const LinkTrig& t) const noexcept;
  // mass_matrix_at and sine_weights written into the caller's matrix (complete_terms' own, with no
  // copy of a returned one).
  void mass_matrix_into(const LinkTrig& t, MatQ& M) const noexcept;
  void sine_weights_into(const LinkTrig& t, MatQ& Sd) const noexcept;
  /// The terms of (dM/dt) ddq + dh/dt linear in ddq, from Sd, A dq, A ddq, and the others, from
  /// t and A dq (model.cpp).
  static VecQ rate_terms_linear_in_ddq(const MatQ& Sd, const VecQ& dphi, const VecQ& ddphi) noexcept;
  VecQ rate_terms_free_of_ddq(const LinkTrig& t, const VecQ& dphi) const noexcept;
  /// A' times the jump of the snap equation's rest terms when the torque steps (model.cpp).
  VecQ snap_jump_terms(const LinkTrig& t, const MatQ& Sd, const VecQ& w, const VecQ& a_after, const VecQ& a_before,
                       const VecQ& alpha, const VecQ& beta) const noexcept;

  Parameters params_;
  MatQ A_;        // phi = A q
  MatQ D_;        // M_phi = D o cos(phi_j - phi_k) + diag(I)
  VecQ I_;        // link inertias about their CoM, in phi order
  VecQ b_;        // V = g * sum_k b_k cos(phi_k)
  VecQ rotor_;    // reflected rotor inertia on the joints (diagonal of M)
  // Coefficients of the named points: position = sum_k coeff_k (sin phi_k, cos phi_k).
  VecQ knee1_, hip_, top_, knee2_, foot2_;
};

/// Which terms a caller needs (or-ed flags; BasicModelTerms<N>::kTheta and so on).
struct TermNeeds {
  enum Need : unsigned {
    kTheta = 1u,         ///< theta, dtheta, theta_grad, theta_curvature
    kBias = 2u,          ///< bias = C(q, dq) dq + G(q)
    kMass = 4u,          ///< M
    kMassFactor = 12u,   ///< M and its L D L' factorization (mass_factored says if it exists)
    kMassRate = 16u,     ///< dM = dM/dt
    kSineWeights = 32u,  ///< Sd = Model::sine_weights
    kGravity = 64u,      ///< gravity = G(q)
    kTorqueStep = kBias | kMassFactor | kSineWeights,  ///< what Model::torque_step_at reads
  };
};

/// The model's terms at one state (q, dq), from one evaluation of the link trigonometry: the
/// control laws, the pH form and the simulator build one (Model::terms, RobotModel::terms) and
/// read what they asked for. Terms not asked for are left unset (trig is always set).
template <int N>
struct BasicModelTerms : TermNeeds {
  BasicLinkTrig<N> trig;
  double theta = 0, dtheta = 0;
  VecN<N> theta_grad;      ///< d theta / dq
  double theta_curvature = 0;  ///< dq' Hess(theta) dq
  VecN<N> bias, gravity;
  MatN<N> M, dM, Sd;
  Ldlt<N> mass_factor;
  bool mass_factored = false;
};

}  // namespace bipedpbc

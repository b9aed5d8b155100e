#pragma once
// The model of any planar point-foot biped of robot.hpp with N = 2k + 1 degrees of freedom, in
// single support (stance foot pinned at the origin), on fixed-size Eigen types. The equations are
// Model's (docs/model.md): each CoM is a sum of link vectors, c_i = sum_k a_ik (sin phi_k,
// cos phi_k), phi = A q, so M = A' (D o cos(phi_j - phi_k) + diag(I)) A with D = a' diag(m) a,
// and C = A' Sd diag(A dq) A with Sd_jk = D_jk sin(phi_j - phi_k). Only the constants differ.
//
// Compiled for N = 3, 5 and 7 (robot_model.cpp). Model stays RABBIT's hand-tuned five-link
// specialization, which the rest of the library runs on; tests check RobotModel<5> against it.
// After construction nothing allocates and nothing throws.
#include <array>

#include <Eigen/Core>

#include "bipedpbc/hamiltonian.hpp"
#include "bipedpbc/model.hpp"
#include "bipedpbc/robot.hpp"
#include "bipedpbc/status.hpp"
#include "bipedpbc/types.hpp"

namespace bipedpbc {

template <int N>
class RobotModel {
  static_assert(N >= 3 && N % 2 == 1, "a planar biped with two equal legs has N = 2k + 1 coordinates");

 public:
  static constexpr int kDof = N;
  static constexpr int kActuated = N - 1;   ///< every joint; the torso angle q[N-1] is not
  static constexpr int kLegLinks = (N - 1) / 2;
  static constexpr int kPoints = N + 1;     ///< RobotDescription::point_names()
  using Vec = Eigen::Matrix<double, N, 1>;
  using VecU = Eigen::Matrix<double, N - 1, 1>;
  using Mat = Eigen::Matrix<double, N, N>;
  using Mat2 = Eigen::Matrix<double, 2, N>;

  /// Rigid impact of the swing foot, relabelled (as ImpactResult).
  struct Impact {
    Vec q_plus, dq_plus;
    Vec2 impulse, liftoff_velocity;
  };

  /// Validates the description (Error naming the first problem, or a dof other than N).
  explicit RobotModel(const RobotDescription& description);

  const RobotDescription& description() const noexcept { return desc_; }
  /// A in phi = A q (rows in RobotDescription::link_names() order).
  const Mat& angle_map() const noexcept { return A_; }

  // ---- kinematics ------------------------------------------------------------------------
  Vec absolute_angles(const Vec& q) const noexcept { return A_ * q; }
  /// The named points (x, z), in RobotDescription::point_names() order.
  std::array<Vec2, kPoints> points(const Vec& q) const noexcept;
  /// Each link's centre of mass (x, z), in RobotDescription::link_names() order.
  std::array<Vec2, N> link_coms(const Vec& q) const noexcept;
  Vec2 hip(const Vec& q) const noexcept;
  Vec2 swing_foot(const Vec& q) const noexcept;
  Mat2 swing_foot_jacobian(const Vec& q) const noexcept;
  Vec2 center_of_mass(const Vec& q) const noexcept;
  Mat2 center_of_mass_jacobian(const Vec& q) const noexcept;
  /// Angle from the upward vertical to the line stance foot -> hip, positive with the hip ahead.
  double theta(const Vec& q) const noexcept;
  Vec theta_gradient(const Vec& q) const noexcept;
  /// v' (d^2 theta/dq^2) v, as Model::theta_curvature.
  double theta_curvature(const Vec& q, const Vec& v) const noexcept {
    return terms(q, v, TermNeeds::kTheta).theta_curvature;
  }

  // ---- dynamics --------------------------------------------------------------------------
  Mat mass_matrix(const Vec& q) const noexcept;
  /// C(q, dq) with dM/dt - 2C skew-symmetric.
  Mat coriolis_matrix(const Vec& q, const Vec& dq) const noexcept;
  Vec coriolis_vector(const Vec& q, const Vec& dq) const noexcept;
  Vec gravity_vector(const Vec& q) const noexcept;
  double kinetic_energy(const Vec& q, const Vec& dq) const noexcept;
  double potential_energy(const Vec& q) const noexcept;
  double energy(const Vec& q, const Vec& dq) const noexcept { return kinetic_energy(q, dq) + potential_energy(q); }
  /// About the stance foot, positive toward +x: (M dq)[N-1].
  double angular_momentum(const Vec& q, const Vec& dq) const noexcept;
  /// Ground force (tangential, normal) on the stance foot for the accelerations ddq.
  Vec2 stance_force(const Vec& q, const Vec& dq, const Vec& ddq) const noexcept;
  /// ddq from M ddq + C dq + G = B u, B = [I; 0]. kNotPositiveDefinite if M cannot be factored.
  Status forward_dynamics(const Vec& q, const Vec& dq, const VecU& u, Vec& ddq) const noexcept;

  /// dM/dq_i for the N - 1 joints (M does not depend on the torso angle).
  void mass_matrix_partials(const Vec& q, std::array<Mat, N - 1>& dM) const noexcept;

  // ---- port-Hamiltonian form (hamiltonian.hpp's, for any N) --------------------------------
  /// T lower triangular with M^-1 = T T', its partials, S(q, p) skew and grad V: with
  /// p = T^-1 dq, dq = T p and dp = -T' grad V + S p + T' B u.
  struct PhForm {
    Mat T;
    std::array<Mat, N - 1> dT;
    Mat S;
    Vec grad_V;
  };
  Status ph_form(const Vec& q, const Vec& p, PhForm& form) const noexcept;
  /// p = T^-1 dq.
  Status momenta(const Vec& q, const Vec& dq, Vec& p) const noexcept;
  Status ph_dynamics(const Vec& q, const Vec& p, const VecU& u, Vec& dq, Vec& dp) const noexcept;

  // ---- terms at one state, for the control laws (as Model::terms and ph_rate_at) -----------
  /// The terms `need` (TermNeeds flags, or-ed) at (q, dq); the trig always.
  BasicModelTerms<N> terms(const Vec& q, const Vec& dq, unsigned need) const noexcept;
  /// T, T^-1, grad V and the factors of S and dT/dt at (q, dq) from terms there (kMass,
  /// kSineWeights, kGravity), and p.
  static Status ph_rate_at(const RobotModel& model, const BasicModelTerms<N>& terms, const Vec& dq,
                           BasicPhRate<N>& form, Vec& p) noexcept;

  // ---- impact ----------------------------------------------------------------------------
  /// As Model::impact: the striking foot sticks, the old stance foot is released, relabelled.
  Status impact(const Vec& q, const Vec& dq, Impact& out) const noexcept;
  /// Swap each stance joint with its swing mirror, keep the torso angle. Involutive.
  static Vec relabel(const Vec& q) noexcept;

 private:
  using Trig = BasicLinkTrig<N>;
  Trig trig(const Vec& q) const noexcept;
  Mat mass_matrix_at(const Trig& t) const noexcept;
  /// X_i = T^-1 dT/dq_i (lower triangular) for the joints, and S(q, p), from Sd and T.
  void partials_and_gyroscopic(const Mat& Sd, const Mat& T, const Vec& p, std::array<Mat, N - 1>& X,
                               Mat& S) const noexcept;
  Mat2 jacobian(const Vec& coeff, const Trig& t) const noexcept;
  static Vec2 position(const Vec& coeff, const Trig& t) noexcept { return Vec2(coeff.dot(t.s), coeff.dot(t.c)); }
  Mat sine_weights(const Trig& t) const noexcept;

  RobotDescription desc_;
  Mat A_;       // phi = A q
  Mat a_;       // row i: the CoM of link i as coefficients of the link vectors
  Mat D_;       // a' diag(m) a
  Vec I_, b_;   // inertias; b = a' m, so V = g b . cos(phi)
  Vec rotor_;   // reflected rotor inertia on the joints
  Eigen::Matrix<double, kPoints, N> points_;  // row p: coefficients of point p
  double total_mass_ = 0, gravity_ = 0;
};

extern template class RobotModel<3>;
extern template class RobotModel<5>;
extern template class RobotModel<7>;

}  // namespace bipedpbc

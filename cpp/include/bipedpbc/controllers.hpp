#pragma once
// Walking controllers that enforce the virtual constraints q_a = h_d(theta(q)). Each holds its
// own copy of a model (which may differ from the plant's: model uncertainty) and of the gait.
// Construction validates the gains (symmetric positive definite) and throws Error otherwise;
// compute() allocates nothing and never throws.
//
// theta depends on q5, whose acceleration depends on u, so every law below contains
// d^2 theta/dt^2 = grad(theta) . ddq + dq' Hess(theta) dq with ddq = M^{-1}(B u - C dq - G): the
// law is implicit in u but affine, and is solved exactly as a 4 x 4 linear system (a rank-one
// update of the explicit part), with the controller's own model.
#include "bipedpbc/gait.hpp"
#include "bipedpbc/hamiltonian.hpp"

namespace bipedpbc {

class Controller {
 public:
  virtual ~Controller() = default;
  /// Joint torques u (4) at the state (q, dq). Non-kOk status: u is not usable.
  virtual Status compute(const Vec5& q, const Vec5& dq, Vec4& u) noexcept = 0;
  /// The controller's Lyapunov value at the last compute(): H_d (IDA-PBC), V ([6]), |y|^2 (IO-lin).
  double lyapunov() const noexcept { return lyapunov_; }
  /// Its time derivative predicted by the theory for the nominal model at the last compute().
  double lyapunov_rate() const noexcept { return lyapunov_rate_; }
  /// Output y = q_a - h_d(theta) and its time derivative at the last compute().
  const Vec4& output() const noexcept { return y_; }
  const Vec4& output_rate() const noexcept { return dy_; }
  virtual const char* name() const noexcept = 0;
  const Model& model() const noexcept { return model_; }
  const Gait& gait() const noexcept { return gait_; }

 protected:
  Controller(const Model& model, const Gait& gait);
  /// Shared by all laws: theta, its rates and the desired outputs at (q, dq).
  struct Phase {
    double theta, dtheta;
    Vec5 grad;        // d theta / dq
    double curvature; // dq' Hess(theta) dq
    Vec4 hd, dhd, ddhd;
  };
  Phase phase(const Vec5& q, const Vec5& dq) const noexcept;
  Model model_;
  Gait gait_;
  double lyapunov_ = 0.0, lyapunov_rate_ = 0.0;
  Vec4 y_ = Vec4::Zero(), dy_ = Vec4::Zero();
};

/// Throws Error naming `what` unless K is finite, symmetric and positive definite.
void check_gain(const Mat4& K, const char* what);

/// The paper's IDA-PBC tracking controller v = v_c + v_t, eqs. (18) and (21); u = T_aa^{-T} v.
/// Closed loop (22): with w1 = q~, w2 = T_aa^{-1} R1 q~ + p~, H_d = |w1|^2/2 + |w2|^2/2 and
/// dH_d/dt = -w1' R1 w1 - w2' R2 w2 for the nominal model under continuous control.
class IdaPbc final : public Controller {
 public:
  IdaPbc(const Model& model, const Gait& gait, const Mat4& R1 = 200.0 * Mat4::Identity(),
         const Mat4& R2 = 200.0 * Mat4::Identity());
  Status compute(const Vec5& q, const Vec5& dq, Vec4& u) noexcept override;
  const char* name() const noexcept override { return "ida-pbc"; }
  // Diagnostics of the last compute().
  const Vec4& q_tilde() const noexcept { return q_tilde_; }
  const Vec4& p_tilde() const noexcept { return p_tilde_; }
  const Vec4& w1() const noexcept { return q_tilde_; }
  const Vec4& w2() const noexcept { return w2_; }
  const Vec4& v_c() const noexcept { return v_c_; }
  const Vec4& v_t() const noexcept { return v_t_; }
  const Mat4& R1() const noexcept { return R1_; }
  const Mat4& R2() const noexcept { return R2_; }

 private:
  Mat4 R1_, R2_;
  Vec4 q_tilde_ = Vec4::Zero(), p_tilde_ = Vec4::Zero(), w2_ = Vec4::Zero();
  Vec4 v_c_ = Vec4::Zero(), v_t_ = Vec4::Zero();
};

/// The passivity-based HZD controller of the paper's reference [6] (Sadeghian et al. 2017),
/// eq. (6): u = Mbar hdd_d - (Kp y + (L + Kd) dy) + Nbar, with L = 1/2 dMbar/dt so that
/// V = 1/2 dy' Mbar dy + 1/2 y' Kp y has dV/dt = -dy' Kd dy in nominal conditions (docs/controllers.md).
class PassivityHzd final : public Controller {
 public:
  PassivityHzd(const Model& model, const Gait& gait, const Mat4& Kp, const Mat4& Kd);
  Status compute(const Vec5& q, const Vec5& dq, Vec4& u) noexcept override;
  const char* name() const noexcept override { return "pbc"; }
  const Mat4& Kp() const noexcept { return Kp_; }
  const Mat4& Kd() const noexcept { return Kd_; }

 private:
  Mat4 Kp_, Kd_;
};

/// Classical HZD input-output linearization: ddy = -Kp y - Kd dy exactly (nominal model).
class IoLinearization final : public Controller {
 public:
  IoLinearization(const Model& model, const Gait& gait, const Mat4& Kp, const Mat4& Kd);
  Status compute(const Vec5& q, const Vec5& dq, Vec4& u) noexcept override;
  const char* name() const noexcept override { return "io-lin"; }
  const Mat4& Kp() const noexcept { return Kp_; }
  const Mat4& Kd() const noexcept { return Kd_; }

 private:
  Mat4 Kp_, Kd_;
};

}  // namespace bipedpbc

#pragma once
// The control laws of the embedded core (bipedpbc::control): no exceptions, no heap, no RTTI.
// Each law holds its own copy of a model (which may differ from the plant's: model uncertainty)
// and of the virtual constraints. A law is default-constructed and then set up by a noexcept
// init(), which checks the parameters' model, the constraints and the gains (symmetric positive
// definite) and returns kInvalidArgument, kNotFinite or kNotPositiveDefinite if they are not;
// compute() before a successful init() returns kNotInitialized. compute() is const: a law has
// no state that a call changes, so one law may serve several loops or threads at once.
//
// theta depends on q5, whose acceleration depends on u, so every model-based law below contains
// d^2 theta/dt^2 = grad(theta) . ddq + dq' Hess(theta) dq with ddq = M^{-1}(B u - C dq - G): the
// law is implicit in u but affine, and is solved exactly as a linear system (a rank-one update of
// the explicit part), with the law's own model.
//
// The full library wraps each law in a Controller with a Gait and throwing constructors
// (controllers.hpp); adding a law: docs/architecture.md.
#include "bipedpbc/constraints.hpp"
#include "bipedpbc/hamiltonian.hpp"

namespace bipedpbc {

/// What one control step gives: the torques and the diagnostics that go with them (for N
/// coordinates; ControlOutput is RABBIT's).
template <int N>
struct BasicControlOutput {
  using Vec = VecN<N - 1>;
  Vec u = Vec::Zero();         ///< joint torques (N m)
  Vec y = Vec::Zero();         ///< output y = q_a - h_d(theta)
  Vec dy = Vec::Zero();        ///< its time derivative
  double lyapunov = 0.0;       ///< H_d (IDA-PBC), V ([6]), |y|^2 (IO-lin), 0 for a law without one
  double lyapunov_rate = 0.0;  ///< its time derivative predicted by the theory (nominal model)
  // IDA-PBC's terms (zero for the other laws): the errors, w2 = T_aa^{-1} R1 q~ + p~ (w1 = q~),
  // and the two parts of v = T_aa' u.
  Vec q_tilde = Vec::Zero(), p_tilde = Vec::Zero(), w2 = Vec::Zero();
  Vec v_c = Vec::Zero(), v_t = Vec::Zero();
};
using ControlOutput = BasicControlOutput<kDof>;

/// The outputs y = q_a - h_d and dy at (q, dq) from terms m (with kTheta); hd, dhd, ddhd receive
/// h_d and its first two derivatives with respect to theta, from h: BasicOutputPolynomial<N> (the
/// laws') or BasicVirtualConstraints<N>.
template <int N, class H>
void constraint_outputs(const H& h, const VecN<N>& q, const VecN<N>& dq, const BasicModelTerms<N>& m,
                        BasicControlOutput<N>& out, VecN<N - 1>& hd, VecN<N - 1>& dhd, VecN<N - 1>& ddhd) noexcept {
  h.desired(m.theta, hd, dhd, ddhd);
  out.y = q.template head<N - 1>() - hd;
  out.dy = dq.template head<N - 1>() - dhd * m.dtheta;
}

/// kOk if K is finite (else kNotFinite), symmetric (else kInvalidArgument) and positive definite
/// (else kNotPositiveDefinite).
template <int R>
Status check_gain(const MatN<R>& K) noexcept;

// The laws' equations for a robot with N coordinates, from the model's terms at (q, dq) (and,
// for IDA-PBC, its pH form there and the momenta p) and h_d as a polynomial: written once, for RABBIT's Law classes below
// and for RobotLaw<N> (robot_laws.hpp). Compiled for N = 3, 5, 7 (laws.cpp; IDA-PBC with L = N links'
// rows, and for RABBIT's PhRate, L = 4, where IdaPbc calls it).
/// The paper's IDA-PBC law v = v_c + v_t, eqs. (18) and (21) (terms: kTheta, kBias). p must be
/// f.T_inv dq, the momenta of f's factor (ph_rate_at gives both): the law uses T_aa p_a = dq_a.
template <int N, int L>
Status ida_pbc_law(const BasicOutputPolynomial<N>& h, const MatN<N - 1>& R1, const MatN<N - 1>& R2,
                   const BasicModelTerms<N>& m, const BasicPhRate<N, L>& f, const VecN<N>& p, const VecN<N>& q,
                   const VecN<N>& dq, BasicControlOutput<N>& out) noexcept;
/// [6]'s passivity-based HZD law (terms: kTheta, kBias, kMass, kMassRate).
template <int N>
Status passivity_hzd_law(const BasicOutputPolynomial<N>& h, const MatN<N - 1>& Kp, const MatN<N - 1>& Kd,
                         const BasicModelTerms<N>& m, const VecN<N>& q, const VecN<N>& dq,
                         BasicControlOutput<N>& out) noexcept;
/// Input-output linearization (terms: kTheta, kBias, kMass).
template <int N>
Status io_linearization_law(const BasicOutputPolynomial<N>& h, const MatN<N - 1>& Kp, const MatN<N - 1>& Kd,
                            const BasicModelTerms<N>& m, const VecN<N>& q, const VecN<N>& dq,
                            BasicControlOutput<N>& out) noexcept;
/// The output PD (terms: kTheta).
template <int N>
Status output_pd_law(const BasicOutputPolynomial<N>& h, const MatN<N - 1>& Kp, const MatN<N - 1>& Kd,
                     const BasicModelTerms<N>& m, const VecN<N>& q, const VecN<N>& dq,
                     BasicControlOutput<N>& out) noexcept;

namespace control {

/// Base of the laws: the model and constraints they were set up with.
class Law {
 public:
  /// Torques and diagnostics at the state (q, dq). Non-kOk status: `out` is not usable.
  Status compute(const VecQ& q, const VecQ& dq, ControlOutput& out) const noexcept;
  /// The same from the model's terms at (q, dq) that a caller has already evaluated (with at
  /// least terms_needed(), from a model with the law's parameters; q, dq finite): the simulator
  /// shares one evaluation between the law and the plant.
  virtual Status compute_at(const ModelTerms& terms, const VecQ& q, const VecQ& dq,
                            ControlOutput& out) const noexcept = 0;
  /// The ModelTerms::Need flags compute_at reads.
  virtual unsigned terms_needed() const noexcept = 0;
  /// The name the registry knows the law by (e.g. "ida-pbc").
  virtual const char* name() const noexcept = 0;
  const Model& model() const noexcept { return model_; }
  const VirtualConstraints& constraints() const noexcept { return constraints_; }
  bool ready() const noexcept { return ready_; }

 protected:
  Law() noexcept = default;
  Law(const Law&) noexcept = default;
  Law& operator=(const Law&) noexcept = default;
  ~Law() = default;  // not virtual: a law is never deleted through a Law* (no heap here)
  /// Checks the constraints and takes them and the model.
  Status init(const Model& model, const VirtualConstraints& constraints) noexcept;
  /// A law's init(): checks both gains (check_gain), then init(); ready only if all passed.
  Status init_with_gains(const Model& model, const VirtualConstraints& constraints, const MatU& gain1,
                         const MatU& gain2, MatU& own1, MatU& own2) noexcept;

  Model model_;
  VirtualConstraints constraints_;
  OutputPolynomial outputs_;  // h_d of constraints_, as the control step evaluates it
  bool ready_ = false;
};

/// The paper's IDA-PBC tracking controller v = v_c + v_t, eqs. (18) and (21); u = T_aa^{-T} v.
/// Closed loop (22): with w1 = q~, w2 = T_aa^{-1} R1 q~ + p~, H_d = |w1|^2/2 + |w2|^2/2 and
/// dH_d/dt = -w1' R1 w1 - w2' R2 w2 for the nominal model under continuous control.
class IdaPbc final : public Law {
 public:
  Status init(const Model& model, const VirtualConstraints& constraints, const MatU& R1, const MatU& R2) noexcept;
  Status compute_at(const ModelTerms& terms, const VecQ& q, const VecQ& dq, ControlOutput& out) const noexcept override;
  unsigned terms_needed() const noexcept override {
    return ModelTerms::kTheta | ModelTerms::kBias | ModelTerms::kMass | ModelTerms::kSineWeights | ModelTerms::kGravity;
  }
  const char* name() const noexcept override { return "ida-pbc"; }
  const MatU& R1() const noexcept { return R1_; }
  const MatU& R2() const noexcept { return R2_; }

 private:
  MatU R1_ = MatU::Identity(), R2_ = MatU::Identity();
};

/// Base of the laws with a stiffness Kp and a damping Kd on the output error.
class OutputGainLaw : public Law {
 public:
  Status init(const Model& model, const VirtualConstraints& constraints, const MatU& Kp, const MatU& Kd) noexcept;
  const MatU& Kp() const noexcept { return Kp_; }
  const MatU& Kd() const noexcept { return Kd_; }

 protected:
  MatU Kp_ = MatU::Identity(), Kd_ = MatU::Identity();
};

/// The passivity-based HZD controller of the paper's reference [6] (Sadeghian et al. 2017),
/// eq. (6): u = Mbar hdd_d - (Kp y + (L + Kd) dy) + Nbar, with L = 1/2 dMbar/dt so that
/// V = 1/2 dy' Mbar dy + 1/2 y' Kp y has dV/dt = -dy' Kd dy in nominal conditions (docs/controllers.md).
class PassivityHzd final : public OutputGainLaw {
 public:
  Status compute_at(const ModelTerms& terms, const VecQ& q, const VecQ& dq, ControlOutput& out) const noexcept override;
  unsigned terms_needed() const noexcept override {
    return ModelTerms::kTheta | ModelTerms::kBias | ModelTerms::kMass | ModelTerms::kMassRate;
  }
  const char* name() const noexcept override { return "pbc"; }
};

/// Classical HZD input-output linearization: ddy = -Kp y - Kd dy exactly (nominal model).
class IoLinearization final : public OutputGainLaw {
 public:
  Status compute_at(const ModelTerms& terms, const VecQ& q, const VecQ& dq, ControlOutput& out) const noexcept override;
  unsigned terms_needed() const noexcept override {
    return ModelTerms::kTheta | ModelTerms::kBias | ModelTerms::kMass;
  }
  const char* name() const noexcept override { return "io-lin"; }
};

/// A model-free baseline: u = -Kp y - Kd dy on the virtual constraints, no feedforward. It shows
/// what the model-based laws add (and how a law is added: docs/architecture.md).
class OutputPd final : public OutputGainLaw {
 public:
  Status compute_at(const ModelTerms& terms, const VecQ& q, const VecQ& dq, ControlOutput& out) const noexcept override;
  unsigned terms_needed() const noexcept override {
    return ModelTerms::kTheta;
  }
  const char* name() const noexcept override { return "pd"; }
};

}  // namespace control
}  // namespace bipedpbc

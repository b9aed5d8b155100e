#pragma once
// Walking controllers of the full library: a control law of the embedded core (laws.hpp) with
// the Gait it tracks (its file, design record and robot) and throwing constructors that name
// what is wrong. The simulator, the registry, the bindings and the FMU use these; firmware links
// only the laws (bipedpbc::control). compute() is const and never throws or allocates: one
// controller may serve several simulations or threads at once.
//
// Adding a law: write it in laws.hpp/.cpp, wrap it here (one class), and give it an entry in the
// registry (setup.cpp). docs/architecture.md walks through it.
#include "bipedpbc/gait.hpp"
#include "bipedpbc/laws.hpp"

namespace bipedpbc {

class Controller {
 public:
  virtual ~Controller() = default;
  /// Torques and diagnostics at the state (q, dq). Non-kOk status: `out` is not usable.
  virtual Status compute(const VecQ& q, const VecQ& dq, ControlOutput& out) const noexcept = 0;
  /// The name the registry knows the law by (e.g. "ida-pbc").
  virtual const char* name() const noexcept = 0;
  /// The controller's own model.
  virtual const Model& model() const noexcept = 0;
  const Gait& gait() const noexcept { return gait_; }
  /// The ModelTerms::Need flags compute_at() reads; 0 (the default) if it evaluates its own.
  virtual unsigned terms_needed() const noexcept { return 0; }
  /// compute() from terms already evaluated at (q, dq), with at least terms_needed(), by a model
  /// with this controller's parameters (q, dq finite): the simulator evaluates them once per
  /// sample for the controller and the plant. The default ignores them.
  virtual Status compute_at(const ModelTerms& terms, const VecQ& q, const VecQ& dq, ControlOutput& out) const noexcept {
    (void)terms;
    return compute(q, dq, out);
  }

 protected:
  /// Validates the gait (throws Error naming the problem).
  explicit Controller(const Gait& gait);

 private:
  Gait gait_;
};

/// Throws Error naming `what` unless K is finite, symmetric and positive definite.
void check_gain(const MatU& K, const char* what);

/// A law of the embedded core as a Controller.
template <class L>
class LawController : public Controller {
 public:
  Status compute(const VecQ& q, const VecQ& dq, ControlOutput& out) const noexcept final {
    return law_.compute(q, dq, out);
  }
  const char* name() const noexcept final { return law_.name(); }
  const Model& model() const noexcept final { return law_.model(); }
  unsigned terms_needed() const noexcept final { return law_.terms_needed(); }
  Status compute_at(const ModelTerms& terms, const VecQ& q, const VecQ& dq, ControlOutput& out) const noexcept final {
    return law_.compute_at(terms, q, dq, out);
  }
  const L& law() const noexcept { return law_; }

 protected:
  using Controller::Controller;
  /// Throws Error unless the law's init() (after the gains were checked by name) accepted it.
  void require(Status s) const;
  L law_;
};

/// The paper's IDA-PBC tracking controller (control::IdaPbc): R1, R2 SPD.
class IdaPbc final : public LawController<control::IdaPbc> {
 public:
  IdaPbc(const Model& model, const Gait& gait, const MatU& R1, const MatU& R2);
  const MatU& R1() const noexcept { return law_.R1(); }
  const MatU& R2() const noexcept { return law_.R2(); }
};

/// The laws with a stiffness Kp and a damping Kd on the output error, both SPD.
template <class L>
class OutputGainController : public LawController<L> {
 public:
  OutputGainController(const Model& model, const Gait& gait, const MatU& Kp, const MatU& Kd);
  const MatU& Kp() const noexcept { return this->law_.Kp(); }
  const MatU& Kd() const noexcept { return this->law_.Kd(); }
};

/// The passivity-based HZD controller of the paper's reference [6] (control::PassivityHzd).
class PassivityHzd final : public OutputGainController<control::PassivityHzd> {
  using OutputGainController::OutputGainController;
};
/// Classical HZD input-output linearization (control::IoLinearization).
class IoLinearization final : public OutputGainController<control::IoLinearization> {
  using OutputGainController::OutputGainController;
};
/// The model-free PD on the virtual constraints (control::OutputPd).
class OutputPd final : public OutputGainController<control::OutputPd> {
  using OutputGainController::OutputGainController;
};

}  // namespace bipedpbc

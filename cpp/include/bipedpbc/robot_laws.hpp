#pragma once
// The control laws on any described robot: RobotLaw<N> evaluates the laws' equations of laws.hpp
// (ida_pbc_law and the others, written once for every N) with RobotModel<N>'s terms. For RABBIT,
// control::IdaPbc and the other Law classes do the same with Model's hand-written terms; the
// tests check that both give the same torques. Compiled for N = 3, 5, 7 (robot_laws.cpp).
#include <string>

#include "bipedpbc/constraints.hpp"
#include "bipedpbc/laws.hpp"
#include "bipedpbc/robot_model.hpp"

namespace bipedpbc {

template <int N>
class RobotLaw {
 public:
  using Vec = VecN<N>;
  using Gain = MatN<N - 1>;
  using Output = BasicControlOutput<N>;

  /// `law` by the registry's name: "ida-pbc" (gains R1, R2), "pbc", "io-lin" or "pd" (Kp, Kd).
  /// Throws Error naming an unknown law, invalid constraints or a gain that is not symmetric
  /// positive definite.
  RobotLaw(const RobotModel<N>& model, const BasicVirtualConstraints<N>& constraints, const std::string& law,
           const Gain& gain1, const Gain& gain2);

  /// Torques and diagnostics at (q, dq); kNotFinite for a non-finite state.
  Status compute(const Vec& q, const Vec& dq, Output& out) const noexcept;
  const char* name() const noexcept;
  const RobotModel<N>& model() const noexcept { return model_; }
  const BasicVirtualConstraints<N>& constraints() const noexcept { return constraints_; }

 private:
  enum class Kind { kIdaPbc, kPassivityHzd, kIoLinearization, kOutputPd };
  RobotModel<N> model_;
  BasicVirtualConstraints<N> constraints_;
  BasicOutputPolynomial<N> outputs_;  // h_d of constraints_, as the laws evaluate it
  Kind kind_;
  Gain gain1_, gain2_;
  unsigned needs_;
};

extern template class RobotLaw<3>;
extern template class RobotLaw<5>;
extern template class RobotLaw<7>;

}  // namespace bipedpbc

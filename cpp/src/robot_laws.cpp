#include "bipedpbc/robot_laws.hpp"

#include "bipedpbc/errors.hpp"

namespace bipedpbc {

namespace {
const char* const kNames[] = {"ida-pbc", "pbc", "io-lin", "pd"};

}  // namespace

template <int N>
RobotLaw<N>::RobotLaw(const RobotModel<N>& model, const BasicVirtualConstraints<N>& constraints,
                      const std::string& law, const Gain& gain1, const Gain& gain2)
    : model_(model), constraints_(constraints), outputs_(constraints), gain1_(gain1), gain2_(gain2) {
  int k = 0;
  while (k < 4 && law != kNames[k]) ++k;
  if (k == 4) throw Error("unknown control law '" + law + "': the laws are ida-pbc, pbc, io-lin and pd");
  kind_ = static_cast<Kind>(k);
  // The terms each law reads: those of RABBIT's Law classes, one list for both.
  needs_ = kind_ == Kind::kIdaPbc            ? control::IdaPbc().terms_needed()
           : kind_ == Kind::kPassivityHzd    ? control::PassivityHzd().terms_needed()
           : kind_ == Kind::kIoLinearization ? control::IoLinearization().terms_needed()
                                             : control::OutputPd().terms_needed();
  if (const ConstraintProblem p = constraints.check(); p != ConstraintProblem::kNone)
    throw Error(std::string("invalid virtual constraints: ") + to_string(p));
  const bool ida = kind_ == Kind::kIdaPbc;
  const std::string names[2] = {ida ? "R1" : "Kp", ida ? "R2" : "Kd"};
  const Gain* gains[2] = {&gain1, &gain2};
  for (int i = 0; i < 2; ++i)
    if (const Status s = check_gain<N - 1>(*gains[i]); s != Status::kOk)
      throw Error("gain " + names[i] + " is invalid (" + to_string(s) + "): it must be symmetric positive definite");
}

template <int N>
const char* RobotLaw<N>::name() const noexcept {
  return kNames[static_cast<int>(kind_)];
}

template <int N>
Status RobotLaw<N>::compute(const Vec& q, const Vec& dq, Output& out) const noexcept {
  if (!q.allFinite() || !dq.allFinite()) return Status::kNotFinite;
  const BasicModelTerms<N> m = model_.terms(q, dq, needs_);
  switch (kind_) {
    case Kind::kIdaPbc: {
      BasicPhRate<N> f;
      Vec p;
      if (const Status s = RobotModel<N>::ph_rate_at(model_, m, dq, f, p); s != Status::kOk) return s;
      return ida_pbc_law<N>(outputs_, gain1_, gain2_, m, f, p, q, dq, out);
    }
    case Kind::kPassivityHzd: return passivity_hzd_law<N>(outputs_, gain1_, gain2_, m, q, dq, out);
    case Kind::kIoLinearization: return io_linearization_law<N>(outputs_, gain1_, gain2_, m, q, dq, out);
    case Kind::kOutputPd: return output_pd_law<N>(outputs_, gain1_, gain2_, m, q, dq, out);
  }
  return Status::kInvalidArgument;
}

template class RobotLaw<3>;
template class RobotLaw<5>;
template class RobotLaw<7>;

}  // namespace bipedpbc

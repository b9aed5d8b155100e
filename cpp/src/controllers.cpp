#include "bipedpbc/controllers.hpp"

#include <Eigen/Eigenvalues>
#include <string>

namespace bipedpbc {

void check_gain(const MatU& K, const char* what) {
  switch (check_gain(K)) {
    case Status::kOk: return;
    case Status::kNotFinite: throw Error(std::string("gain ") + what + " contains NaN or Inf");
    case Status::kInvalidArgument: throw Error(std::string("gain ") + what + " must be symmetric");
    default: {
      const Eigen::SelfAdjointEigenSolver<MatU> eig(K, Eigen::EigenvaluesOnly);
      throw Error(std::string("gain ") + what + " must be positive definite (smallest eigenvalue " +
                  std::to_string(eig.eigenvalues().minCoeff()) + ")");
    }
  }
}

Controller::Controller(const Gait& gait) : gait_(gait) { gait_.validate(); }

template <class L>
void LawController<L>::require(Status s) const {
  if (s != Status::kOk) throw Error(std::string(law_.name()) + ": set-up refused: " + to_string(s));
}

IdaPbc::IdaPbc(const Model& model, const Gait& gait, const MatU& R1, const MatU& R2) : LawController(gait) {
  check_gain(R1, "R1");
  check_gain(R2, "R2");
  require(law_.init(model, gait, R1, R2));
}

template <class L>
OutputGainController<L>::OutputGainController(const Model& model, const Gait& gait, const MatU& Kp, const MatU& Kd)
    : LawController<L>(gait) {
  check_gain(Kp, "Kp");
  check_gain(Kd, "Kd");
  this->require(this->law_.init(model, gait, Kp, Kd));
}

template class OutputGainController<control::PassivityHzd>;
template class OutputGainController<control::IoLinearization>;
template class OutputGainController<control::OutputPd>;

}  // namespace bipedpbc

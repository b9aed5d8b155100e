// Builds the RABBIT model from the installed bipedpbc package, prints the mass matrix at one
// configuration, the total mass and theta, and exits 0 only if M is symmetric positive definite.
#include <Eigen/Cholesky>
#include <iostream>

#include "bipedpbc/bipedpbc.hpp"

int main() {
  const bipedpbc::Model model = bipedpbc::Model::rabbit();
  bipedpbc::VecQ q;  // (q1, q2, q3, q4, q5) rad: mid-step, stance leg slightly behind
  q << -0.1, 0.4, 0.2, 0.3, 0.05;
  const bipedpbc::MatQ M = model.mass_matrix(q);

  const Eigen::IOFormat fmt(6, 0, "  ", "\n", "  [", "]");
  std::cout << "bipedpbc " << bipedpbc::kVersion << "\n"
            << "q = " << q.transpose() << "\n"
            << "M(q) =\n" << M.format(fmt) << "\n"
            << "total mass = " << model.parameters().total_mass() << " kg\n"
            << "theta(q) = " << model.theta(q) << " rad\n";

  // LLT succeeds exactly when the (symmetric) matrix is positive definite.
  const bool spd = M.isApprox(M.transpose()) && Eigen::LLT<bipedpbc::MatQ>(M).info() == Eigen::Success;
  std::cout << "M is " << (spd ? "" : "NOT ") << "symmetric positive definite\n";
  return spd ? 0 : 1;
}

// The check both model constructors make: a mass matrix that is positive definite, with a reason
// a user can act on when it is not.
#pragma once

#include <sstream>
#include <string>

#include <Eigen/Eigenvalues>

#include "bipedpbc/errors.hpp"

namespace bipedpbc::detail {

/// Throws unless M (at some configuration) is positive definite to a condition of 1e12. A link
/// with no inertia about the joint it turns on (its mass at that joint and inertia 0) leaves a
/// motion that costs no kinetic energy: M is singular everywhere and no dynamics are defined.
template <class Matrix>
void require_positive_mass_matrix(const Matrix& M, const std::string& robot) {
  const Eigen::SelfAdjointEigenSolver<Matrix> es(M, Eigen::EigenvaluesOnly);
  const double lo = es.eigenvalues()[0], hi = es.eigenvalues()[M.rows() - 1];
  if (es.info() == Eigen::Success && lo > 1e-12 * hi) return;
  std::ostringstream os;
  os << robot << ": the mass matrix is singular (eigenvalues " << lo << " to " << hi
     << "): a link has no inertia about the joint it turns on (its CoM at that joint and inertia 0)";
  throw Error(os.str());
}

}  // namespace bipedpbc::detail

#pragma once
// Fixed-size Eigen types used throughout the library. Index order of q is the paper's:
// q = (q1, q2, q3, q4, q5): stance hip, swing hip, stance knee, swing knee, torso (absolute).
#include <Eigen/Core>

namespace bipedpbc {

inline constexpr int kDof = 5;        // n: generalized coordinates
inline constexpr int kActuated = 4;   // n - 1: actuated joints q_a = (q1..q4)

using Vec2 = Eigen::Matrix<double, 2, 1>;
using Vec4 = Eigen::Matrix<double, 4, 1>;
using Vec5 = Eigen::Matrix<double, 5, 1>;
using Vec10 = Eigen::Matrix<double, 10, 1>;  // a state x = (q, dq)
using Mat4 = Eigen::Matrix<double, 4, 4>;
using Mat5 = Eigen::Matrix<double, 5, 5>;
using Mat25 = Eigen::Matrix<double, 2, 5>;

}  // namespace bipedpbc

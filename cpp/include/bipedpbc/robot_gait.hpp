#pragma once
// A gait of any biped of robot.hpp: Gait's fields on the constraints of N - 1 outputs, with the
// robot description it was designed for in place of RABBIT's Parameters. Its file is a gait
// file (docs/files.md) whose "robot" object holds the description. Full library.
#include <string>

#include "bipedpbc/constraints.hpp"
#include "bipedpbc/errors.hpp"
#include "bipedpbc/robot.hpp"
#include "bipedpbc/robot_model.hpp"

namespace bipedpbc {

template <int N>
struct RobotGait : BasicVirtualConstraints<N> {
  using Free = Eigen::Matrix<double, N - 1, kBezierDegree - 1>;  ///< alpha_2..alpha_6
  double period = 0.0;       ///< step period T on the orbit, s
  double step_length = 0.0;  ///< step length S, m
  std::string description;
  RobotDescription robot;    ///< the robot the gait was designed for
  std::string design_json = "{}";

  /// As Gait::validate, and the robot description must have N coordinates.
  void validate() const;
  /// As Gait::check_against.
  void check_against(const RobotModel<N>& model, double tol = 1e-6) const;

  static RobotGait load(const std::string& path);
  static RobotGait from_json(const std::string& text);
  std::string to_json() const;
  void save(const std::string& path) const;
};

/// As make_invariant_gait, on any biped.
template <int N>
RobotGait<N> make_invariant_gait(const RobotModel<N>& model, const typename RobotGait<N>::Free& free);

/// The number of coordinates of the robot of a gait file with "robot" (a RobotGait's), 0 for one
/// with "parameters" (RABBIT's form, a Gait's). Error for a bad file.
int gait_file_dof(const std::string& text);
/// gait_file_dof of the file at path (its errors name the path).
int gait_file_dof_at(const std::string& path);

extern template struct RobotGait<3>;
extern template struct RobotGait<5>;
extern template struct RobotGait<7>;

}  // namespace bipedpbc

#include "bipedpbc/zero_dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace bipedpbc {
namespace {

// 8-point Gauss-Legendre rule on [-1, 1].
constexpr double kNodes[8] = {-0.9602898564975363, -0.7966664774136267, -0.5255324099163290,
                              -0.1834346424956498, 0.1834346424956498,  0.5255324099163290,
                              0.7966664774136267,  0.9602898564975363};
constexpr double kWeights[8] = {0.1012285362903763, 0.2223810344533745, 0.3137066458778873,
                                0.3626837833783620, 0.3626837833783620, 0.3137066458778873,
                                0.2223810344533745, 0.1012285362903763};

template <class F>
double gauss(F&& f, double a, double b) {
  const double h = 0.5 * (b - a), c = 0.5 * (a + b);
  double acc = 0.0;
  for (int i = 0; i < 8; ++i) acc += kWeights[i] * f(c + h * kNodes[i]);
  return h * acc;
}

}  // namespace

template <class M, class G>
BasicZeroDynamics<M, G>::BasicZeroDynamics(const M& model, const G& gait, int panels) : model_(model), gait_(gait) {
  gait_.validate();
  if (panels < 1 || panels > kMaxPanels)
    throw Error("zero dynamics: panels must be 1 to " + std::to_string(kMaxPanels) + ", got " + std::to_string(panels));
  const double a = gait_.theta_plus, b = gait_.theta_minus;
  edges_.resize(panels + 1);
  w_edges_.assign(panels + 1, 0.0);
  for (int i = 0; i <= panels; ++i) edges_[i] = a + (b - a) * i / panels;
  for (int i = 0; i < panels; ++i) w_edges_[i + 1] = w_edges_[i] + integrate_w(edges_[i], edges_[i + 1]);

  Analysis& r = analysis_;
  const auto end = manifold_point(model_, gait_, b);
  typename M::Impact unit;  // per unit dtheta-; a singular impact gives NaN, which fails every test below
  model_.impact(end.q, end.dq, unit);
  const VecN<kDof> grad_plus = model_.theta_gradient(unit.q_plus);
  const double dtheta_plus = grad_plus.dot(unit.dq_plus);
  const auto start = manifold_point(model_, gait_, a);
  r.invariance_error = (start.dq.template head<kTorso>() - unit.dq_plus.template head<kTorso>() / dtheta_plus).cwiseAbs().maxCoeff();
  const double delta = inertia(a) * dtheta_plus / inertia(b);
  r.delta2 = delta * delta;
  r.w_minus = w_edges_.back();
  r.step_length = model_.swing_foot(end.q).x();
  r.q_minus = end.q;

  const double wmax = *std::max_element(w_edges_.begin(), w_edges_.end());
  // theta = sigma / I keeps increasing only if I stays positive (sigma > 0 on the orbit);
  // checked at the panel edges and midpoints.
  r.inertia_min = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < edges_.size(); ++i) {
    r.inertia_min = std::min(r.inertia_min, inertia(edges_[i]));
    if (i + 1 < edges_.size()) r.inertia_min = std::min(r.inertia_min, inertia(0.5 * (edges_[i] + edges_[i + 1])));
  }
  const bool orbit = r.delta2 < 1.0 && r.w_minus < 0.0 && dtheta_plus > 0.0 && r.inertia_min > 0.0;
  if (orbit) {
    r.zeta_minus = -r.w_minus / (1.0 - r.delta2);
    r.zeta_plus = r.delta2 * r.zeta_minus;
    // zeta is smallest where W is largest; refine between the edges with the quadrature values.
    double wpeak = wmax;
    for (size_t i = 0; i + 1 < edges_.size(); ++i) {
      const double mid = 0.5 * (edges_[i] + edges_[i + 1]);
      wpeak = std::max(wpeak, w_edges_[i] + integrate_w(edges_[i], mid));
    }
    r.zeta_margin = r.zeta_plus - wpeak;
  } else {
    r.zeta_margin = -std::numeric_limits<double>::infinity();
  }
  r.periodic = orbit && r.zeta_margin > 0.0;
  if (r.periodic) {
    for (size_t i = 0; i + 1 < edges_.size(); ++i) r.period += integrate_time(edges_[i], edges_[i + 1], r.zeta_plus);
    const double dtheta_minus = std::sqrt(2.0 * r.zeta_minus) / inertia(b);
    r.dq_minus = end.dq * dtheta_minus;
    model_.impact(end.q, r.dq_minus, r.impact);
  } else {
    r.dq_minus.setZero();
    r.impact = unit;
  }
}

template <class M, class G>
double BasicZeroDynamics<M, G>::inertia(double theta) const noexcept {
  const auto m = manifold_point(model_, gait_, theta);
  return model_.mass_matrix(m.q).row(kTorso).dot(m.dq);
}

template <class M, class G>
double BasicZeroDynamics<M, G>::integrand_w(double theta) const noexcept {
  const auto m = manifold_point(model_, gait_, theta);
  return model_.mass_matrix(m.q).row(kTorso).dot(m.dq) * model_.gravity_vector(m.q)[kTorso];
}

template <class M, class G>
double BasicZeroDynamics<M, G>::integrate_w(double a, double b) const noexcept {
  return gauss([this](double th) { return integrand_w(th); }, a, b);
}

template <class M, class G>
double BasicZeroDynamics<M, G>::integrate_time(double a, double b, double zeta_plus) const noexcept {
  return gauss([&](double th) { return inertia(th) / std::sqrt(2.0 * zeta(th, zeta_plus)); }, a, b);
}

template <class M, class G>
double BasicZeroDynamics<M, G>::zeta(double theta, double zeta_plus) const noexcept {
  // W at the nearest lower panel edge plus the quadrature over the rest of that panel.
  const auto it = std::upper_bound(edges_.begin(), edges_.end(), theta);
  const size_t i = std::min<size_t>(std::max<long>(it - edges_.begin() - 1, 0), edges_.size() - 2);
  return zeta_plus - (w_edges_[i] + integrate_w(edges_[i], theta));
}

template <class M, class G>
double BasicZeroDynamics<M, G>::poincare_map(double zeta_minus) const noexcept {
  const double zeta_plus = analysis_.delta2 * zeta_minus;
  // The step completes only if zeta stays positive (theta keeps increasing).
  for (size_t i = 0; i < edges_.size(); ++i)
    if (zeta_plus - w_edges_[i] <= 0.0) return std::nan("");
  return zeta_plus - analysis_.w_minus;
}

template <class M, class G>
double BasicZeroDynamics<M, G>::acceleration(double theta, double dtheta) const noexcept {
  // The torso row of M ddq + C dq + G = 0 with dq = q' dtheta, ddq = q' ddtheta + q'' dtheta^2.
  const auto m = manifold_point(model_, gait_, theta);
  const VecN<kDof> M5 = model_.mass_matrix(m.q).row(kTorso).transpose();
  const double kappa = M5.dot(m.ddq) + model_.coriolis_vector(m.q, m.dq)[kTorso];
  return -(dtheta * dtheta * kappa + model_.gravity_vector(m.q)[kTorso]) / M5.dot(m.dq);
}

template <class M, class G>
typename BasicZeroDynamics<M, G>::Sample BasicZeroDynamics<M, G>::sample_at(double theta, double time) const noexcept {
  Sample s;
  const auto m = manifold_point(model_, gait_, theta);
  s.theta = theta;
  s.time = time;
  s.zeta = zeta(theta, analysis_.zeta_plus);
  const double I = model_.mass_matrix(m.q).row(kTorso).dot(m.dq);
  s.dtheta = std::sqrt(std::max(2.0 * s.zeta, 0.0)) / I;
  s.ddtheta = acceleration(theta, s.dtheta);
  s.q = m.q;
  s.dq = m.dq * s.dtheta;
  s.ddq = m.dq * s.ddtheta + m.ddq * (s.dtheta * s.dtheta);
  const VecN<kDof> tau = model_.mass_matrix(m.q) * s.ddq + model_.coriolis_vector(m.q, s.dq) + model_.gravity_vector(m.q);
  s.u = tau.template head<kTorso>();
  s.stance_force = model_.stance_force(m.q, s.dq, s.ddq);
  s.swing_foot = model_.swing_foot(m.q);
  return s;
}

template <class M, class G>
std::vector<typename BasicZeroDynamics<M, G>::Sample> BasicZeroDynamics<M, G>::sample(int n) const {
  if (n < 2) throw Error("zero dynamics sample: n must be at least 2");
  std::vector<Sample> out;
  out.reserve(n);
  const double a = gait_.theta_plus, b = gait_.theta_minus;
  double t = 0.0, prev = a;
  for (int i = 0; i < n; ++i) {
    const double th = (i + 1 == n) ? b : a + (b - a) * i / (n - 1);
    if (analysis_.periodic && i > 0) t += integrate_time(prev, th, analysis_.zeta_plus);
    out.push_back(sample_at(th, t));
    prev = th;
  }
  return out;
}

template class BasicZeroDynamics<Model, Gait>;
template class BasicZeroDynamics<RobotModel<3>, RobotGait<3>>;
template class BasicZeroDynamics<RobotModel<5>, RobotGait<5>>;
template class BasicZeroDynamics<RobotModel<7>, RobotGait<7>>;

}  // namespace bipedpbc

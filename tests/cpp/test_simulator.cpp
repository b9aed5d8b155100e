// The hybrid simulator: zero-order hold (energy balance over each hold interval, the record
// layout), impacts (on the ground, the impact map), determinism, step count and outcomes, case
// study I of the paper (IDA-PBC, nominal, off-orbit start), and falls reported with their reason
// and visible in the last sample.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Eigenvalues>

#include "test_util.hpp"

namespace bipedpbc {
namespace {

using test::gait;
using test::model;
using test::off_orbit;

const MatU kI = MatU::Identity();

struct SimRun {
  std::unique_ptr<Controller> controller;
  std::unique_ptr<Simulator> sim;
  const Trajectory& tr() const { return sim->trajectory(); }
};

SimRun simulate(std::unique_ptr<Controller> c, const SimulationOptions& opt = {}, const VecQ* q0 = nullptr,
             const VecQ* dq0 = nullptr, const VecU& disturbance = VecU::Zero()) {
  SimRun r;
  r.controller = std::move(c);
  r.sim = std::make_unique<Simulator>(model(), *r.controller, opt);
  const auto [q, dq] = off_orbit();
  r.sim->reset(q0 ? *q0 : q, dq0 ? *dq0 : dq);
  r.sim->set_disturbance(disturbance);
  r.sim->run();
  return r;
}
std::unique_ptr<Controller> ida(double r1 = 200.0, double r2 = 200.0) {
  return std::make_unique<IdaPbc>(model(), gait(), r1 * kI, r2 * kI);
}
/// IDA-PBC from the registry with its default gains (ida()'s: R1 = R2 = 200 I).
std::unique_ptr<Controller> default_ida() { return make_controller("ida-pbc", model(), gait()); }
std::unique_ptr<Controller> pbc(double kp = 400.0, double kd = 40.0) {
  return std::make_unique<PassivityHzd>(model(), gait(), kp * kI, kd * kI);
}
std::unique_ptr<Controller> iol() { return std::make_unique<IoLinearization>(model(), gait(), 1e4 * kI, 200.0 * kI); }

/// Indices i with (i, i + 1) the pre- and post-impact samples.
std::vector<size_t> impact_rows(const Trajectory& tr) {
  std::vector<size_t> rows;
  for (size_t i = 0; i + 1 < tr.t.size(); ++i)
    if (tr.step[i + 1] != tr.step[i]) rows.push_back(i);
  return rows;
}

double normal_force(const VecQ& q, const VecQ& dq, const VecU& u) {
  VecQ ddq;
  EXPECT_EQ(model().forward_dynamics(q, dq, u, ddq), Status::kOk);
  return model().stance_force(q, dq, ddq).y();
}

/// No body point below the ground and the stance foot pushing at samples [0, upto).
void expect_physically_right(const Trajectory& tr, size_t upto, const VecU& disturbance = VecU::Zero()) {
  for (size_t i = 0; i < upto; ++i) {
    const Points p = model().points(tr.q[i]);
    const double lowest = std::min({p.stance_knee.y(), p.hip.y(), p.torso_top.y(), p.swing_knee.y(), p.swing_foot.y()});
    ASSERT_GE(lowest, -1e-9) << "a body point below the ground at t = " << tr.t[i];
    ASSERT_GE(normal_force(tr.q[i], tr.dq[i], tr.u[i] + disturbance), 0.0)
        << "stance foot pulling on the ground at t = " << tr.t[i] << " (sample " << i << " of " << tr.t.size() << ")";
  }
}

// ------------------------------------------------------------------------ zero-order hold

TEST(Simulator, RunBeforeResetSaysSo) {
  const auto c = default_ida();
  Simulator sim(model(), *c, SimulationOptions{});
  EXPECT_EQ(sim.run(), Outcome::kSolverFailure);
  EXPECT_NE(sim.reason().find("before reset()"), std::string::npos) << sim.reason();
  const State x0 = off_orbit_state(model(), gait());
  sim.reset(x0.q, x0.dq);
  EXPECT_EQ(sim.advance_to(0.01), Outcome::kRunning);
}

TEST(Simulator, DefaultOptionsAreTheOneMillisecondHold) {
  const SimulationOptions opt;
  EXPECT_EQ(opt.control_period, 1e-3);
  EXPECT_EQ(opt.steps, 20);
  EXPECT_NO_THROW(opt.validate());
}

TEST(Simulator, EnergyBalanceOverEachHoldInterval) {
  // With u held on [t_k, t_k+1): E(t_k+1) - E(t_k) = u_k . (q_a(t_k+1) - q_a(t_k)), whether
  // CVODE carries its history across the instants (default) or restarts at each.
  for (bool restart : {false, true}) {
    SimulationOptions opt;
    opt.restart_at_samples = restart;
    const SimRun r = simulate(ida(), opt);
    ASSERT_EQ(r.sim->outcome(), Outcome::kCompleted) << r.sim->reason();
    const Trajectory& tr = r.tr();
    double worst = 0, worst_shifted = 0;
    int intervals = 0;
    for (size_t i = 0; i + 1 < tr.t.size(); ++i) {
      if (tr.step[i + 1] != tr.step[i]) continue;  // across an impact
      const double dE = model().energy(tr.q[i + 1], tr.dq[i + 1]) - model().energy(tr.q[i], tr.dq[i]);
      const VecU dqa = tr.q[i + 1].head<kActuated>() - tr.q[i].head<kActuated>();
      const double scale = opt.rtol * (1.0 + std::abs(dE));
      worst = std::max(worst, std::abs(dE - tr.u[i].dot(dqa)) / scale);
      worst_shifted = std::max(worst_shifted, std::abs(dE - tr.u[i + 1].dot(dqa)) / scale);
      ++intervals;
    }
    EXPECT_GT(intervals, 9000);
    EXPECT_LT(worst, 1e4) << "energy balance residual in units of rtol (1 + |dE|), restart " << restart;
    EXPECT_GT(worst_shifted, 1e5) << "the check cannot tell the held torque from the next one";
  }
}

TEST(Simulator, RecordHasEveryControlInstantAndBothSidesOfImpacts) {
  const SimRun r = simulate(ida());
  ASSERT_EQ(r.sim->outcome(), Outcome::kCompleted) << r.sim->reason();
  const Trajectory& tr = r.tr();
  const size_t n = tr.t.size();
  ASSERT_EQ(tr.q.size(), n);
  ASSERT_EQ(tr.dq.size(), n);
  ASSERT_EQ(tr.u.size(), n);
  ASSERT_EQ(tr.step.size(), n);
  ASSERT_EQ(tr.lyapunov.size(), n);
  const std::vector<size_t> rows = impact_rows(tr);
  ASSERT_EQ(rows.size(), 20u);
  std::vector<bool> at_impact(n, false);
  for (size_t k = 0; k < rows.size(); ++k) {
    const size_t i = rows[k];
    EXPECT_EQ(tr.t[i], tr.t[i + 1]);
    EXPECT_EQ(tr.t[i], r.sim->steps()[k].t_impact);
    EXPECT_EQ(tr.step[i], static_cast<int>(k));
    EXPECT_EQ(tr.step[i + 1], static_cast<int>(k) + 1);
    at_impact[i] = at_impact[i + 1] = true;
  }
  long expected_k = 0;
  for (size_t i = 0; i < n; ++i) {
    if (i > 0) {
      EXPECT_GE(tr.t[i], tr.t[i - 1]);
    }
    if (at_impact[i]) continue;
    EXPECT_NEAR(tr.t[i], expected_k * 1e-3, 1e-12) << "sample " << i;
    ++expected_k;
  }
  EXPECT_EQ(tr.t.back(), r.sim->steps().back().t_impact);
}

TEST(Simulator, HeldTorqueIsTheControllerOutputAtTheSampleAndStaysUntilTheNext) {
  const SimRun r = simulate(ida(), SimulationOptions{}, nullptr, nullptr);
  const Trajectory& tr = r.tr();
  const auto fresh = default_ida();
  std::vector<bool> pre(tr.t.size(), false);
  for (size_t i : impact_rows(tr)) pre[i] = true;
  for (size_t i = 0; i < tr.t.size(); ++i) {
    ControlOutput out;
    ASSERT_EQ(fresh->compute(tr.q[i], tr.dq[i], out), Status::kOk);
    const VecU& u = out.u;
    if (pre[i]) {
      EXPECT_EQ(tr.u[i], tr.u[i - 1]) << "the pre-impact sample carries the held torque";
      continue;
    }
    EXPECT_LT((tr.u[i] - u).cwiseAbs().maxCoeff(), 1e-12 * std::max(1.0, u.cwiseAbs().maxCoeff())) << "t = " << tr.t[i];
  }

  // Stopping mid-interval: the torque does not change, and the energy balance holds there too.
  const auto c = default_ida();
  SimulationOptions opt;
  opt.steps = 1;
  Simulator sim(model(), *c, opt);
  const auto [q0, dq0] = off_orbit();
  sim.reset(q0, dq0);
  for (int k = 0; k < 40; ++k) {
    ASSERT_EQ(sim.advance_to(k * 1e-3), Outcome::kRunning);
    const VecU u_k = sim.u();
    const double E_k = model().energy(sim.q(), sim.dq());
    const VecU qa_k = sim.q().head<kActuated>();
    for (double frac : {0.3, 0.7}) {
      ASSERT_EQ(sim.advance_to((k + frac) * 1e-3), Outcome::kRunning);
      EXPECT_NEAR(sim.time(), (k + frac) * 1e-3, 1e-15);
      EXPECT_EQ(sim.u(), u_k) << "the held torque changed within the interval at t = " << sim.time();
      const double dE = model().energy(sim.q(), sim.dq()) - E_k;
      EXPECT_NEAR(dE, u_k.dot(sim.q().head<kActuated>() - qa_k), 1e4 * opt.rtol * (1 + std::abs(dE)));
    }
  }
  EXPECT_EQ(sim.run(), Outcome::kCompleted);
}

TEST(Simulator, StoppingBetweenSamplesDoesNotChangeTheIntegration) {
  // CVODE's stop time is always the next sample; any other target is interpolated. So a caller
  // that stops mid-interval, or a hair before a sample, gets the run() trajectory, with the same
  // CVODE steps.
  SimulationOptions opt;
  opt.steps = 2;
  const SimRun reference = simulate(ida(), opt);
  ASSERT_EQ(reference.sim->outcome(), Outcome::kCompleted) << reference.sim->reason();
  const auto c = default_ida();
  Simulator sim(model(), *c, opt);
  const auto [q0, dq0] = off_orbit();
  sim.reset(q0, dq0);
  for (long k = 1; sim.outcome() == Outcome::kRunning; ++k) {
    sim.advance_to((k - 0.5) * 1e-3);
    sim.advance_to(k * 1e-3 - 1e-13);
  }
  ASSERT_EQ(sim.outcome(), Outcome::kCompleted) << sim.reason();
  EXPECT_EQ(sim.solver_steps(), reference.sim->solver_steps());
  const Trajectory &x = sim.trajectory(), &y = reference.tr();
  ASSERT_EQ(x.t.size(), y.t.size());
  // Bit for bit up to the first impact. CVODE then brackets the impact root from other points
  // (the interval up to each target first, the rest on the next call) and finds it 3e-15 s away;
  // from there on the runs differ by round-off that the walk carries along (measured: 2e-12 s at
  // the second impact, 3e-10 in the states).
  double worst = 0;
  for (size_t i = 0; i < x.t.size(); ++i) {
    if (x.step[i] == 0 && y.step[i] == 0 && i + 1 < x.t.size() && x.step[i + 1] == 0) {
      ASSERT_TRUE(x.t[i] == y.t[i] && x.q[i] == y.q[i] && x.dq[i] == y.dq[i] && x.u[i] == y.u[i]) << i;
    } else {
      worst = std::max({worst, std::abs(x.t[i] - y.t[i]), (x.q[i] - y.q[i]).norm() + (x.dq[i] - y.dq[i]).norm()});
    }
  }
  EXPECT_LT(worst, 1e-8);
}

TEST(Simulator, RecordedLyapunovIsTheValueAtTheSampleState) {
  const SimRun r = simulate(ida());
  const Trajectory& tr = r.tr();
  const auto fresh = default_ida();
  ControlOutput out;
  const std::vector<size_t> rows = impact_rows(tr);
  for (size_t k = 0; k < rows.size(); ++k) {
    const size_t i = rows[k];
    const StepRecord& s = r.sim->steps()[k];
    ASSERT_EQ(fresh->compute(tr.q[i], tr.dq[i], out), Status::kOk);
    EXPECT_NEAR(s.lyapunov_before, out.lyapunov, 1e-12 * out.lyapunov);
    EXPECT_NEAR(tr.lyapunov[i], out.lyapunov, 1e-9 * out.lyapunov) << "pre-impact sample of step " << k;
    ASSERT_EQ(fresh->compute(tr.q[i + 1], tr.dq[i + 1], out), Status::kOk);
    EXPECT_NEAR(s.lyapunov_after, out.lyapunov, 1e-12 * out.lyapunov);
    EXPECT_NEAR(tr.lyapunov[i + 1], out.lyapunov, 1e-12 * out.lyapunov);
  }
}

TEST(Simulator, ContinuousControlRecordsTheTorqueActingAtEachSample) {
  SimulationOptions opt;
  opt.control_period = 0.0;
  opt.steps = 3;
  const SimRun r = simulate(ida(), opt);
  ASSERT_EQ(r.sim->outcome(), Outcome::kCompleted) << r.sim->reason();
  const Trajectory& tr = r.tr();
  const auto fresh = default_ida();
  int stale = 0;
  for (size_t i = 0; i < tr.t.size(); ++i) {
    ControlOutput out;
    ASSERT_EQ(fresh->compute(tr.q[i], tr.dq[i], out), Status::kOk);
    const VecU& u = out.u;
    if ((tr.u[i] - u).cwiseAbs().maxCoeff() > 1e-9 * std::max(1.0, u.cwiseAbs().maxCoeff())) {
      ++stale;
      ADD_FAILURE() << "recorded u at t = " << tr.t[i] << " (sample " << i << ", step " << tr.step[i]
                    << ") is not the torque at that state: |du| = " << (tr.u[i] - u).cwiseAbs().maxCoeff();
    }
  }
  EXPECT_EQ(stale, 0);
}

// --------------------------------------------------------------------------------- impacts

TEST(Simulator, ImpactsAreOnTheGroundAndFollowTheImpactMap) {
  const SimRun r = simulate(ida());
  const Trajectory& tr = r.tr();
  const std::vector<size_t> rows = impact_rows(tr);
  ASSERT_EQ(rows.size(), r.sim->steps().size());
  double t_start = 0.0;
  for (size_t k = 0; k < rows.size(); ++k) {
    const StepRecord& s = r.sim->steps()[k];
    const size_t i = rows[k];
    EXPECT_EQ(s.index, static_cast<int>(k));
    const Vec2 foot = model().swing_foot(s.q_minus);
    EXPECT_LE(std::abs(foot.y()), 1e-9) << "step " << k;
    EXPECT_GT(foot.x(), 0.0);
    EXPECT_NEAR(s.length, foot.x(), 1e-12);
    ImpactResult imp;
    ASSERT_EQ(model().impact(s.q_minus, s.dq_minus, imp), Status::kOk);
    EXPECT_LT((s.q_plus - imp.q_plus).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((s.dq_plus - imp.dq_plus).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_GT(s.impulse.y(), 0.0);
    EXPECT_GT(s.liftoff_velocity.y(), 0.0);
    EXPECT_EQ(tr.q[i], s.q_minus);
    EXPECT_EQ(tr.dq[i], s.dq_minus);
    EXPECT_EQ(tr.q[i + 1], s.q_plus);
    EXPECT_EQ(tr.dq[i + 1], s.dq_plus);
    EXPECT_EQ(s.t_start, t_start);
    EXPECT_NEAR(s.period, s.t_impact - s.t_start, 1e-15);
    t_start = s.t_impact;
  }
  for (size_t i = 0; i < tr.t.size(); ++i) ASSERT_GE(model().swing_foot(tr.q[i]).y(), -1e-9) << "t = " << tr.t[i];
  // The stance foot advances by the step length at each impact.
  double foot_x = 0;
  for (const StepRecord& s : r.sim->steps()) foot_x += s.length;
  EXPECT_NEAR(r.sim->stance_foot_x(), foot_x, 1e-12);
}

TEST(Simulator, BitwiseDeterministic) {
  const SimRun a = simulate(ida()), b = simulate(ida());
  const Trajectory &x = a.tr(), &y = b.tr();
  ASSERT_EQ(x.t.size(), y.t.size());
  EXPECT_EQ(0, std::memcmp(x.t.data(), y.t.data(), x.t.size() * sizeof(double)));
  for (size_t i = 0; i < x.t.size(); ++i) {
    ASSERT_TRUE(x.q[i] == y.q[i] && x.dq[i] == y.dq[i] && x.u[i] == y.u[i] && x.step[i] == y.step[i]) << i;
    ASSERT_EQ(std::memcmp(&x.lyapunov[i], &y.lyapunov[i], sizeof(double)), 0) << i;
  }
  // Re-running the same simulator after reset() reproduces the run as well.
  const auto [q0, dq0] = off_orbit();
  a.sim->reset(q0, dq0);
  a.sim->run();
  ASSERT_EQ(a.tr().t.size(), y.t.size());
  for (size_t i = 0; i < y.t.size(); ++i) ASSERT_TRUE(a.tr().q[i] == y.q[i] && a.tr().t[i] == y.t[i]) << i;
}

// Largest difference of the impact times (s) and pre-impact states between two runs.
double impact_difference(const Simulator& a, const Simulator& b) {
  EXPECT_EQ(a.steps_completed(), b.steps_completed());
  double worst = 0;
  for (int k = 0; k < std::min(a.steps_completed(), b.steps_completed()); ++k) {
    const StepRecord &x = a.steps()[k], &y = b.steps()[k];
    worst = std::max({worst, std::abs(x.t_impact - y.t_impact), (x.q_minus - y.q_minus).cwiseAbs().maxCoeff(),
                      (x.dq_minus - y.dq_minus).cwiseAbs().maxCoeff()});
  }
  return worst;
}

// Largest difference of the states at the control instants of the first step (CVODE step ends,
// not interpolated; the transient from the off-orbit start), up to the last before the impact.
double first_step_difference(const Trajectory& x, const Trajectory& y) {
  double worst = 0;
  for (size_t i = 0; i + 1 < std::min(x.t.size(), y.t.size()) && x.step[i + 1] == 0 && y.step[i + 1] == 0; ++i) {
    EXPECT_EQ(x.t[i], y.t[i]);
    worst = std::max({worst, (x.q[i] - y.q[i]).cwiseAbs().maxCoeff(), (x.dq[i] - y.dq[i]).cwiseAbs().maxCoeff()});
  }
  return worst;
}

// Across a control instant CVODE keeps its history and integrates the state minus an offset
// that absorbs the torque jump (simulator.cpp); restarting it at every instant is the plain
// set-up. Both integrate the same hybrid system. Against a restarted run at rtol 1e-14, carrying
// the history is the more accurate of the two at every tolerance, stays within 100 tol at the
// impacts, and takes about one CVODE step per interval instead of six to nine. At 1e-12 the
// offset grows large enough to be dropped now and then (a restart), and is still more accurate.
// A controller that hides its law's terms_needed(): the simulator then evaluates the law's terms
// and the plant's separately.
class Unshared final : public Controller {
 public:
  explicit Unshared(std::unique_ptr<Controller> law) : Controller(law->gait()), law_(std::move(law)) {}
  const Model& model() const noexcept override { return law_->model(); }
  Status compute(const VecQ& q, const VecQ& dq, ControlOutput& out) const noexcept override {
    return law_->compute(q, dq, out);
  }
  const char* name() const noexcept override { return law_->name(); }

 private:
  std::unique_ptr<Controller> law_;
};

TEST(Simulator, OneEvaluationOfTheTermsPerSampleChangesNoBit) {
  // The law and the torque-step absorption share one ModelTerms per sample when the controller's
  // model is the plant's, completed from the root function's terms at the same state: the walk
  // must be that of separate evaluations, bit for bit, every law.
  SimulationOptions opt;
  opt.steps = 2;
  for (const char* law : {"ida-pbc", "pbc", "io-lin", "pd"}) {
    ASSERT_NE(make_controller(law, model(), gait())->terms_needed(), 0u) << law;
    const SimRun shared = simulate(make_controller(law, model(), gait()), opt);
    const SimRun separate = simulate(std::make_unique<Unshared>(make_controller(law, model(), gait())), opt);
    ASSERT_EQ(shared.sim->outcome(), Outcome::kCompleted) << law;
    // The sharing happens (else the comparison below would hold trivially): CVODE stops at every
    // sample and runs the root functions there first. Every instant but the start's and the
    // impacts' (the impact map moves the state): 10 196 of 10 217 in the 20-step walk.
    const long instants = shared.sim->stats().samples;
    EXPECT_GE(shared.sim->samples_on_root_terms(), instants - (opt.steps + 1)) << law;
    EXPECT_EQ(separate.sim->samples_on_root_terms(), 0) << law;
    ASSERT_EQ(shared.tr().q.size(), separate.tr().q.size()) << law;
    for (size_t i = 0; i < shared.tr().q.size(); ++i) {
      ASSERT_EQ(shared.tr().q[i], separate.tr().q[i]) << law << " sample " << i;
      ASSERT_EQ(shared.tr().dq[i], separate.tr().dq[i]) << law << " sample " << i;
      ASSERT_EQ(shared.tr().u[i], separate.tr().u[i]) << law << " sample " << i;
    }
  }
}

TEST(Simulator, CarryingTheHistoryAcrossInstantsAgreesWithRestarting) {
  SimulationOptions opt;
  opt.steps = 5;
  opt.restart_at_samples = true;
  opt.rtol = opt.atol = 1e-14;
  const SimRun reference = simulate(ida(), opt);
  ASSERT_EQ(reference.sim->outcome(), Outcome::kCompleted) << reference.sim->reason();
  for (double tol : {1e-7, 1e-8, 1e-9, 1e-10, 1e-12}) {
    opt.rtol = opt.atol = tol;
    opt.restart_at_samples = true;
    const SimRun restarted = simulate(ida(), opt);
    opt.restart_at_samples = false;
    const SimRun carried = simulate(ida(), opt);
    ASSERT_EQ(carried.sim->outcome(), Outcome::kCompleted) << carried.sim->reason();
    const double e_restarted = impact_difference(*restarted.sim, *reference.sim);
    const double e_carried = impact_difference(*carried.sim, *reference.sim);
    const double intervals = carried.sim->time() / opt.control_period;
    // Measured at 1e-7, 1e-8, 1e-9, 1e-10, 1e-12: impacts 8.2e-8, 2.6e-8, 4.0e-8, 2.2e-9, 5.2e-11
    // carried, 5.7e-5, 5.7e-6, 4.8e-7, 1.1e-7, 1.6e-9 restarted; first step 3.1e-6, 3.9e-7,
    // 1.9e-7, 9.7e-9, 4.4e-10 carried, 7.1e-5, 7.1e-6, 8.2e-7, 2.3e-7, 3.5e-9 restarted; CVODE
    // steps per interval 1.02 to 1.05 (2.40 at 1e-12) carried, 5.3 to 13.1 restarted.
    EXPECT_LT(e_carried, 100 * tol) << "tol " << tol;
    EXPECT_LT(e_carried, e_restarted) << "tol " << tol;
    EXPECT_LT(first_step_difference(carried.tr(), reference.tr()),
              first_step_difference(restarted.tr(), reference.tr())) << "tol " << tol;
    EXPECT_GT(restarted.sim->solver_steps() / intervals, 5.0) << "tol " << tol;
    if (tol >= 1e-10) {
      EXPECT_LT(carried.sim->solver_steps() / intervals, 1.2) << "tol " << tol;
      EXPECT_LE(carried.sim->solver_restarts(), opt.steps + 1) << "the start, the impacts, at most one more";
    } else {
      EXPECT_GT(carried.sim->solver_restarts(), opt.steps + 1) << "eps |offset| > atol / 100 restarts";
    }
  }
}

TEST(Simulator, CarryingTheHistoryAgreesWithRestartingUnderModelErrorAndPushes) {
  // The controller's model 40 % off the plant's, and a push held for 50 ms in the second step
  // (the disturbance changes restart CVODE): the offset only sees the controller's torque jumps,
  // so the two set-ups must still integrate the same walk.
  const Model plant(gait().parameters.perturbed(0.4, 1));
  const VecU push = (VecU() << 15.0, -10.0, 5.0, 0.0).finished();
  auto walk = [&](bool restart, double tol) {
    SimulationOptions opt;
    opt.steps = 3;
    opt.record = false;
    opt.restart_at_samples = restart;
    opt.rtol = opt.atol = tol;
    SimRun r;  // owns the controller, which the simulator only refers to
    r.controller = default_ida();
    r.sim = std::make_unique<Simulator>(plant, *r.controller, opt);
    Simulator& sim = *r.sim;
    const auto [q0, dq0] = off_orbit();
    sim.reset(q0, dq0);
    sim.advance_to(0.7);
    sim.set_disturbance(push);
    sim.advance_to(0.75);
    sim.set_disturbance(VecU::Zero());
    sim.run();
    EXPECT_EQ(sim.outcome(), Outcome::kCompleted) << sim.reason();
    return r;
  };
  const SimRun reference = walk(true, 1e-12), restarted = walk(true, 1e-8), carried = walk(false, 1e-8);
  const double e_carried = impact_difference(*carried.sim, *reference.sim);
  EXPECT_LT(e_carried, 1e-6);  // measured 5.1e-8, restarted 2.0e-6
  EXPECT_LT(e_carried, impact_difference(*restarted.sim, *reference.sim));
  EXPECT_EQ(carried.sim->solver_restarts(), 1 + 2 + 2) << "the start, the two impacts before the last, the push on and off";
}

TEST(Simulator, StopsAfterTheRequestedStepsWithCompleted) {
  for (int steps : {1, 3}) {
    SimulationOptions opt;
    opt.steps = steps;
    const SimRun r = simulate(ida(), opt);
    EXPECT_EQ(r.sim->outcome(), Outcome::kCompleted);
    EXPECT_STREQ(to_string(r.sim->outcome()), "completed");
    EXPECT_NE(r.sim->reason().find(std::to_string(steps)), std::string::npos) << r.sim->reason();
    EXPECT_EQ(r.sim->steps_completed(), steps);
    EXPECT_EQ(r.tr().step.back(), steps);
    EXPECT_EQ(r.sim->time(), r.sim->steps().back().t_impact);
    // Nothing more happens once the outcome is decided.
    EXPECT_EQ(r.sim->advance_to(100.0), Outcome::kCompleted);
    EXPECT_EQ(r.sim->steps_completed(), steps);
  }
  EXPECT_STREQ(to_string(Outcome::kFell), "fell");
  EXPECT_STREQ(to_string(Outcome::kInvalidImpact), "invalid_impact");
  EXPECT_STREQ(to_string(Outcome::kSolverFailure), "solver_failure");
  EXPECT_STREQ(to_string(Outcome::kRunning), "running");
}

// ---------------------------------------------------------------------------- case study I

TEST(CaseStudyI, HoldConvergesToTheGait) {
  const SimRun r = simulate(ida());
  ASSERT_EQ(r.sim->outcome(), Outcome::kCompleted) << r.sim->reason();
  ASSERT_EQ(r.sim->steps_completed(), 20);
  for (int k = 15; k < 20; ++k) {
    const StepRecord& s = r.sim->steps()[k];
    EXPECT_NEAR(s.period, 0.5, 0.005 * 0.5) << "step " << k;
    EXPECT_NEAR(s.length, 0.4, 0.005 * 0.4) << "step " << k;
  }
  expect_physically_right(r.tr(), r.tr().t.size());
}

TEST(CaseStudyI, ContinuousControlLyapunovAtImpactsDecreases) {
  SimulationOptions opt;
  opt.control_period = 0.0;
  opt.rtol = opt.atol = 1e-10;
  const SimRun r = simulate(ida(), opt);
  ASSERT_EQ(r.sim->outcome(), Outcome::kCompleted) << r.sim->reason();
  // H_d at the impacts decreases step after step (until it reaches rounding noise).
  std::vector<double> seq{r.tr().lyapunov[0]};
  for (const StepRecord& s : r.sim->steps()) seq.push_back(s.lyapunov_after);
  EXPECT_GT(seq[0], 1.0);
  for (size_t k = 0; k + 1 < seq.size() && seq[k] >= 1e-12; ++k) EXPECT_LT(seq[k + 1], seq[k]) << "impact " << k;
}

// First swing phase under continuous control: H_d(t) / H_d(0) <= exp(-delta t) (1 + 1e-6),
// delta = 2 min(lambda_min(R1), lambda_min(R2)), compared while H_d(0) exp(-delta t) >= 1e-6.
// At that relative accuracy the integration error of w matters: rtol = atol = 1e-12 keeps it
// near 1e-8 (at 1e-10 it reaches ~1e-6 by H_d ~ 1e-6). With R1 = R2 = 200 I the identity
// dH_d/dt = -400 H_d makes the bound an equality, checked from below as well.
void expect_exponential_decay(std::unique_ptr<Controller> c, double delta, bool equality) {
  SimulationOptions opt;
  opt.control_period = 0.0;
  opt.steps = 1;
  opt.rtol = opt.atol = 1e-12;
  const SimRun r = simulate(std::move(c), opt);
  ASSERT_EQ(r.sim->outcome(), Outcome::kCompleted) << r.sim->reason();
  const Trajectory& tr = r.tr();
  const double H0 = tr.lyapunov[0];
  int compared = 0;
  for (size_t i = 0; i < tr.t.size() && tr.step[i] == 0; ++i) {
    const double bound = H0 * std::exp(-delta * tr.t[i]);
    if (bound < 1e-6) break;
    EXPECT_LE(tr.lyapunov[i] / bound - 1, 1e-6) << "t = " << tr.t[i];
    if (equality) {
      EXPECT_GE(tr.lyapunov[i] / bound - 1, -1e-6) << "t = " << tr.t[i];
    }
    ++compared;
  }
  EXPECT_GE(compared, 20);
}

TEST(CaseStudyI, ContinuousControlLyapunovDecaysExponentially) { expect_exponential_decay(ida(), 400.0, true); }

TEST(CaseStudyI, ContinuousControlLyapunovDecaysExponentiallyGeneralGains) {
  MatU R1 = VecU(150, 200, 260, 320).asDiagonal(), R2 = VecU(180, 200, 230, 260).asDiagonal();
  R1(0, 1) = R1(1, 0) = 20.0;  // non-diagonal, still SPD
  R2(2, 3) = R2(3, 2) = -15.0;
  const double lmin = std::min(Eigen::SelfAdjointEigenSolver<MatU>(R1).eigenvalues().minCoeff(),
                               Eigen::SelfAdjointEigenSolver<MatU>(R2).eigenvalues().minCoeff());
  expect_exponential_decay(std::make_unique<IdaPbc>(model(), gait(), R1, R2), 2 * lmin, false);
}

TEST(CaseStudyI, AllThreeControllersComplete20Steps) {
  for (auto make : {+[] { return ida(); }, +[] { return pbc(); }, +[] { return iol(); }}) {
    const SimRun r = simulate(make());
    EXPECT_EQ(r.sim->outcome(), Outcome::kCompleted) << r.controller->name() << ": " << r.sim->reason();
    EXPECT_EQ(r.sim->steps_completed(), 20) << r.controller->name();
    expect_physically_right(r.tr(), r.tr().t.size());
  }
}

TEST(Simulator, StopsAtArbitraryTimesDoNotChangeThePhysics) {
  // Stopping every 0.25 ms (and checking the contact and the body points there) gives a
  // physically right run with the same step periods to integration tolerance.
  const auto c = default_ida();
  SimulationOptions opt;
  opt.steps = 3;
  Simulator sim(model(), *c, opt);
  const auto [q0, dq0] = off_orbit();
  sim.reset(q0, dq0);
  double t = 0;
  while (sim.outcome() == Outcome::kRunning) {
    t += 0.25e-3;
    sim.advance_to(t);
    const Points p = model().points(sim.q());
    ASSERT_GE(std::min({p.hip.y(), p.stance_knee.y(), p.swing_knee.y(), p.torso_top.y(), p.swing_foot.y()}), -1e-9);
    ASSERT_GE(normal_force(sim.q(), sim.dq(), sim.u()), 0.0) << "t = " << sim.time();
  }
  ASSERT_EQ(sim.outcome(), Outcome::kCompleted) << sim.reason();
  const SimRun ref = simulate(ida(), opt);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(sim.steps()[k].period, ref.sim->steps()[k].period, 1e-6);
}

// ------------------------------------------------------------------------------------ falls

/// The outcome names a documented rule, and the last sample shows it.
void expect_reason_in_last_sample(const SimRun& r, const VecU& disturbance = VecU::Zero()) {
  const Simulator& sim = *r.sim;
  const std::string& reason = sim.reason();
  ASSERT_FALSE(reason.empty());
  const Trajectory& tr = r.tr();
  const VecQ q = tr.q.back(), dq = tr.dq.back();
  const VecU u = tr.u.back();
  const Points p = model().points(q);
  const double t_step_start = sim.steps().empty() ? 0.0 : sim.steps().back().t_impact;
  auto has = [&](const char* s) { return reason.find(s) != std::string::npos; };
  if (sim.outcome() == Outcome::kFell) {
    if (has("hip below the ground")) {
      EXPECT_NEAR(p.hip.y(), 0.0, 1e-8);
    } else if (has("stance knee below the ground")) {
      EXPECT_NEAR(p.stance_knee.y(), 0.0, 1e-8);
    } else if (has("swing knee below the ground")) {
      EXPECT_NEAR(p.swing_knee.y(), 0.0, 1e-8);
    } else if (has("torso below the ground")) {
      EXPECT_NEAR(p.torso_top.y(), 0.0, 1e-8);
    } else if (has("swing foot hit the ground behind")) {
      EXPECT_NEAR(p.swing_foot.y(), 0.0, 1e-8);
      EXPECT_LE(p.swing_foot.x(), 0.0);
    } else if (has("pull on the ground")) {
      EXPECT_LT(normal_force(q, dq, u + disturbance), 0.0);
    } else if (has("walking backward")) {
      EXPECT_NEAR(model().theta(q), gait().theta_plus - sim.options().backward_margin, 1e-8);
    } else if (has("longer than")) {
      EXPECT_GT(tr.t.back() - t_step_start, sim.options().max_step_factor * gait().period);
    } else {
      ADD_FAILURE() << "fell for an undocumented reason: " << reason;
    }
  } else if (sim.outcome() == Outcome::kInvalidImpact) {
    EXPECT_NEAR(p.swing_foot.y(), 0.0, 1e-8);
    ImpactResult imp;
    ASSERT_EQ(model().impact(q, dq, imp), Status::kOk);
    if (has("negative normal impulse")) {
      EXPECT_LE(imp.impulse.y(), 0.0);
    } else if (has("lift off")) {
      EXPECT_LE(imp.liftoff_velocity.y(), 0.0);
    } else {
      ADD_FAILURE() << "invalid impact for an undocumented reason: " << reason;
    }
  } else {
    ADD_FAILURE() << "unexpected outcome " << to_string(sim.outcome()) << ": " << reason;
  }
}

TEST(Falls, TinyGainsFallWithAReason) {
  for (auto make : {+[] { return ida(0.5, 0.5); }, +[] { return pbc(0.01, 0.01); }}) {
    const SimRun r = simulate(make());
    const Outcome o = r.sim->outcome();
    EXPECT_TRUE(o == Outcome::kFell || o == Outcome::kInvalidImpact) << to_string(o);
    EXPECT_LT(r.sim->steps_completed(), 20);
    expect_reason_in_last_sample(r);
    expect_physically_right(r.tr(), r.tr().t.size() - 1);
  }
}

TEST(Falls, ARobotSentBackwardFallsAtThetaMinusTheMargin) {
  // Mid-step, the whole robot set rotating backward about the stance foot under weak gains
  // (strong ones swing the leg back to the ground first): the run ends where theta crosses
  // theta+ - backward_margin (the root function is r sin(theta - that)).
  const auto c = ida(0.5, 0.5);
  Simulator walk(model(), *c, SimulationOptions{});
  const auto [q0, dq0] = off_orbit();
  walk.reset(q0, dq0);
  walk.advance_to(0.6 * gait().period);
  ASSERT_EQ(walk.outcome(), Outcome::kRunning) << walk.reason();
  for (const double margin : {0.05, 0.15}) {
    SimulationOptions opt;
    opt.unilateral_contact = false;
    opt.backward_margin = margin;
    const VecQ q = walk.q(), dq = walk.dq() - 3.0 * VecQ::Unit(4);
    const SimRun r = simulate(ida(0.5, 0.5), opt, &q, &dq);
    ASSERT_EQ(r.sim->outcome(), Outcome::kFell) << r.sim->reason();
    ASSERT_NE(r.sim->reason().find("walking backward"), std::string::npos) << r.sim->reason();
    EXPECT_NEAR(model().theta(r.sim->q()), gait().theta_plus - margin, 1e-9) << margin;
    expect_reason_in_last_sample(r);
  }
}

TEST(Falls, AMarginBelowTheHorizontalTurnsTheBackwardRootOff) {
  // theta_min = theta+ - margin below -pi/2 is never reached with the hip above the ground;
  // r sin(theta - theta_min) would change sign in the middle of a step, so there is no root.
  for (const double margin : {1.2, 1.4, 3.0}) {
    SimulationOptions opt;
    opt.steps = 3;
    opt.backward_margin = margin;
    const SimRun r = simulate(ida(), opt);
    EXPECT_EQ(r.sim->outcome(), Outcome::kCompleted) << margin << ": " << r.sim->reason();
  }
}

struct Push {
  const char* what;
  double scale;  // of the initial velocity
  VecU disturbance;
};
const Push kPushes[] = {{"hip torque 200", 1.0, VecU(200, 0, 0, 0)},
                        {"knee torque 300", 1.0, VecU(0, 0, 300, 0)},
                        {"dq0 x 0.2", 0.2, VecU::Zero()},
                        {"dq0 x 3", 3.0, VecU::Zero()}};
SimRun push_run(const Push& push) {
  const auto [q0, dq0] = off_orbit();
  const VecQ dq = push.scale * dq0;
  return simulate(ida(), SimulationOptions{}, &q0, &dq, push.disturbance);
}

TEST(Falls, LargePushesDoNotCompleteAndSayWhy) {
  for (const Push& push : kPushes) {
    SCOPED_TRACE(push.what);
    const SimRun r = push_run(push);
    EXPECT_NE(r.sim->outcome(), Outcome::kCompleted);
    expect_reason_in_last_sample(r, push.disturbance);
  }
}

// A fall is reported at the first sample where its rule is violated: no earlier sample (with
// the torque applied from it on) has the stance foot pulling on the ground or a body point
// below it. In particular a torque that makes the stance foot pull as soon as it is applied
// ends the run there, not one control period later.
TEST(Falls, NoSampleBeforeTheLastViolatesTheContact) {
  for (const Push& push : kPushes) {
    SCOPED_TRACE(push.what);
    const SimRun r = push_run(push);
    expect_physically_right(r.tr(), r.tr().t.size() - 1, push.disturbance);
  }
}

TEST(Falls, InitialStatesAreChecked) {
  const auto c = default_ida();
  Simulator sim(model(), *c);
  const ManifoldPoint beyond = manifold_point(model(), gait(), gait().theta_minus + 0.05);
  ASSERT_LT(model().swing_foot(beyond.q).y(), -1e-6);
  const VecQ dq = off_orbit().dq;
  try {
    sim.reset(beyond.q, dq);
    ADD_FAILURE() << "swing foot below the ground accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("swing foot"), std::string::npos) << e.what();
  }
  VecQ bad = off_orbit().q;
  bad[0] = std::nan("");
  EXPECT_THROW(sim.reset(bad, dq), Error);
  EXPECT_THROW(sim.reset(off_orbit().q, dq * std::numeric_limits<double>::infinity()), Error);
}

TEST(Simulator, BadOptionsThrowErrorNamingTheOption) {
  const auto c = default_ida();
  const std::pair<const char*, void (*)(SimulationOptions&)> bad[] = {
      {"control_period", [](SimulationOptions& o) { o.control_period = -1e-3; }},
      {"control_period", [](SimulationOptions& o) { o.control_period = std::nan(""); }},
      {"output_period", [](SimulationOptions& o) { o.output_period = 0.0; }},
      {"steps", [](SimulationOptions& o) { o.steps = 0; }},
      {"rtol", [](SimulationOptions& o) { o.rtol = 0.0; }},
      {"max_step_factor", [](SimulationOptions& o) { o.max_step_factor = 1.0; }},
      {"backward_margin", [](SimulationOptions& o) { o.backward_margin = -0.1; }},
      {"friction", [](SimulationOptions& o) { o.friction = 0.0; }},
  };
  for (const auto& [name, edit] : bad) {
    SimulationOptions opt;
    edit(opt);
    try {
      Simulator sim(model(), *c, opt);
      ADD_FAILURE() << name << " accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace bipedpbc

// The OMPL baseline on whole-body constraint stacks: the Jacobian handed to OMPL matches OMPL's own
// finite differences of the residual, its bounded sampler returns states on the manifold inside the
// joint limits, and OMPL plans a short bimanual motion (trees used to stay at 2-7 states there).
#if defined(VCMP_HAVE_OMPL)
#include <gtest/gtest.h>

#include <random>

#include "ompl_planner.hpp"
#include "vcmp/io/problem.hpp"

namespace vcmp {
namespace {

Problem load(const std::string& name) { return load_problem(std::string(VCMP_SOURCE_DIR) + "/examples/whole_body/" + name); }

// A configuration inside the joint limits, near the start (off the manifold).
Eigen::VectorXd near_start(const Problem& p, std::mt19937& rng, double spread) {
  std::uniform_real_distribution<double> u(-spread, spread);
  Eigen::VectorXd x(p.start.size());
  for (int j = 0; j < x.size(); ++j) x[j] = std::clamp(p.start[j] + u(rng), p.model->dofs[j].lower, p.model->dofs[j].upper);
  return x;
}

void expect_jacobian_matches_finite_differences(const std::string& file) {
  const Problem p = load(file);
  baseline::OmplSettings s;
  baseline::OmplStats stats;
  const auto c = baseline::make_constraint(*p.constraints, s, stats);
  ASSERT_EQ(c->getAmbientDimension(), p.start.size());
  ASSERT_EQ(c->getCoDimension(), static_cast<unsigned>(p.constraints->rows()));
  std::mt19937 rng(5);
  int outside = 0;
  for (int k = 0; k < 20; ++k) {
    const Eigen::VectorXd x = near_start(p, rng, 0.3);
    Eigen::VectorXd f(c->getCoDimension());
    c->function(x, f);
    Eigen::MatrixXd J(c->getCoDimension(), x.size()), F(c->getCoDimension(), x.size());
    c->jacobian(x, J);
    c->ompl::base::Constraint::jacobian(x, F);  // OMPL's central differences of function()
    for (int r = 0; r < f.size(); ++r) {
      if (std::abs(f[r]) < 1e-4) continue;  // at or near a hinge (inside the bounds): no derivative to compare
      ++outside;
      EXPECT_LT((J.row(r) - F.row(r)).norm(), 1e-4 * std::max(1.0, F.row(r).norm())) << file << " row " << r << " sample " << k;
    }
  }
  EXPECT_GT(outside, 20) << file;  // the check compared rows outside their bounds
}

TEST(OmplBaseline, JacobianMatchesFiniteDifferencesBimanual) { expect_jacobian_matches_finite_differences("bimanual_top_to_middle.json"); }
TEST(OmplBaseline, JacobianMatchesFiniteDifferencesDigit) { expect_jacobian_matches_finite_differences("digit_standing_to_top.json"); }

// OMPL's newton projection from near the start: on the manifold (residual within tolerance).
TEST(OmplBaseline, ProjectionReachesTheManifold) {
  const Problem p = load("bimanual_top_to_middle.json");
  baseline::OmplSettings s;
  s.tolerance = 1e-4;
  baseline::OmplStats stats;
  const auto c = baseline::make_constraint(*p.constraints, s, stats);
  std::mt19937 rng(7);
  for (int k = 0; k < 10; ++k) {
    Eigen::VectorXd x = near_start(p, rng, 0.2);
    ASSERT_TRUE(c->project(x)) << k;
    EXPECT_LT(max_violation(*p.constraints, std::vector<double>(x.data(), x.data() + x.size())), 2e-4) << k;
  }
  EXPECT_EQ(stats.projections, 10);
}

// A bimanual motion (the start of top_to_middle to the waypoint of a vcmp path 5 rad along): OMPL with
// the baseline's settings solves it within a budget of projections, and its path passes the independent
// check. It took about 750 projections; with OMPL's own sampler (samples clamped off the manifold)
// about 32000.
TEST(OmplBaseline, PlansShortBimanualMotion) {
  const Problem p = load("bimanual_top_to_middle.json");
  planning::Planner<simd::Default> vp(p.space(), p.settings);
  const auto vr = vp.plan(p.start, p.goal);
  ASSERT_TRUE(vr.solved());
  std::vector<double> goal = vr.path.back();
  double along = 0;
  for (std::size_t i = 1; i < vr.path.size(); ++i) {
    double d = 0;
    for (std::size_t j = 0; j < goal.size(); ++j) d += (vr.path[i][j] - vr.path[i - 1][j]) * (vr.path[i][j] - vr.path[i - 1][j]);
    along += std::sqrt(d);
    if (along >= 5.0) {
      goal = vr.path[i];
      break;
    }
  }
  baseline::seed_ompl(3);
  baseline::OmplSettings s;
  s.timeout = 60;  // a bound, not a speed requirement
  s.max_projections = 10000;
  s.tolerance = p.projection.tolerance;
  baseline::OmplStats stats;
  const auto r = baseline::plan_ompl(*p.collision, *p.constraints, p.start, goal, s, &stats);
  ASSERT_TRUE(r.solved()) << r.reason << " projections " << stats.projections << " nodes " << r.nodes << " samples " << stats.samples
                          << " geodesic failures " << stats.geodesic_failures << "/" << stats.geodesics;
  auto space = p.space();
  const auto check = planning::check_path(*space, r.path, p.settings.resolution, false, nullptr, nullptr);
  EXPECT_TRUE(check.ok) << check.message;
  EXPECT_GT(stats.samples, 0);
}

}  // namespace
}  // namespace vcmp
#endif

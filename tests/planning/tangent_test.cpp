// Tangent spaces of constraint manifolds (planning/tangent.hpp, Space::tangent_project), checked
// against central finite differences of the double-precision constraint reference.
#include "vcmp/planning/tangent.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "unit_sphere.hpp"
#include "vcmp/io/problem.hpp"
#include "vcmp/planning/rng.hpp"

using namespace vcmp;
using json = nlohmann::json;

namespace {

const std::string kExamples = std::string(VCMP_SOURCE_DIR) + "/examples/";
const std::string kMcvamp = std::string(VCMP_SHARED_DIR) + "/benchmarks/mcvamp/";

Problem import(const std::string& format, const std::string& file, int index, bool keep) {
  const json doc{{"import", {{"format", format}, {"problems", file}, {"index", index}, {"keep_orientation", keep}}}};
  return load_problem_string(doc.dump(), "import.json", kExamples);
}

// Raw values of every row (evaluate_reference), double precision.
std::vector<double> raw(const ConstraintSet& set, const std::vector<double>& q) {
  std::vector<double> value, residual;
  evaluate_reference(set, q, value, residual);
  return value;
}

struct Case {
  std::string format, file;
  int index;
  bool keep;
  int normals;  // equality-like rows: independent normals expected
};

}  // namespace

// On the line (orientation free: two held position rows; held: five) and the plane (one; held:
// four): directions projected by RobotSpace::tangent_project leave the held rows
// unchanged to first order (central differences of the reference values), unprojected ones do not,
// the free rows still move, the normals are orthonormal, and the projection is orthogonal.
TEST(Tangent, RobotSpaceDirectionsKeepTheHeldRows) {
  const std::string lines = kExamples + "benchmarks/lines.json";
  const std::vector<Case> cases = {
      {"mcvamp-line", lines, 11, false, 2},
      {"mcvamp-line", lines, 3, true, 5},
      {"mcvamp-plane", kMcvamp + "plane_problems_sample.json", 10, false, 1},
      {"mcvamp-plane", kMcvamp + "plane_problems_sample.json", 30, true, 4},
  };
  for (const Case& c : cases) {
    const Problem p = import(c.format, c.file, c.index, c.keep);
    ASSERT_TRUE(p.constraints);
    const ConstraintSet& set = *p.constraints;
    const int n = set.dof();
    auto space = p.space<simd::Default>();
    planning::TangentSpace ts(set, planning::RobotSpace<simd::Default>::kTightWidth);
    planning::Rng rng(3);
    ASSERT_EQ(set.size(), 1u);
    std::vector<int> tight, loose;  // rows with narrow bounds (held) and the others
    for (int r = 0; r < set[0].rows; ++r) (set[0].upper[r] - set[0].lower[r] < 1e-2 ? tight : loose).push_back(r);
    ASSERT_EQ(static_cast<int>(tight.size()), c.normals);
    for (const auto* endpoint : {&p.start, &p.goal}) {
      std::vector<float> qf(endpoint->begin(), endpoint->end());
      const std::vector<double> q(qf.begin(), qf.end());
      ASSERT_EQ(ts.compute(qf.data()), c.normals);
      for (int a = 0; a < c.normals; ++a)
        for (int b = 0; b < c.normals; ++b) {
          double dot = 0;
          for (int j = 0; j < n; ++j) dot += ts.normal(a)[j] * ts.normal(b)[j];
          EXPECT_NEAR(dot, a == b ? 1.0 : 0.0, 1e-9);
        }
      double moved_unprojected = 0, moved_free = 0;
      for (int trial = 0; trial < 20; ++trial) {
        std::vector<float> d(n), t(n);
        for (int j = 0; j < n; ++j) d[j] = static_cast<float>(rng.uniform(-1, 1));
        t = d;
        ASSERT_TRUE(space->tangent_project(qf.data(), t.data(), 1));
        double tt = 0, tr = 0, dd = 0;
        for (int j = 0; j < n; ++j) tt += double(t[j]) * t[j], tr += double(t[j]) * (d[j] - t[j]), dd += double(d[j]) * d[j];
        EXPECT_LE(std::abs(tr), 1e-6 * dd) << "projection not orthogonal";
        const double tn = std::sqrt(tt);
        ASSERT_GT(tn, 1e-3);
        const double h = 1e-5;
        auto derivative = [&](const std::vector<float>& dir, double norm) {
          std::vector<double> a(q), b(q);
          for (int j = 0; j < n; ++j) a[j] += h * dir[j] / norm, b[j] -= h * dir[j] / norm;
          const std::vector<double> fa = raw(set, a), fb = raw(set, b);
          std::vector<double> df(fa.size());
          for (std::size_t r = 0; r < fa.size(); ++r) df[r] = (fa[r] - fb[r]) / (2 * h);
          return df;
        };
        const std::vector<double> dt = derivative(t, tn), dd0 = derivative(d, std::sqrt(dd));
        for (int r : tight) EXPECT_LE(std::abs(dt[r]), 1e-5) << c.file << " index " << c.index << " row " << r;
        for (int r : tight) moved_unprojected = std::max(moved_unprojected, std::abs(dd0[r]));
        for (int r : loose) moved_free = std::max(moved_free, std::abs(dt[r]));
      }
      EXPECT_GT(moved_unprojected, 0.05) << "held rows never moved: the check would not see an error";
      if (!loose.empty()) EXPECT_GT(moved_free, 0.05) << "the free rows are held too";
    }
  }
}

// FunctionSpace: on the unit sphere the tangent of q is the plane orthogonal to q.
TEST(Tangent, FunctionSpaceSphere) {
  using V = simd::Default;
  auto s = std::make_unique<planning::FunctionSpace<V>>(
      std::vector<double>{-2, -2, -2}, std::vector<double>{2, 2, 2}, [](const V*) { return simd::mask_true<V>(); },
      [](const double*) { return true; });
  planning::test::constrain_to_unit_sphere(*s);
  planning::Rng rng(9);
  for (int trial = 0; trial < 50; ++trial) {
    float q[3], d[6];
    double r = 0;
    for (float& x : q) x = static_cast<float>(rng.uniform(-1, 1)), r += double(x) * x;
    for (float& x : q) x = static_cast<float>(x / std::sqrt(r));
    for (float& x : d) x = static_cast<float>(rng.uniform(-1, 1));
    ASSERT_TRUE(s->tangent_project(q, d, 2));
    for (int k = 0; k < 2; ++k) EXPECT_NEAR(q[0] * d[3 * k] + q[1] * d[3 * k + 1] + q[2] * d[3 * k + 2], 0.0, 1e-6);
  }
  // Unconstrained: no tangent space, the direction is left alone.
  planning::FunctionSpace<V> free(
      {0, 0}, {1, 1}, [](const V*) { return simd::mask_true<V>(); }, [](const double*) { return true; });
  float q[2] = {0.5f, 0.5f}, d[2] = {1, 2};
  EXPECT_FALSE(free.tangent_project(q, d, 1));
  EXPECT_EQ(d[1], 2.0f);
}

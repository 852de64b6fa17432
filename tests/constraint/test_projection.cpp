// Projection from random seeds within 0.3 rad of manifold points, at every lane width; every
// converged configuration is re-checked by the double-precision reference (max_violation).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <limits>
#include <random>

#include "lane_widths.hpp"
#include "lanes.hpp"
#include "problems.hpp"

namespace vcmp {
namespace {

struct Outcome {
  int total = 0, converged = 0, bad = 0, outside_limits = 0;
  double worst = 0;  // largest reference residual among converged seeds
};

template <class V>
Outcome run(const problems::Problem& p, const ProjectionSettings& st, const std::vector<std::vector<double>>& seeds,
            ProjectMode mode = ProjectMode::AllLanes) {
  Outcome o;
  ProjectionScratch<V> scratch(*p.set);
  const int W = simd::width<V>;
  const auto& lo = p.set->lower_limits();
  const auto& hi = p.set->upper_limits();
  for (std::size_t first = 0; first < seeds.size(); first += W) {
    auto q = testing::pack<V>(seeds, first);
    const std::uint32_t ok = simd::bits<V>(project(*p.set, st, q.data(), scratch, mode));
    for (int i = 0; i < W && first + i < seeds.size(); ++i) {
      ++o.total;
      const auto qi = testing::unpack(q, i);
      for (std::size_t j = 0; j < qi.size(); ++j)
        if (qi[j] < lo[j] - 1e-6 || qi[j] > hi[j] + 1e-6) ++o.outside_limits;
      if (!((ok >> i) & 1u)) continue;
      ++o.converged;
      const double v = max_violation(*p.set, qi);
      o.worst = std::max(o.worst, v);
      if (v > st.tolerance) ++o.bad;
    }
  }
  return o;
}

// Every constraint of the set at q, stacked: rows of e and of J (stride set.dof()) in the set's order.
template <class V>
void evaluate_stack(const ConstraintSet& set, const V* q, EvalScratch<V>& s, V* e, V* J) {
  int row = 0;
  for (const Constraint& c : set.constraints()) {
    evaluate(set, c, q, s, e + row, J + static_cast<std::size_t>(row) * set.dof());
    row += c.rows;
  }
}

const problems::Problem& problem(int which) {
  static const problems::Problem ps[4] = {problems::plane(), problems::line(), problems::bimanual(), problems::digit_stack()};
  return ps[which];
}

template <class V>
void expect_rate(int which, double rate, int count, ProjectionSettings st = {}) {
  const auto& p = problem(which);
  ASSERT_FALSE(p.manifold.empty()) << p.name;
  // The manifold points really are on the manifold (reference check).
  for (const auto& q : p.manifold) EXPECT_LT(max_violation(*p.set, q), 1e-6) << p.name;
  const auto seeds = problems::seeds(p, count, 0.3, 42 + which);
  const Outcome o = run<V>(p, st, seeds);
  EXPECT_GE(o.converged, rate * o.total) << p.name << " width " << simd::width<V> << ": " << o.converged << "/" << o.total;
  EXPECT_EQ(o.bad, 0) << p.name << " worst reference residual " << o.worst;
  EXPECT_EQ(o.outside_limits, 0) << p.name;
  std::printf("%s width %d: %d/%d converged, worst reference residual %.2e\n", p.name.c_str(), simd::width<V>, o.converged, o.total,
              o.worst);
}

template <class V>
void all_problems() {
  expect_rate<V>(0, 0.99, 400);
  expect_rate<V>(1, 0.99, 400);
  expect_rate<V>(2, 0.99, 400);
  expect_rate<V>(3, 0.95, 400);
}

TEST(Projection, Scalar) { all_problems<simd::Lanes<1>>(); }
#if defined(__AVX2__)
TEST(Projection, Avx2) { all_problems<simd::Lanes<8>>(); }
#endif
#if defined(__AVX512F__)
TEST(Projection, Avx512) { all_problems<simd::Lanes<16>>(); }
#endif
TEST(Projection, DoubleReference) { all_problems<double>(); }

TEST(Projection, OtherMethodsAndStacked) {
  ProjectionSettings outer;
  outer.method = ProjectionMethod::OuterLM;
  expect_rate<simd::Default>(0, 0.99, 160, outer);
  expect_rate<simd::Default>(2, 0.99, 160, outer);
  ProjectionSettings gd;
  gd.method = ProjectionMethod::GradientDescent;
  gd.max_iterations = 200;
  expect_rate<simd::Default>(0, 0.95, 160, gd);
  ProjectionSettings stacked;
  stacked.combination = ProjectionCombination::Stacked;
  expect_rate<simd::Default>(3, 0.95, 160, stacked);
}

TEST(Projection, FirstLaneModeStopsEarly) {
  const auto& p = problem(3);
  const auto seeds = problems::seeds(p, 16, 0.3, 7);
  ProjectionSettings st;
  const Outcome all = run<simd::Default>(p, st, seeds, ProjectMode::AllLanes);
  ProjectionScratch<simd::Default> s(*p.set);
  auto q = testing::pack<simd::Default>(seeds, 0);
  project(*p.set, st, q.data(), s, ProjectMode::AllLanes);
  const int all_iters = s.iterations;
  q = testing::pack<simd::Default>(seeds, 0);
  const auto m = project(*p.set, st, q.data(), s, ProjectMode::FirstLane);
  EXPECT_TRUE(simd::any(m));
  EXPECT_LE(s.iterations, all_iters);
  for (int i = 0; i < simd::width<simd::Default>; ++i)
    if (simd::mask_lane<simd::Default>(m, i)) {
      EXPECT_LE(max_violation(*p.set, testing::unpack(q, i)), st.tolerance);
    }
  EXPECT_GT(all.converged, 0);
}

// A repeated FirstLane call on the same batch keeps the lanes that hold and steps the others
// (the planner's candidate_iterations rely on it), in both combinations.
TEST(Projection, RepeatedFirstLaneCallStepsTheOthers) {
  using V = simd::Default;
  if (simd::width<V> < 2) GTEST_SKIP() << "needs other lanes than the first";
  const auto& p = problem(3);
  const int n = p.set->dof();
  for (auto comb : {ProjectionCombination::Cyclic, ProjectionCombination::Stacked}) {
    ProjectionSettings st;
    st.combination = comb;
    ProjectionScratch<V> s(*p.set);
    int checked = 0;
    for (int trial = 0; trial < 20 && checked < 3; ++trial) {
      auto q = testing::pack<V>(problems::seeds(p, simd::width<V>, 0.3, 300 + trial), 0);
      const std::uint32_t first = simd::bits<V>(project(*p.set, st, q.data(), s, ProjectMode::FirstLane));
      if (!first || first == simd::bits<V>(simd::mask_true<V>())) continue;
      ++checked;
      const auto before = q;
      project(*p.set, st, q.data(), s, ProjectMode::FirstLane);
      int moved = 0;
      for (int l = 0; l < simd::width<V>; ++l) {
        bool changed = false;
        for (int c = 0; c < n; ++c) changed = changed || simd::lane(q[c], l) != simd::lane(before[c], l);
        if ((first >> l) & 1u)
          EXPECT_FALSE(changed) << "lane " << l << " held and moved";
        else
          moved += changed;
      }
      EXPECT_GT(moved, 0) << (comb == ProjectionCombination::Stacked ? "stacked" : "cyclic");
    }
    EXPECT_GT(checked, 0);
  }
}

TEST(Projection, DivergenceGuardStopsLanes) {
  const auto& p = problem(2);
  const auto seeds = problems::seeds(p, 8, 0.3, 9);
  ProjectionSettings st;
  st.max_distance = 1e-3;  // every seed needs to move more than this
  ProjectionScratch<simd::Default> s(*p.set);
  auto q = testing::pack<simd::Default>(seeds, 0);
  const auto m = project(*p.set, st, q.data(), s);
  EXPECT_FALSE(simd::any(m));
  EXPECT_NE(s.diverged, 0u);
  for (int i = 0; i < simd::width<simd::Default>; ++i) {
    double d2 = 0;
    const auto qi = testing::unpack(q, i);
    for (std::size_t j = 0; j < qi.size(); ++j)
      d2 += (qi[j] - seeds[std::min<std::size_t>(i, seeds.size() - 1)][j]) * (qi[j] - seeds[std::min<std::size_t>(i, seeds.size() - 1)][j]);
    EXPECT_LT(std::sqrt(d2), 0.6);  // frozen after the first step that went too far (step cap 0.5)
  }
}

TEST(Projection, JointLimitsClampAndAbstractSphere) {
  // R^3 with bounds, unit sphere: seeds far out project onto the sphere inside the box [-0.9, 0.9]^3.
  ConstraintSet set(3);
  set.set_limits({-0.9, -0.9, -0.9}, {0.9, 0.9, 0.9});
  set.add_user("unit_sphere", 1, [](const auto* q, auto* f, auto* J) {
    f[0] = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] - 1;
    for (int i = 0; i < 3; ++i) J[i] = q[i] + q[i];
  });
  using V = simd::Default;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.9, 0.9);
  std::vector<std::vector<double>> seeds;
  for (int i = 0; i < 64; ++i) seeds.push_back({u(rng), u(rng), u(rng)});
  ProjectionSettings st;
  st.tolerance = 1e-5;
  ProjectionScratch<V> s(set);
  int converged = 0;
  for (std::size_t first = 0; first < seeds.size(); first += simd::width<V>) {
    auto q = testing::pack<V>(seeds, first);
    const auto m = simd::bits<V>(project(set, st, q.data(), s));
    for (int i = 0; i < simd::width<V>; ++i) {
      const auto qi = testing::unpack(q, i);
      for (double x : qi) EXPECT_LE(std::abs(x), 0.9 + 1e-7);
      if (!((m >> i) & 1u))
        std::printf("sphere seed not converged: %g %g %g -> %g %g %g\n", seeds[first + i][0], seeds[first + i][1], seeds[first + i][2],
                    qi[0], qi[1], qi[2]);
      if ((m >> i) & 1u) {
        ++converged;
        EXPECT_NEAR(std::sqrt(qi[0] * qi[0] + qi[1] * qi[1] + qi[2] * qi[2]), 1.0, 1e-5);
      }
    }
  }
  EXPECT_GE(converged, 60);
}

// Every joint bounded: the step's clamp loop without its per-coordinate tests gives the values of
// the general loop. The same sphere in R^3, once alone (all limits finite) and once with a fourth,
// unbounded coordinate no constraint reads (the general loop; its dq is zero): the three shared
// coordinates and the iteration counts are equal bit for bit, the fourth does not move.
template <class V>
void bounded_step_equals_general_step() {
  const auto sphere = [](const auto* q, auto* f, auto* J) {
    f[0] = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] - 1;
    for (int i = 0; i < 3; ++i) J[i] = q[i] + q[i];
  };
  ConstraintSet bounded(3), mixed(4);
  bounded.set_limits({-0.9, -0.9, -0.9}, {0.9, 0.9, 0.9});
  const double inf = std::numeric_limits<double>::infinity();
  mixed.set_limits({-0.9, -0.9, -0.9, -inf}, {0.9, 0.9, 0.9, inf});
  bounded.add_user("unit_sphere", 1, sphere);
  mixed.add_user("unit_sphere", 1, sphere);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.9, 0.9);
  std::vector<std::vector<double>> seeds3, seeds4;
  for (int i = 0; i < 4 * simd::width<V>; ++i) {
    seeds3.push_back({u(rng), u(rng), u(rng)});
    seeds4.push_back({seeds3.back()[0], seeds3.back()[1], seeds3.back()[2], 0.25});
  }
  ProjectionSettings st;
  st.tolerance = 1e-5;
  st.max_step = 0.2;  // the cap binds on the far seeds
  ProjectionScratch<V> s3(bounded), s4(mixed);
  ASSERT_TRUE(s3.finite_limits);
  ASSERT_FALSE(s4.finite_limits);
  int clamped = 0;
  for (std::size_t first = 0; first < seeds3.size(); first += simd::width<V>) {
    auto q3 = testing::pack<V>(seeds3, first);
    auto q4 = testing::pack<V>(seeds4, first);
    const auto m3 = simd::bits<V>(project(bounded, st, q3.data(), s3));
    const auto m4 = simd::bits<V>(project(mixed, st, q4.data(), s4));
    EXPECT_EQ(m3, m4);
    EXPECT_EQ(s3.iterations, s4.iterations);
    for (int i = 0; i < simd::width<V>; ++i) {
      const auto a = testing::unpack(q3, i), b = testing::unpack(q4, i);
      for (int c = 0; c < 3; ++c) {
        ASSERT_EQ(a[c], b[c]) << "lane " << i << " coordinate " << c;
        clamped += std::abs(a[c]) == static_cast<double>(static_cast<simd::Scalar<V>>(0.9));
      }
      EXPECT_EQ(b[3], 0.25);
    }
  }
  EXPECT_GT(clamped, 0);  // some steps end on a limit
}
TEST(Projection, BoundedStepEqualsGeneralStep) {
  bounded_step_equals_general_step<double>();
  testing::for_each_lane_width([](auto lanes) { bounded_step_equals_general_step<typename decltype(lanes)::type>(); });
}

TEST(Projection, CyclicOrderAndAlreadySatisfied) {
  // Seeds already on the manifold converge in one checking cycle and do not move.
  const auto& p = problem(3);
  ProjectionScratch<double> s(*p.set);
  auto q = p.manifold[0];
  const auto q0 = q;
  EXPECT_TRUE(project(*p.set, ProjectionSettings{}, q.data(), s));
  EXPECT_EQ(s.iterations, 1);
  EXPECT_EQ(q, q0);
}

TEST(Cholesky, MatchesEigenAllSizes) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g;
  for (int n = 1; n <= 32; ++n) {
    Eigen::MatrixXd B(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) B(i, j) = g(rng);
    const Eigen::MatrixXd A = B * B.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
    Eigen::VectorXd b(n);
    for (int i = 0; i < n; ++i) b[i] = g(rng);
    const Eigen::VectorXd x = A.llt().solve(b);
    std::vector<double> a(n * n), y(n);
    for (int i = 0; i < n; ++i) {
      y[i] = b[i];
      for (int j = 0; j < n; ++j) a[i * n + j] = A(i, j);
    }
    solve_spd(a.data(), y.data(), n);
    for (int i = 0; i < n; ++i) EXPECT_NEAR(y[i], x[i], 1e-8 * (1 + std::abs(x[i]))) << "n " << n;
  }
}

// A float clamped to a joint limit must be inside the double-precision limit (limits are rounded
// inward to the lane scalar): q is pulled beyond +-120 degrees, whose floats lie outside the doubles.
TEST(Projection, ClampedFloatStaysInsideDoubleLimits) {
  const double lo = -2.0943951023931953, hi = 2.0943951023931953;
  ASSERT_LT(static_cast<double>(static_cast<float>(lo)), lo);  // the case this guards
  for (const float target : {-3.0f, 3.0f}) {
    ConstraintSet set(1);
    set.set_limits({lo}, {hi});
    set.add_user("pull", 1, [target](const auto* q, auto* f, auto* J) {
      using T = std::remove_cvref_t<decltype(q[0])>;
      f[0] = q[0] - T(target);
      J[0] = T(1.0f);
    });
    ProjectionSettings st;
    st.max_iterations = 5;
    ProjectionScratch<float> s(set);
    float q = 0.0f;
    EXPECT_FALSE(project(set, st, &q, s));
    EXPECT_GE(static_cast<double>(q), lo);
    EXPECT_LE(static_cast<double>(q), hi);
  }
}

// The InnerLM step sums J J^T and J^T b over each constraint's columns only
// (Constraint::cols); every other column of the double-precision Jacobian must be zero,
// and on Digit the hands and rods use few columns (the shared base/torso prefix cancels).
TEST(Projection, ConstraintColumnsCoverTheJacobian) {
  for (int which = 0; which < 4; ++which) {
    const auto& p = problem(which);
    const ConstraintSet& set = *p.set;
    const int nd = set.dof();
    const auto seeds = problems::seeds(p, 8, 0.3, 5 + which);
    std::vector<double> value, residual, J;
    for (const auto& q : seeds) {
      evaluate_reference(set, q, value, residual, &J);
      int row = 0;
      for (const Constraint& c : set.constraints()) {
        const std::vector<int> cols = c.cols;
        std::vector<bool> used(nd, false);
        for (int col : cols) used[col] = true;
        for (int r = 0; r < c.rows; ++r)
          for (int col = 0; col < nd; ++col)
            if (!used[col]) EXPECT_LT(std::abs(J[(row + r) * nd + col]), 1e-9) << p.name << " " << c.name << " column " << col;
        row += c.rows;
      }
    }
  }
  const ConstraintSet& digit = *problem(3).set;
  for (const Constraint& c : digit.constraints())
    if (c.type == ConstraintType::Distance || c.base_frame >= 0) EXPECT_LT(static_cast<int>(c.cols.size()), digit.dof() / 3) << c.name;
}

// The InnerLM step (own columns per constraint pair, hinge rows inside their bounds in every lane
// left out) equals the dense damped step J^T (J J^T + lambda I)^-1 e solved by Eigen.
TEST(Projection, StepMatchesDenseSolve) {
  for (int which : {2, 3}) {
    const auto& p = problem(which);
    const ConstraintSet& set = *p.set;
    const int n = set.dof(), k = set.rows();
    ProjectionScratch<double> s(set);
    ProjectionSettings st;
    st.damping = 1e-3;
    for (const auto& q : problems::seeds(p, 8, 0.3, 77 + which)) {
      forward_kinematics(*set.model(), q.data(), *s.eval.kin);
      evaluate_stack(set, q.data(), s.eval, s.e.data(), s.J.data());
      const Eigen::MatrixXd J = Eigen::Map<const Eigen::Matrix<double, -1, -1, Eigen::RowMajor>>(s.J.data(), k, n);
      const Eigen::VectorXd e = Eigen::Map<const Eigen::VectorXd>(s.e.data(), k);
      const Eigen::MatrixXd A = J * J.transpose() + st.damping * Eigen::MatrixXd::Identity(k, k);
      const Eigen::VectorXd want = J.transpose() * A.llt().solve(e);
      detail::projection_step(set, st, 0, set.size(), n, s.e.data(), s.J.data(), s);
      for (int c = 0; c < n; ++c) EXPECT_NEAR(s.dq[c], want[c], 1e-8 * (1 + std::abs(want[c]))) << p.name << " column " << c;
    }
  }
}

// Constraint::cols against central finite differences of the double residual (independent of the
// Jacobian code, which now writes only these columns): every other column's derivative is zero.
TEST(Projection, ConstraintColumnsMatchFiniteDifferences) {
  for (int which = 0; which < 4; ++which) {
    const auto& p = problem(which);
    const ConstraintSet& set = *p.set;
    const int nd = set.dof();
    for (const auto& q0 : problems::seeds(p, 3, 0.3, 11 + which)) {
      std::vector<double> v, ep, em, qp, qm;
      for (int col = 0; col < nd; ++col) {
        qp = q0, qm = q0;
        qp[col] += 1e-6, qm[col] -= 1e-6;
        evaluate_reference(set, qp, v, ep);
        const std::vector<double> vp = v;
        evaluate_reference(set, qm, v, em);
        int row = 0;
        for (const Constraint& c : set.constraints()) {
          const bool listed = std::find(c.cols.begin(), c.cols.end(), col) != c.cols.end();
          for (int r = 0; r < c.rows; ++r)
            if (!listed) EXPECT_LT(std::abs(vp[row + r] - v[row + r]) / 2e-6, 1e-6) << p.name << " " << c.name << " column " << col;
          row += c.rows;
        }
      }
      for (const Constraint& c : set.constraints()) {  // cols and other_cols partition the dofs
        std::vector<int> all(c.cols);
        all.insert(all.end(), c.other_cols.begin(), c.other_cols.end());
        std::sort(all.begin(), all.end());
        ASSERT_EQ(static_cast<int>(all.size()), nd) << c.name;
        for (int j = 0; j < nd; ++j) EXPECT_EQ(all[j], j) << c.name;
      }
    }
  }
}

// The residual-only evaluation (J = nullptr) gives the same residual as the full one, and a
// Jacobian written over a dirty buffer (clean = false) equals one written over zeros.
template <class V>
void residual_only_and_dirty_buffer() {
  for (int which = 0; which < 4; ++which) {
    const auto& p = problem(which);
    const ConstraintSet& set = *p.set;
    const int n = set.dof();
    EvalScratch<V> s(set);
    const auto seeds = problems::seeds(p, simd::width<V>, 0.3, 21 + which);
    const auto q = testing::pack<V>(seeds, 0);
    forward_kinematics(*set.model(), q.data(), *s.kin);
    for (const Constraint& c : set.constraints()) {
      std::vector<V> e1(c.rows), e2(c.rows), J1(c.rows * n, V(0)), J2(c.rows * n, V(simd::Scalar<V>(7)));
      evaluate(set, c, q.data(), s, e1.data(), J1.data());
      evaluate<V>(set, c, q.data(), s, e2.data(), nullptr);
      evaluate(set, c, q.data(), s, e2.data(), J2.data());
      for (int r = 0; r < c.rows; ++r)
        for (int l = 0; l < simd::width<V>; ++l) EXPECT_EQ(simd::lane(e1[r], l), simd::lane(e2[r], l)) << p.name << " " << c.name;
      for (std::size_t i = 0; i < J1.size(); ++i)
        for (int l = 0; l < simd::width<V>; ++l) EXPECT_EQ(simd::lane(J1[i], l), simd::lane(J2[i], l)) << p.name << " " << c.name;
    }
  }
}
TEST(Projection, ResidualOnlyAndDirtyBuffer) {
  residual_only_and_dirty_buffer<double>();
  residual_only_and_dirty_buffer<simd::Default>();
}

// evaluate_residual of every constraint, then evaluate_jacobian of every constraint (the stacked
// projection's order: each Jacobian comes from its own constraint's cached residual values), and
// the interleaved order (cyclic), give exactly evaluate()'s residual and Jacobian, on dirty and
// clean buffers; a user constraint is evaluated again by its functor.
template <class V>
void split_evaluation_equals_evaluate() {
  for (int which = 0; which < 5; ++which) {
    ConstraintSet set = which < 4 ? *problem(which).set : *problem(2).set;
    if (which == 4)  // a user constraint beside the relative pose: q0 + q8 in [-0.1, 0.1]
      set.add_user("sum", 1,
                   []<class W>(const W* q, W* v, W* J) {
                     v[0] = q[0] + q[8];
                     J[0] = W(1);
                     J[8] = W(1);
                   },
                   {-0.1}, {0.1});
    const auto& p = problem(which < 4 ? which : 2);
    const int n = set.dof(), k = set.rows();
    EvalScratch<V> ref(set), split(set);
    const auto seeds = problems::seeds(p, simd::width<V>, 0.3, 31 + which);
    const auto q = testing::pack<V>(seeds, 0);
    forward_kinematics(*set.model(), q.data(), *ref.kin);
    forward_kinematics(*set.model(), q.data(), *split.kin);
    std::vector<V> e1(k), J1(static_cast<std::size_t>(k) * n, V(0));
    evaluate_stack(set, q.data(), ref, e1.data(), J1.data());
    auto expect_equal = [&](const std::vector<V>& a, const std::vector<V>& b, const char* what) {
      for (std::size_t i = 0; i < a.size(); ++i)
        for (int l = 0; l < simd::width<V>; ++l) ASSERT_EQ(simd::lane(a[i], l), simd::lane(b[i], l)) << p.name << " " << what << " " << i;
    };
    for (int interleaved = 0; interleaved < 2; ++interleaved)
      for (int clean = 0; clean < 2; ++clean) {
        std::vector<V> e2(k, V(simd::Scalar<V>(5))), J2(static_cast<std::size_t>(k) * n, V(simd::Scalar<V>(clean ? 0 : 7)));
        int row = 0;
        for (std::size_t ci = 0; ci < set.size(); ++ci) {
          evaluate_residual(set, ci, q.data(), split, e2.data() + row);
          if (interleaved) evaluate_jacobian(set, ci, q.data(), split, J2.data() + static_cast<std::size_t>(row) * n, clean != 0);
          row += set[ci].rows;
        }
        row = 0;
        for (std::size_t ci = 0; !interleaved && ci < set.size(); ++ci) {
          evaluate_jacobian(set, ci, q.data(), split, J2.data() + static_cast<std::size_t>(row) * n, clean != 0);
          row += set[ci].rows;
        }
        expect_equal(e1, e2, "residual");
        expect_equal(J1, J2, "jacobian");
      }
  }
}
// The pose Jacobian written column by column (Constraint::distinct_dofs) equals the one built in
// the two 6 x dof chain buffers, on the relative poses and the feet of the bimanual and Digit stacks.
template <class V>
void direct_pose_columns_equal_buffered() {
  for (int which : {0, 2, 3}) {
    const auto& p = problem(which);
    const ConstraintSet& set = *p.set;
    const int n = set.dof();
    EvalScratch<V> s(set);
    const auto seeds = problems::seeds(p, simd::width<V>, 0.3, 61 + which);
    const auto q = testing::pack<V>(seeds, 0);
    forward_kinematics(*set.model(), q.data(), *s.kin);
    int tested = 0;
    for (const Constraint& c : set.constraints()) {
      if (c.type != ConstraintType::Pose) continue;
      ASSERT_TRUE(c.distinct_dofs) << p.name << " " << c.name;
      Constraint buffered = c;
      buffered.distinct_dofs = false;
      std::vector<V> e1(c.rows), e2(c.rows), J1(c.rows * n, V(0)), J2(c.rows * n, V(0));
      evaluate(set, c, q.data(), s, e1.data(), J1.data());
      evaluate(set, buffered, q.data(), s, e2.data(), J2.data());
      for (std::size_t i = 0; i < J1.size(); ++i)
        for (int l = 0; l < simd::width<V>; ++l)
          ASSERT_EQ(simd::lane(J1[i], l), simd::lane(J2[i], l)) << p.name << " " << c.name << " " << i;
      ++tested;
    }
    EXPECT_GT(tested, 0) << p.name;
  }
}
TEST(Projection, DirectPoseColumnsEqualBuffered) {
  direct_pose_columns_equal_buffered<double>();
  direct_pose_columns_equal_buffered<simd::Default>();
}

// Projecting with the whole-model forward_kinematics (body lists that hold every moving body)
// gives exactly the projection with forward_kinematics_bodies on the lists: bimanual (cyclic,
// one constraint) and Digit (stacked).
TEST(Projection, FullKinematicsPassEqualsBodyList) {
  using V = simd::Default;
  for (int which : {2, 3}) {
    const auto& p = problem(which);
    const ConstraintSet& set = *p.set;
    const int n = set.dof();
    ProjectionScratch<V> full(set), listed(set);
    ASSERT_TRUE(which == 2 ? static_cast<bool>(full.all_bodies[0]) : full.union_all_bodies) << p.name;
    for (auto& a : listed.all_bodies) a = 0;
    listed.union_all_bodies = false;
    ProjectionSettings st;
    st.tolerance = 1e-4;
    st.max_iterations = 51;
    st.damping = which == 2 ? 1e-6 : 1e-3;
    st.combination = which == 2 ? ProjectionCombination::Cyclic : ProjectionCombination::Stacked;
    for (int trial = 0; trial < 3; ++trial) {
      auto q1 = testing::pack<V>(problems::seeds(p, simd::width<V>, 0.3, 140 + trial), 0);
      auto q2 = q1;
      const auto m1 = project(set, st, q1.data(), full);
      const auto m2 = project(set, st, q2.data(), listed);
      EXPECT_EQ(simd::bits<V>(m1), simd::bits<V>(m2)) << p.name;
      EXPECT_EQ(full.iterations, listed.iterations) << p.name;
      EXPECT_GT(full.iterations, 1) << p.name;
      for (int c = 0; c < n; ++c)
        for (int l = 0; l < simd::width<V>; ++l) ASSERT_EQ(simd::lane(q1[c], l), simd::lane(q2[c], l)) << p.name << " " << c;
    }
  }
}

// Panda task-space regions on the plane problem's reference, with the row kinds the benchmark
// suites use: rotation free (plane, lp), all held (lpo), yaw free (maze), and bounds that bind in
// some lanes only; plus the bimanual relative pose.
std::vector<std::shared_ptr<const ConstraintSet>> reduced_row_sets() {
  const auto& plane = problem(0);
  const Constraint& c = (*plane.set)[0];
  using A6 = std::array<double, 6>;
  const A6 los[4] = {{-10, -10, -1e-4, -1000, -1000, -1000},
                     {-10, -1e-4, -1e-4, -1e-4, -1e-4, -1e-4},
                     {-10.01, -10.01, -0.01, -0.01, -0.01, -10.01},
                     {-0.05, -0.05, 0, -0.2, -0.2, -3.0}};
  std::vector<std::shared_ptr<const ConstraintSet>> out;
  for (const A6& lo : los) {
    A6 hi;
    for (int r = 0; r < 6; ++r) hi[r] = r == 2 && lo[r] == 0 ? 0 : -lo[r];
    auto set = std::make_shared<ConstraintSet>(plane.set->model_ptr());
    set->add_task_space("tsr", "panda_grasptarget", c.offset, c.target, lo, hi);
    out.push_back(set);
  }
  out.push_back(problem(2).set);
  return out;
}

// Rows that never bind are known statically: the plane's rotation rows, the maze's yaw row.
TEST(Projection, FreeRowsOfTaskSpaceRegions) {
  const auto sets = reduced_row_sets();
  EXPECT_EQ((*sets[0])[0].free_rows, 070u);
  EXPECT_TRUE((*sets[0])[0].rotation_free);
  EXPECT_EQ((*sets[1])[0].free_rows, 0u);
  EXPECT_EQ((*sets[2])[0].free_rows, 040u);
  EXPECT_FALSE((*sets[2])[0].rotation_free);
  EXPECT_EQ((*sets[3])[0].free_rows, 0u);  // 3.0 rad can bind
}

// The reduced-row step (rows outside their bounds in some stepping lane, and equalities) gives the
// projection of the full 6-row system: same converged lanes, iterations and configurations.
template <class V>
void reduced_rows_equal_full() {
  const auto& plane = problem(0);
  const auto& bim = problem(2);
  const auto sets = reduced_row_sets();
  for (std::size_t w = 0; w < sets.size(); ++w) {
    const ConstraintSet& set = *sets[w];
    const bool bimanual = w + 1 == sets.size();
    const int n = set.dof();
    ProjectionScratch<V> s1(set), s2(set);
    ProjectionSettings full, reduced;
    for (auto* st : {&full, &reduced}) {
      st->tolerance = 1e-4;
      st->max_iterations = 51;
      st->damping = 1e-6;
      st->max_distance = 0;
    }
    full.reduce_rows = false;
    int iterations = 0, converged = 0;
    for (int trial = 0; trial < 12; ++trial) {
      const int W = simd::width<V>;
      auto q1 = testing::pack<V>(problems::seeds(bimanual ? bim : plane, W, trial < 6 ? 0.3 : 1.0, 300 + trial), 0);
      auto q2 = q1;
      const auto m1 = project(set, full, q1.data(), s1);
      const auto m2 = project(set, reduced, q2.data(), s2);
      ASSERT_EQ(simd::bits<V>(m1), simd::bits<V>(m2)) << "set " << w << " trial " << trial;
      ASSERT_EQ(s1.iterations, s2.iterations) << "set " << w << " trial " << trial;
      iterations += s1.iterations;
      converged += __builtin_popcount(simd::bits<V>(m1));
      for (int c = 0; c < n; ++c)
        for (int l = 0; l < W; ++l) ASSERT_EQ(simd::lane(q1[c], l), simd::lane(q2[c], l)) << "set " << w << " trial " << trial << " " << c;
      for (int l = 0; l < W; ++l)  // converged lanes hold the constraint (double-precision reference)
        if ((simd::bits<V>(m2) >> l) & 1u) EXPECT_LE(max_violation(set, testing::unpack(q2, l)), 1.01e-4) << "set " << w;
    }
    EXPECT_GT(iterations, 12 * 2) << "set " << w;
    EXPECT_GT(converged, 0) << "set " << w;
  }
}
// lane_residual(i): the largest residual norm of lane i in the last cycle; for a converged lane
// that cycle took no step, so it is the residual at the returned configuration (float against the
// double-precision reference).
template <class V>
void lane_residual_is_last_cycle_residual() {
  const auto& plane = problem(0);
  const auto sets = reduced_row_sets();
  const ConstraintSet& set = *sets[1];  // held orientation, narrow rows
  ProjectionScratch<V> s(set);
  ProjectionSettings st;
  st.tolerance = 1e-4;
  st.damping = 1e-6;
  st.max_distance = 0;
  int checked = 0;
  for (int trial = 0; trial < 4; ++trial) {
    const int W = simd::width<V>;
    auto q = testing::pack<V>(problems::seeds(plane, W, 0.3, 700 + trial), 0);
    const auto m = project(set, st, q.data(), s);
    for (int l = 0; l < W; ++l) {
      if (!((simd::bits<V>(m) >> l) & 1u)) continue;
      const double r = s.lane_residual(l);
      EXPECT_LE(r, 1e-4);
      EXPECT_NEAR(r, max_violation(set, testing::unpack(q, l)), 2e-6) << "trial " << trial << " lane " << l;
      ++checked;
    }
  }
  EXPECT_GT(checked, 0);
}
TEST(Projection, LaneResidualIsTheLastCycleResidual) {
  lane_residual_is_last_cycle_residual<double>();
  testing::for_each_lane_width([](auto lanes) { lane_residual_is_last_cycle_residual<typename decltype(lanes)::type>(); });
}

TEST(Projection, ReducedRowsEqualFullRows) {
  reduced_rows_equal_full<double>();
  testing::for_each_lane_width([](auto lanes) { reduced_rows_equal_full<typename decltype(lanes)::type>(); });
}

// evaluate_jacobian_rows gives exactly the rows of evaluate_jacobian (on the constraint's columns),
// for row subsets with and without rotation rows, inside and outside the bounds.
template <class V>
void jacobian_rows_equal_full() {
  const auto sets = reduced_row_sets();
  for (std::size_t w = 0; w < sets.size(); ++w) {
    const ConstraintSet& set = *sets[w];
    const Constraint& c = set[0];
    ASSERT_TRUE(jacobian_rows_supported(set, 0));
    const int n = set.dof();
    const auto& p = w + 1 == sets.size() ? problem(2) : problem(0);
    EvalScratch<V> s(set);
    std::vector<V> e(6), J(6 * n), Jr(6 * n);
    for (int trial = 0; trial < 4; ++trial) {
      const auto q = testing::pack<V>(problems::seeds(p, simd::width<V>, 0.5, 500 + trial), 0);
      forward_kinematics(*set.model(), q.data(), *s.kin);
      evaluate_residual(set, 0, q.data(), s, e.data());
      evaluate_jacobian(set, 0, q.data(), s, J.data());
      const std::vector<std::vector<int>> subsets{{0, 1, 2, 3, 4, 5}, {2}, {1, 2}, {0, 4}, {3, 4, 5}, {5}, {0, 2, 3, 5}};
      for (const auto& rows : subsets) {
        evaluate_jacobian_rows(set, 0, s, rows.data(), static_cast<int>(rows.size()), Jr.data());
        for (std::size_t t = 0; t < rows.size(); ++t)
          for (int col : c.cols)
            for (int l = 0; l < simd::width<V>; ++l)
              ASSERT_EQ(simd::lane(Jr[t * n + col], l), simd::lane(J[rows[t] * n + col], l)) << "set " << w << " row " << rows[t];
      }
    }
  }
}
TEST(Projection, JacobianRowsEqualFullRows) {
  jacobian_rows_equal_full<double>();
  jacobian_rows_equal_full<simd::Default>();
}

// The projector's residual of a world-referenced pose with free rotation computes the origin of
// the constraint's frame alone (frame_point_times; no rotation, no log map), multiplying by the
// constant offsets and target without their zero entries (ConstantPose): evaluate_residual /
// evaluate_jacobian / evaluate_jacobian_rows give the plain products' residual and evaluate()'s
// values after forward_kinematics exactly; so do the held orientations, the offset off the last
// joint's axis and the turned and general offsets.
template <class V>
void constant_pose_residuals_equal_full() {
  const auto& plane = problem(0);
  const std::shared_ptr<const Model> model = plane.set->model_ptr();
  const Constraint& pc = (*plane.set)[0];
  using A6 = std::array<double, 6>;
  const A6 free_lo{-10, -1e-4, -1e-4, -1000, -1000, -1000}, free_hi{10, 1e-4, 1e-4, 1000, 1000, 1000};
  const A6 held_lo{-10, -1e-4, -1e-4, -1e-4, -1e-4, -1e-4}, held_hi{10, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4};
  Transformd off_axis = Transformd::identity(), turned = Transformd::identity(), general = Transformd::identity();
  off_axis.p[0] = 0.05;
  turned.r = {0, -1, 0, 1, 0, 0, 0, 0, 1};  // turns the point's frame, leaves its origin
  const double c = std::cos(0.3), s = std::sin(0.3);
  general.r = {c, 0, s, 0, 1, 0, -s, 0, c};
  general.p = {0.01, -0.02, 0.03};
  struct Case {
    const char* name;
    std::shared_ptr<ConstraintSet> set;
  };
  std::vector<Case> cases;
  auto add = [&](const char* name, const std::string& frame, const Transformd& offset, const Transformd& target, const A6& lo,
                 const A6& hi) {
    auto set = std::make_shared<ConstraintSet>(model);
    set->add_task_space("tsr", frame, offset, target, lo, hi);
    cases.push_back({name, set});
  };
  ASSERT_TRUE(pc.rotation_free);
  add("plane", "panda_grasptarget", pc.offset, pc.target, A6{pc.lower[0], pc.lower[1], pc.lower[2], pc.lower[3], pc.lower[4], pc.lower[5]},
      A6{pc.upper[0], pc.upper[1], pc.upper[2], pc.upper[3], pc.upper[4], pc.upper[5]});
  add("line, free rotation", "panda_grasptarget", Transformd::identity(), pc.target, free_lo, free_hi);
  add("line, turned offset", "panda_grasptarget", turned, pc.target, free_lo, free_hi);
  add("line, link 7 origin", "panda_link7", Transformd::identity(), pc.target, free_lo, free_hi);
  add("off the axis", "panda_grasptarget", off_axis, pc.target, free_lo, free_hi);
  add("general offset and target", "panda_grasptarget", general, compose(pc.target, general), free_lo, free_hi);
  add("orientation held", "panda_grasptarget", Transformd::identity(), pc.target, held_lo, held_hi);
  add("orientation held, general", "panda_grasptarget", general, compose(general, pc.target), held_lo, held_hi);
  for (const Case& k : cases) {
    const ConstraintSet& set = *k.set;
    const int n = set.dof();
    EvalScratch<V> ref(set), split(set);
    std::vector<V> e1(6), e2(6), J1(6 * n, V(0)), J2(6 * n, V(0)), Jr(6 * n, V(0));
    for (int trial = 0; trial < 6; ++trial) {
      const auto q = testing::pack<V>(problems::seeds(plane, simd::width<V>, trial < 3 ? 0.3 : 1.0, 700 + trial), 0);
      forward_kinematics(*model, q.data(), *ref.kin);
      forward_kinematics(*model, q.data(), *split.kin);
      evaluate(set, set[0], q.data(), ref, e1.data(), J1.data());
      evaluate_residual(set, 0, q.data(), split, e2.data());
      evaluate_jacobian(set, 0, q.data(), split, J2.data());
      const int rows[3] = {1, 2, 4};
      evaluate_jacobian_rows(set, 0, split, rows, 3, Jr.data());
      // The reference: the residual from the plain products with the lifted constants (as before
      // ConstantPose), the identities skipped.
      const Constraint& cc = set[0];
      const Frame& fr = model->frames[cc.frame];
      Transform<V> H =
          detail::is_identity(fr.offset) ? ref.kin->body_pose[fr.body] : compose(ref.kin->body_pose[fr.body], lift<V>(fr.offset));
      if (!detail::is_identity(cc.offset)) H = compose(H, lift<V>(cc.offset));
      const Transform<V> E = compose(inverse(lift<V>(cc.target)), H);
      V theta;
      const Vec3<V> phi = so3::log(E.r, &theta);
      const V f[6] = {E.p[0], E.p[1], E.p[2], phi.x, phi.y, phi.z};
      V expected[6];
      detail::hinge_residual(cc, f, expected);
      for (int l = 0; l < simd::width<V>; ++l) {
        for (int r = 0; r < 6; ++r)
          ASSERT_EQ(simd::lane(e1[r], l), simd::lane(expected[r], l)) << k.name << " residual row " << r << " against the plain products";
        for (int r = 0; r < 6; ++r) ASSERT_EQ(simd::lane(e1[r], l), simd::lane(e2[r], l)) << k.name << " residual row " << r;
        for (int i = 0; i < 6 * n; ++i) ASSERT_EQ(simd::lane(J1[i], l), simd::lane(J2[i], l)) << k.name << " Jacobian entry " << i;
        for (int t = 0; t < 3; ++t)
          for (int col : set[0].cols)
            ASSERT_EQ(simd::lane(Jr[t * n + col], l), simd::lane(J1[rows[t] * n + col], l)) << k.name << " row " << rows[t];
      }
    }
  }
}
TEST(Projection, ConstantPoseResidualsEqualFull) {
  constant_pose_residuals_equal_full<double>();
  testing::for_each_lane_width([](auto lanes) { constant_pose_residuals_equal_full<typename decltype(lanes)::type>(); });
}

TEST(Projection, SplitEvaluationEqualsEvaluate) {
  split_evaluation_equals_evaluate<double>();
  split_evaluation_equals_evaluate<simd::Default>();
}

// The stacked step's sparse Cholesky (structural non-zeros of the factor only) gives exactly the
// dense factorization's step, in float lanes, on the Digit stack; and the structure is sparse there.
TEST(Projection, SparseStackedStepEqualsDenseStep) {
  using V = simd::Default;
  const auto& p = problem(3);
  const ConstraintSet& set = *p.set;
  const int n = set.dof();
  ProjectionScratch<V> sparse(set), dense(set);
  ASSERT_FALSE(sparse.order.empty());
  dense.order.clear();  // falls back to the dense block loop and solve_spd
  const int k = set.rows();
  EXPECT_LT(static_cast<int>(sparse.chol.size()), k * (k + 1) * (k + 2) / 6);
  ProjectionSettings st;
  st.damping = 1e-3;
  for (int trial = 0; trial < 4; ++trial) {
    const auto seeds = problems::seeds(p, simd::width<V>, 0.3, 90 + trial);
    const auto q = testing::pack<V>(seeds, 0);
    forward_kinematics(*set.model(), q.data(), *sparse.eval.kin);
    evaluate_stack(set, q.data(), sparse.eval, sparse.e.data(), sparse.J.data());
    detail::projection_step(set, st, 0, set.size(), n, sparse.e.data(), sparse.J.data(), sparse);
    detail::projection_step(set, st, 0, set.size(), n, sparse.e.data(), sparse.J.data(), dense);
    for (int c = 0; c < n; ++c)
      for (int l = 0; l < simd::width<V>; ++l) EXPECT_EQ(simd::lane(sparse.dq[c], l), simd::lane(dense.dq[c], l)) << "column " << c;
  }
}

// The stacked InnerLM step (J J^T four dot products at a time, J^T x four columns at a time, the
// factor's rows in groups) equals, bit for bit, the same step written with one sum at a time: each
// entry of J J^T by dot_over_columns, J^T x column by column, the dense solve_spd (which visits the
// factor's structural zeros too: adding their zero products changes no value). Digit stack and the
// bimanual pair (one constraint); double, 1 and 16 lanes. Not 8 lanes on an AVX-512 build: there
// xsimd's fma for the AVX2 batch is a multiply and an add that the compiler may or may not contract,
// depending on the surrounding code, so no two ways of writing a sum need agree bit for bit.
template <class V>
void stacked_step_equals_one_sum_at_a_time() {
  for (int which : {2, 3}) {
    const auto& p = problem(which);
    const ConstraintSet& set = *p.set;
    const int n = set.dof(), k = set.rows();
    const std::size_t m = set.size();
    ProjectionScratch<V> s(set);
    ProjectionSettings st;
    st.damping = 1e-3;
    for (int trial = 0; trial < 3; ++trial) {
      const auto seeds = problems::seeds(p, simd::width<V>, 0.3, 190 + trial);
      const auto q = testing::pack<V>(seeds, 0);
      forward_kinematics(*set.model(), q.data(), *s.eval.kin);
      evaluate_stack(set, q.data(), s.eval, s.e.data(), s.J.data());
      std::vector<int> first(m);
      for (std::size_t c = 1; c < m; ++c) first[c] = first[c - 1] + set[c - 1].rows;
      const V* J = s.J.data();
      std::vector<V> A(static_cast<std::size_t>(k) * k, V(0)), b(k);
      for (std::size_t a = 0; a < m; ++a)
        for (std::size_t c = 0; c <= a; ++c)
          for (int i = 0; i < set[a].rows; ++i)
            for (int j = 0; j < (c == a ? i + 1 : set[c].rows); ++j)
              A[(first[a] + i) * k + first[c] + j] =
                  detail::dot_over_columns(J + (first[a] + i) * n, J + (first[c] + j) * n, s.pair_runs[a * m + c]);
      for (int i = 0; i < k; ++i) {
        A[i * k + i] = A[i * k + i] + lift<V>(st.damping);
        b[i] = s.e[i];
      }
      solve_spd(A.data(), b.data(), k);
      std::vector<V> want(n, V(0));
      for (std::size_t a = 0; a < m; ++a)
        for (int col : set[a].cols) {
          V acc = want[col];
          for (int i = 0; i < set[a].rows; ++i) acc = simd::fma(J[(first[a] + i) * n + col], b[first[a] + i], acc);
          want[col] = acc;
        }
      detail::projection_step(set, st, 0, m, n, s.e.data(), s.J.data(), s);
      for (int c = 0; c < n; ++c)
        for (int l = 0; l < simd::width<V>; ++l)
          EXPECT_EQ(simd::lane(s.dq[c], l), simd::lane(want[c], l)) << p.name << " column " << c << " lane " << l;
    }
  }
}

TEST(Projection, StackedStepEqualsOneSumAtATime) {
  stacked_step_equals_one_sum_at_a_time<double>();
  testing::for_each_lane_width([](auto lanes) { stacked_step_equals_one_sum_at_a_time<typename decltype(lanes)::type>(); });
}

// The CoM constraint's rows (body centres kept from the residual, x and y rows only, written as
// zeros when the CoM is inside the polygon in every lane) equal the hinge matrix times the
// kinematics' com_jacobian, exactly; polygons the CoM is outside of, inside of, and on the edge of.
template <class V>
void com_rows_equal_com_jacobian() {
  using S = simd::Scalar<V>;
  const auto& p = problem(3);
  const auto model = p.set->model_ptr();
  const int n = model->dof_count();
  const std::vector<std::vector<std::array<double, 2>>> polygons = {
      {{-10, -10}, {10, -10}, {10, 10}, {-10, 10}},                                             // inside in every lane
      {{2.0, 2.0}, {2.1, 2.0}, {2.1, 2.1}, {2.0, 2.1}},                                         // outside in every lane
      {{-0.01149, -0.03797}, {-0.01149, 0.00203}, {-0.07149, 0.00203}, {-0.07149, -0.03797}}};  // the problems' support
  for (const auto& poly : polygons) {
    ConstraintSet set(model);
    set.add_com_polygon("com", poly);
    EvalScratch<V> s(set);
    std::vector<V> e(2), J(2 * n, V(1)), jc(3 * n);
    int outside_lanes = 0;
    for (int trial = 0; trial < 4; ++trial) {
      const auto seeds = problems::seeds(p, simd::width<V>, 0.3, 290 + trial);
      const auto q = testing::pack<V>(seeds, 0);
      forward_kinematics(*model, q.data(), *s.kin);
      evaluate_residual(set, 0, q.data(), s, e.data());
      evaluate_jacobian(set, 0, q.data(), s, J.data());
      const EvalCache<V>& k = s.cache[0];
      com_jacobian(*model, *s.kin, jc.data());
      const V on = k.on, interior = k.interior, ux = k.ux, uy = k.uy;
      const V a00 = on * (V(S(1)) - interior * ux * ux), a01 = -on * interior * ux * uy, a11 = on * (V(S(1)) - interior * uy * uy);
      for (int l = 0; l < simd::width<V>; ++l) outside_lanes += simd::lane(on, l) > 0;
      for (int col = 0; col < n; ++col) {
        const V r0 = simd::fma(a00, jc[col], a01 * jc[n + col]);
        const V r1 = simd::fma(a01, jc[col], a11 * jc[n + col]);
        for (int l = 0; l < simd::width<V>; ++l) {
          EXPECT_EQ(simd::lane(J[col], l), simd::lane(r0, l)) << "column " << col << " lane " << l;
          EXPECT_EQ(simd::lane(J[n + col], l), simd::lane(r1, l)) << "column " << col << " lane " << l;
        }
      }
    }
    if (poly[0][0] == -10) EXPECT_EQ(outside_lanes, 0);
    if (poly[0][0] == 2.0) EXPECT_EQ(outside_lanes, 4 * simd::width<V>);
  }
}

TEST(Projection, ComRowsEqualComJacobian) {
  com_rows_equal_com_jacobian<double>();
  testing::for_each_lane_width([](auto lanes) { com_rows_equal_com_jacobian<typename decltype(lanes)::type>(); });
}

// ProjectionSettings::centre_width (narrow rows stepped toward their middle) changes the steps,
// not what a converged lane is: every converged lane holds the constraint per the double-precision
// reference, inside the joint limits, about as many lanes converge as with the plain steps. Seeds
// near each set's manifold (radius 0.02, as the planner's edge points) and far (0.3, 1.0). The
// counts show the option at work: on the held orientation (five rows 2e-4 wide) the centre steps
// need fewer cycles, on sets with at most one such row they are the plain steps.
struct StepCounts {
  int total = 0, converged = 0, bad = 0, outside = 0, iterations = 0, jacobians = 0, calls = 0;
};

template <class V>
StepCounts count_steps(const ConstraintSet& set, const ProjectionSettings& st, const std::vector<std::vector<double>>& seeds) {
  StepCounts o;
  ProjectionScratch<V> s(set);
  const int W = simd::width<V>;
  const auto& lo = set.lower_limits();
  const auto& hi = set.upper_limits();
  for (std::size_t first = 0; first + W <= seeds.size(); first += W) {
    auto q = testing::pack<V>(seeds, first);
    const std::uint32_t ok = simd::bits<V>(project(set, st, q.data(), s));
    ++o.calls;
    o.iterations += s.iterations;
    o.jacobians += s.jacobians;
    for (int i = 0; i < W; ++i) {
      ++o.total;
      const auto qi = testing::unpack(q, i);
      for (std::size_t j = 0; j < qi.size(); ++j)
        if (qi[j] < lo[j] - 1e-6 || qi[j] > hi[j] + 1e-6) ++o.outside;
      if (!((ok >> i) & 1u)) continue;
      ++o.converged;
      if (max_violation(set, qi) > 1.01e-4) ++o.bad;
    }
  }
  return o;
}

template <class V>
void centre_steps() {
  auto sets = reduced_row_sets();                 // plane, held orientation, mixed bounds, maze-like, bimanual
  sets.insert(sets.begin() + 4, problem(1).set);  // the line with zero-width rows (equalities)
  ProjectionSettings plain;
  plain.tolerance = 1e-4;
  plain.max_iterations = 51;
  plain.damping = 1e-6;
  plain.max_distance = 0;
  ProjectionSettings centre = plain;
  centre.centre_width = 0.01;
  const ProjectionSettings* variants[2] = {&plain, &centre};
  for (std::size_t w = 0; w < sets.size(); ++w) {
    const ConstraintSet& set = *sets[w];
    const bool bimanual = w + 1 == sets.size();
    const auto& from = bimanual ? problem(2) : w == 4 ? problem(1) : problem(0);
    // Points of this set's manifold: the reference projection of the source problem's points.
    std::vector<std::vector<double>> points;
    ProjectionSettings ref = plain;
    ref.tolerance = 1e-6;
    for (auto q : from.manifold)
      if (project_reference(set, ref, q)) points.push_back(q);
    ASSERT_GE(points.size(), 2u) << "set " << w;
    for (double radius : {0.02, 0.3, 1.0}) {
      std::mt19937 rng(700 + static_cast<unsigned>(w) + static_cast<unsigned>(radius * 100));
      std::uniform_real_distribution<double> u(-radius, radius);
      std::vector<std::vector<double>> seeds;
      for (int i = 0; i < 96; ++i) {
        auto q = points[i % points.size()];
        for (std::size_t j = 0; j < q.size(); ++j) q[j] = std::clamp(q[j] + u(rng), set.lower_limits()[j], set.upper_limits()[j]);
        seeds.push_back(q);
      }
      StepCounts c[2];
      for (int v = 0; v < 2; ++v) {
        c[v] = count_steps<V>(set, *variants[v], seeds);
        const std::string what = "set " + std::to_string(w) + " radius " + std::to_string(radius) + " variant " + std::to_string(v);
        EXPECT_EQ(c[v].bad, 0) << what;
        EXPECT_EQ(c[v].outside, 0) << what;
        EXPECT_GE(c[v].converged, (radius < 0.5 ? 0.97 : 0.85) * c[0].converged - 1) << what;
      }
      if (simd::width<V> == simd::width<simd::Default>)
        std::printf("set %zu radius %.2f: converged / cycles / Jacobians, plain %d/%d/%d centre %d/%d/%d\n", w, radius, c[0].converged,
                    c[0].iterations, c[0].jacobians, c[1].converged, c[1].iterations, c[1].jacobians);
      if (radius < 0.05) EXPECT_GE(c[0].converged, c[0].total * 0.95) << "set " << w;
      // The centre steps only act on rows narrower than 0.01 that are not equalities: the held
      // orientation's five rows.
      if (w == 1 && radius < 0.05) EXPECT_LT(c[1].iterations, 0.85 * c[0].iterations) << c[1].iterations << " vs " << c[0].iterations;
      if (w != 1 && w != 5) {  // at most one row narrower than 0.01 but not an equality: the plain steps
        EXPECT_EQ(c[1].iterations, c[0].iterations);
        EXPECT_EQ(c[1].converged, c[0].converged);
      }
    }
  }
}
TEST(Projection, CentreStepsConverge) {
  centre_steps<double>();
  testing::for_each_lane_width([](auto lanes) { centre_steps<typename decltype(lanes)::type>(); });
}

// The counter counts the steps: one Jacobian per step.
TEST(Projection, JacobianCountIsTheStepCount) {
  const auto& p = problem(0);
  ProjectionSettings st;
  st.tolerance = 1e-4;
  ProjectionScratch<simd::Default> s(*p.set);
  auto q = testing::pack<simd::Default>(problems::seeds(p, simd::width<simd::Default>, 0.3, 91), 0);
  project(*p.set, st, q.data(), s);
  EXPECT_GE(s.jacobians, s.iterations - 1);  // one constraint: a step in every cycle but the last
  EXPECT_LE(s.jacobians, s.iterations);
}

}  // namespace
}  // namespace vcmp

// Projections per second for the four problems of issue 4 (a: Panda hand on a plane, b: on a line with
// fixed orientation, c: two iiwa 14 arms holding a relative pose, d: Digit feet + CoM + loops + box hold)
// and two more Panda TSRs of issue 7 (e: the plane with its orientation held, f: the maze's TSR)
// at lane widths 16, 8 and 1, and OMPL 1.5's own Newton projection (ompl::base::Constraint::project) on
// the same constraints (our double-precision residual and Jacobian) and the same seeds.
// items/s counts seed configurations; counter "success" is the fraction whose result passes the
// double-precision reference check (every constraint residual <= tolerance).
#include <benchmark/benchmark.h>

#include "../tests/constraint/lanes.hpp"
#include "../tests/constraint/problems.hpp"

#ifdef VCMP_HAVE_OMPL
#include <ompl/base/Constraint.h>
#endif

namespace vcmp {
namespace {

constexpr int kSeeds = 512;
constexpr double kRadius = 0.3;

struct Case {
  problems::Problem problem;
  std::vector<std::vector<double>> seeds;
};

const Case& get_case(int which) {
  static Case cases[6];
  static bool built[6] = {false, false, false, false, false, false};
  if (!built[which]) {
    problems::Problem p = which == 0   ? problems::plane()
                          : which == 1 ? problems::line()
                          : which == 2 ? problems::bimanual()
                          : which == 3 ? problems::digit_stack()
                          : which == 4 ? problems::plane(true)
                                       : problems::maze_tsr();
    cases[which].seeds = problems::seeds(p, kSeeds, kRadius, 1000 + which);
    cases[which].problem = std::move(p);
    built[which] = true;
  }
  return cases[which];
}

template <class V>
void BM_Project(benchmark::State& state, int which, ProjectionCombination combination) {
  const Case& c = get_case(which);
  const ConstraintSet& set = *c.problem.set;
  ProjectionSettings st;
  st.combination = combination;
  ProjectionScratch<V> scratch(set);
  constexpr int W = simd::width<V>;
  std::vector<std::vector<V>> packed;
  for (std::size_t f = 0; f < c.seeds.size(); f += W) packed.push_back(testing::pack<V>(c.seeds, f));
  std::vector<V> q;
  std::int64_t ok = 0, iters = 0, calls = 0;
  for (auto _ : state) {
    ok = 0;
    for (const auto& seed : packed) {
      q = seed;
      ok += __builtin_popcount(simd::bits<V>(project(set, st, q.data(), scratch)));
      iters += scratch.iterations;
      ++calls;
      benchmark::DoNotOptimize(q.data());
    }
  }
  // Success measured once more outside the timed loop with the double-precision reference.
  std::int64_t good = 0;
  for (std::size_t f = 0; f < packed.size(); ++f) {
    q = packed[f];
    const auto m = simd::bits<V>(project(set, st, q.data(), scratch));
    for (int i = 0; i < W; ++i)
      if ((m >> i) & 1u && max_violation(set, testing::unpack(q, i)) <= st.tolerance) ++good;
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(c.seeds.size()));
  state.counters["success"] = static_cast<double>(good) / c.seeds.size();
  state.counters["iterations"] = static_cast<double>(iters) / std::max<std::int64_t>(calls, 1);
  (void)ok;
}

#ifdef VCMP_HAVE_OMPL
/// Our constraint stack (double precision, hinged residual stacked over all constraints) as an OMPL constraint.
class OmplStack : public ompl::base::Constraint {
 public:
  OmplStack(const ConstraintSet& set, double tolerance)
      : ompl::base::Constraint(set.dof(), set.rows(), tolerance), set_(set), scratch_(set), e_(set.rows()), J_(set.rows() * set.dof()) {}
  void function(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> out) const override {
    eval(x);
    for (int r = 0; r < set_.rows(); ++r) out[r] = e_[r];
  }
  void jacobian(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::MatrixXd> out) const override {
    eval(x);
    const int n = set_.dof();
    for (int r = 0; r < set_.rows(); ++r)
      for (int c = 0; c < n; ++c) out(r, c) = J_[r * n + c];
  }

 private:
  void eval(const Eigen::Ref<const Eigen::VectorXd>& x) const {
    q_.assign(x.data(), x.data() + x.size());
    forward_kinematics(*set_.model(), q_.data(), *scratch_.kin);
    int row = 0;
    for (const auto& c : set_.constraints()) {
      evaluate(set_, c, q_.data(), scratch_, e_.data() + row, J_.data() + static_cast<std::size_t>(row) * set_.dof());
      row += c.rows;
    }
  }
  const ConstraintSet& set_;
  mutable EvalScratch<double> scratch_;
  mutable std::vector<double> e_, J_, q_;
};

void BM_OmplProject(benchmark::State& state, int which) {
  const Case& c = get_case(which);
  const ConstraintSet& set = *c.problem.set;
  const ProjectionSettings st;
  OmplStack con(set, st.tolerance);
  con.setMaxIterations(st.max_iterations);
  Eigen::VectorXd x(set.dof());
  for (auto _ : state) {
    for (const auto& s : c.seeds) {
      for (int j = 0; j < set.dof(); ++j) x[j] = s[j];
      benchmark::DoNotOptimize(con.project(x));
    }
  }
  std::int64_t good = 0, returned = 0;
  const auto& lo = set.lower_limits();
  const auto& hi = set.upper_limits();
  for (const auto& s : c.seeds) {
    for (int j = 0; j < set.dof(); ++j) x[j] = s[j];
    if (!con.project(x)) continue;
    ++returned;
    std::vector<double> q(x.data(), x.data() + x.size());
    bool in_limits = true;
    for (int j = 0; j < set.dof(); ++j) in_limits = in_limits && q[j] >= lo[j] - 1e-9 && q[j] <= hi[j] + 1e-9;
    if (in_limits && max_violation(set, q) <= st.tolerance) ++good;
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(c.seeds.size()));
  state.counters["success"] = static_cast<double>(good) / c.seeds.size();
  state.counters["ompl_returned_true"] = static_cast<double>(returned) / c.seeds.size();
}
#endif

const char* kNames[6] = {"a_panda_plane", "b_panda_line", "c_iiwa_bimanual", "d_digit", "e_panda_plane_held", "f_panda_maze_tsr"};

const bool registered = [] {
  for (int w = 0; w < 6; ++w) {
    const std::string n = kNames[w];
    for (auto comb : {ProjectionCombination::Cyclic, ProjectionCombination::Stacked}) {
      if (comb == ProjectionCombination::Stacked && w != 3) continue;  // one constraint: identical
      const std::string suffix = comb == ProjectionCombination::Stacked ? "_stacked" : "";
#if defined(__AVX512F__)
      benchmark::RegisterBenchmark(("Projection/" + n + suffix + "/lanes16").c_str(), BM_Project<simd::Lanes<16>>, w, comb)
          ->Unit(benchmark::kMicrosecond);
#endif
#if defined(__AVX2__)
      benchmark::RegisterBenchmark(("Projection/" + n + suffix + "/lanes8").c_str(), BM_Project<simd::Lanes<8>>, w, comb)
          ->Unit(benchmark::kMicrosecond);
#endif
      benchmark::RegisterBenchmark(("Projection/" + n + suffix + "/lanes1").c_str(), BM_Project<simd::Lanes<1>>, w, comb)
          ->Unit(benchmark::kMicrosecond);
    }
#ifdef VCMP_HAVE_OMPL
    benchmark::RegisterBenchmark(("Projection/" + n + "/ompl_newton").c_str(), BM_OmplProject, w)->Unit(benchmark::kMicrosecond);
#endif
  }
  return true;
}();

}  // namespace
}  // namespace vcmp

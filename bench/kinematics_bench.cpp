// Forward kinematics with all sphere centres (forward_kinematics_spheres; fk_then_spheres is the
// two-pass forward_kinematics + sphere_centres; fk_sphere_centres is forward_kinematics_sphere_centres,
// sphere centres without link poses), and one frame Jacobian, per configuration, at lane
// widths 16, 8 and 1, for the built-in Panda and for Digit (floating base). items/s counts
// configurations, so ns per configuration = 1e9 / items_per_second.
#include <benchmark/benchmark.h>

#include <random>
#include <string>
#include <vector>

#include "bench_robots.hpp"
#include "vcmp/robot/kinematics.hpp"

namespace {

using namespace vcmp;
using bench::batches;
using bench::robot;

enum class Pass { one, two, centres_only };

template <class V, Pass P = Pass::one>
void fk_spheres(benchmark::State& state, const std::string& name) {
  const Model& m = robot(name);
  KinematicsData<V> d(m);
  const auto qs = batches<V>(m);
  std::size_t i = 0;
  for (auto _ : state) {
    if constexpr (P == Pass::two) {
      forward_kinematics(m, qs[i++ & 63].data(), d);
      sphere_centres(m, d);
    } else if constexpr (P == Pass::one) {
      forward_kinematics_spheres(m, qs[i++ & 63].data(), d);
    } else {
      forward_kinematics_sphere_centres(m, qs[i++ & 63].data(), d);
    }
    benchmark::DoNotOptimize(d.sx.data());
    benchmark::DoNotOptimize(d.sy.data());
    benchmark::DoNotOptimize(d.sz.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * simd::width<V>);
  state.counters["spheres"] = m.sphere_count();
}

template <class V>
void frame_jac(benchmark::State& state, const std::string& name, const std::string& frame) {
  const Model& m = robot(name);
  KinematicsData<V> d(m);
  const auto qs = batches<V>(m);
  const int f = m.frame_index(frame);
  std::vector<V> J(6 * m.dof_count());
  std::size_t i = 0;
  for (auto _ : state) {
    forward_kinematics(m, qs[i++ & 63].data(), d);
    frame_jacobian(m, d, f, J.data());
    benchmark::DoNotOptimize(J.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * simd::width<V>);
}

// Named per lane width (BENCHMARK_CAPTURE takes no template arguments).
#define VCMP_KINEMATICS_BENCH(W, V)                                                                           \
  void fk_spheres_##W(benchmark::State& s, const char* r) { fk_spheres<V>(s, r); }                            \
  void fk_then_spheres_##W(benchmark::State& s, const char* r) { fk_spheres<V, Pass::two>(s, r); }            \
  void fk_sphere_centres_##W(benchmark::State& s, const char* r) { fk_spheres<V, Pass::centres_only>(s, r); } \
  void frame_jacobian_##W(benchmark::State& s, const char* r, const char* f) { frame_jac<V>(s, r, f); }       \
  BENCHMARK_CAPTURE(fk_spheres_##W, panda, "panda");                                                          \
  BENCHMARK_CAPTURE(fk_spheres_##W, digit, "digit");                                                          \
  BENCHMARK_CAPTURE(fk_then_spheres_##W, panda, "panda");                                                     \
  BENCHMARK_CAPTURE(fk_sphere_centres_##W, panda, "panda");                                                   \
  BENCHMARK_CAPTURE(fk_sphere_centres_##W, digit, "digit");                                                   \
  BENCHMARK_CAPTURE(frame_jacobian_##W, panda_grasptarget, "panda", "panda_grasptarget");                     \
  BENCHMARK_CAPTURE(frame_jacobian_##W, digit_left_toe_roll, "digit", "left_toe_roll");

VCMP_FOR_EACH_BENCH_WIDTH(VCMP_KINEMATICS_BENCH)

}  // namespace

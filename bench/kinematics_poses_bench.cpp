// Link poses alone, per configuration: fk (forward_kinematics, every body), fk_chain
// (forward_kinematics_chain of one frame's chain) and fk_bodies (forward_kinematics_bodies of that
// chain), at lane widths 16, 8 and 1. In a file of its own: next to kinematics_bench.cpp's
// benchmarks, these extra callers changed how that file's kernels were compiled (1.2-1.35x slower).
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "bench_robots.hpp"
#include "vcmp/robot/kinematics.hpp"

namespace {

using namespace vcmp;
using bench::batches;
using bench::robot;

enum class Poses { all, chain, bodies };

template <class V, Poses P>
void fk_poses(benchmark::State& state, const std::string& name, const std::string& frame) {
  const Model& m = robot(name);
  KinematicsData<V> d(m);
  const auto qs = batches<V>(m);
  std::vector<int> chain;
  for (int b = m.frames[m.frame_index(frame)].body; b >= 0; b = m.bodies[b].parent) chain.insert(chain.begin(), b);
  std::size_t i = 0;
  for (auto _ : state) {
    if constexpr (P == Poses::all)
      forward_kinematics(m, qs[i++ & 63].data(), d);
    else if constexpr (P == Poses::chain)
      forward_kinematics_chain(m, qs[i++ & 63].data(), d, chain);
    else
      forward_kinematics_bodies(m, qs[i++ & 63].data(), d, chain);
    benchmark::DoNotOptimize(d.body_pose.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * simd::width<V>);
}

// Named per lane width (BENCHMARK_CAPTURE takes no template arguments).
#define VCMP_POSES_BENCH(W, V)                                                                                   \
  void fk_##W(benchmark::State& s, const char* r, const char* f) { fk_poses<V, Poses::all>(s, r, f); }           \
  void fk_chain_##W(benchmark::State& s, const char* r, const char* f) { fk_poses<V, Poses::chain>(s, r, f); }   \
  void fk_bodies_##W(benchmark::State& s, const char* r, const char* f) { fk_poses<V, Poses::bodies>(s, r, f); } \
  BENCHMARK_CAPTURE(fk_##W, panda, "panda", "panda_grasptarget");                                                \
  BENCHMARK_CAPTURE(fk_chain_##W, panda_grasptarget, "panda", "panda_grasptarget");                              \
  BENCHMARK_CAPTURE(fk_chain_##W, digit_left_toe_roll, "digit", "left_toe_roll");                                \
  BENCHMARK_CAPTURE(fk_bodies_##W, panda_grasptarget, "panda", "panda_grasptarget");

VCMP_FOR_EACH_BENCH_WIDTH(VCMP_POSES_BENCH)

}  // namespace

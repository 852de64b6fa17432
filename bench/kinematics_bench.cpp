// Forward kinematics with all sphere centres (forward_kinematics_spheres; fk_then_spheres is the
// two-pass forward_kinematics + sphere_centres; fk_sphere_centres is forward_kinematics_sphere_centres,
// sphere centres without link poses), link poses alone (fk: forward_kinematics; fk_chain:
// forward_kinematics_chain of one frame's chain; fk_bodies: forward_kinematics_bodies of that chain),
// and one frame Jacobian, per configuration, at lane
// widths 16, 8 and 1, for the built-in Panda and for Digit (floating base). items/s counts
// configurations, so ns per configuration = 1e9 / items_per_second.
#include <benchmark/benchmark.h>

#include <random>
#include <string>
#include <vector>

#include "vcmp/io/robot_loader.hpp"
#include "vcmp/robot/kinematics.hpp"

namespace {

using namespace vcmp;

const Model& robot(const std::string& name) {
  static const Model panda = load_robot("panda");
  static const Model digit = load_urdf(std::string(VCMP_SHARED_DIR) + "/robots/digit/digit_model_floating_spherized.urdf");
  return name == "panda" ? panda : digit;
}

/// 64 batches of random configurations, cycled through so inputs vary.
template <class V>
std::vector<std::vector<V>> batches(const Model& m) {
  std::mt19937 rng(3);
  std::vector<std::vector<V>> out(64, std::vector<V>(m.dof_count()));
  for (auto& b : out)
    for (int j = 0; j < m.dof_count(); ++j) {
      simd::Scalar<V> buf[simd::width<V>];
      for (auto& x : buf) x = std::uniform_real_distribution<float>(m.dofs[j].lower, m.dofs[j].upper)(rng);
      b[j] = simd::load<V>(buf);
    }
  return out;
}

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
#define VCMP_KINEMATICS_BENCH(W, V)                                                                              \
  void fk_spheres_##W(benchmark::State& s, const char* r) { fk_spheres<V>(s, r); }                               \
  void fk_then_spheres_##W(benchmark::State& s, const char* r) { fk_spheres<V, Pass::two>(s, r); }               \
  void fk_sphere_centres_##W(benchmark::State& s, const char* r) { fk_spheres<V, Pass::centres_only>(s, r); }    \
  void frame_jacobian_##W(benchmark::State& s, const char* r, const char* f) { frame_jac<V>(s, r, f); }          \
  void fk_##W(benchmark::State& s, const char* r, const char* f) { fk_poses<V, Poses::all>(s, r, f); }           \
  void fk_chain_##W(benchmark::State& s, const char* r, const char* f) { fk_poses<V, Poses::chain>(s, r, f); }   \
  void fk_bodies_##W(benchmark::State& s, const char* r, const char* f) { fk_poses<V, Poses::bodies>(s, r, f); } \
  BENCHMARK_CAPTURE(fk_##W, panda, "panda", "panda_grasptarget");                                                \
  BENCHMARK_CAPTURE(fk_chain_##W, panda_grasptarget, "panda", "panda_grasptarget");                              \
  BENCHMARK_CAPTURE(fk_chain_##W, digit_left_toe_roll, "digit", "left_toe_roll");                                \
  BENCHMARK_CAPTURE(fk_bodies_##W, panda_grasptarget, "panda", "panda_grasptarget");                             \
  BENCHMARK_CAPTURE(fk_spheres_##W, panda, "panda");                                                             \
  BENCHMARK_CAPTURE(fk_spheres_##W, digit, "digit");                                                             \
  BENCHMARK_CAPTURE(fk_then_spheres_##W, panda, "panda");                                                        \
  BENCHMARK_CAPTURE(fk_sphere_centres_##W, panda, "panda");                                                      \
  BENCHMARK_CAPTURE(fk_sphere_centres_##W, digit, "digit");                                                      \
  BENCHMARK_CAPTURE(frame_jacobian_##W, panda_grasptarget, "panda", "panda_grasptarget");                        \
  BENCHMARK_CAPTURE(frame_jacobian_##W, digit_left_toe_roll, "digit", "left_toe_roll");

#if defined(__AVX512F__)
VCMP_KINEMATICS_BENCH(16, simd::Lanes<16>)
#endif
#if defined(__AVX2__)
VCMP_KINEMATICS_BENCH(8, simd::Lanes<8>)
#endif
VCMP_KINEMATICS_BENCH(1, float)

}  // namespace

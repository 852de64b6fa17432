// Robots, random configuration batches and the lane widths shared by the kinematics micro-benchmarks.
#pragma once

#include <random>
#include <string>
#include <vector>

#include "vcmp/io/robot_loader.hpp"
#include "vcmp/simd.hpp"

namespace vcmp::bench {

/// The built-in Panda, or Digit (floating base) from ../shared.
inline const Model& robot(const std::string& name) {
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

}  // namespace vcmp::bench

// BENCH(W, V) for every lane width the build allows: 16 (AVX-512), 8 (AVX2) and 1.
#if defined(__AVX512F__)
#define VCMP_BENCH_WIDTH_16(BENCH) BENCH(16, vcmp::simd::Lanes<16>)
#else
#define VCMP_BENCH_WIDTH_16(BENCH)
#endif
#if defined(__AVX2__)
#define VCMP_BENCH_WIDTH_8(BENCH) BENCH(8, vcmp::simd::Lanes<8>)
#else
#define VCMP_BENCH_WIDTH_8(BENCH)
#endif
#define VCMP_FOR_EACH_BENCH_WIDTH(BENCH) VCMP_BENCH_WIDTH_16(BENCH) VCMP_BENCH_WIDTH_8(BENCH) BENCH(1, float)

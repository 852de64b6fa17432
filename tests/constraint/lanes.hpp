// Packing per-lane double configurations into lane types (tests and benchmarks).
#pragma once

#include <vector>

#include "vcmp/simd.hpp"

namespace vcmp::testing {

/// q[j] lane i = configs[first + i][j] (the last configuration repeats past the end).
template <class V>
std::vector<V> pack(const std::vector<std::vector<double>>& configs, std::size_t first) {
  const std::size_t n = configs[0].size();
  std::vector<V> q(n, V(0));
  for (std::size_t j = 0; j < n; ++j)
    for (int i = 0; i < simd::width<V>; ++i) {
      const std::size_t k = std::min(first + i, configs.size() - 1);
      simd::set_lane(q[j], i, static_cast<simd::Scalar<V>>(configs[k][j]));
    }
  return q;
}

template <class V>
std::vector<double> unpack(const std::vector<V>& q, int lane) {
  std::vector<double> out(q.size());
  for (std::size_t j = 0; j < q.size(); ++j) out[j] = static_cast<double>(simd::lane(q[j], lane));
  return out;
}

}  // namespace vcmp::testing

// The unit sphere |q| = 1 in R^3 as a FunctionSpace constraint: residual |q| - 1, Jacobian q / |q|
// (batched), and the same residual in double for the path checker; the sphere with a walled equator.
#pragma once

#include <cmath>
#include <memory>
#include <vector>

#include "vcmp/planning/space.hpp"

namespace vcmp::planning::test {

template <class V>
void constrain_to_unit_sphere(FunctionSpace<V>& s) {
  s.set_constraint(
      1,
      [](const V* q, V* f, V* J) {
        const V r = simd::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
        f[0] = r - V(1.0f);
        const V inv = V(1.0f) / simd::max(r, V(1e-6f));
        for (int j = 0; j < 3; ++j) J[j] = q[j] * inv;
      },
      [](const double* q, double* f) { f[0] = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]) - 1; });
}

/// The unit sphere with an equatorial wall (|z| < 0.1) open only where x > 0.8, in the box [-2, 2]^3.
template <class V>
std::unique_ptr<Space<V>> walled_unit_sphere() {
  auto batch = [](const V* q) { return !((simd::abs(q[2]) < V(0.1f)) && (q[0] < V(0.8f))); };
  auto point = [](const double* q) { return !(std::abs(q[2]) < 0.1 && q[0] < 0.8); };
  auto s = std::make_unique<FunctionSpace<V>>(std::vector<double>{-2, -2, -2}, std::vector<double>{2, 2, 2}, batch, point);
  constrain_to_unit_sphere(*s);
  return s;
}

}  // namespace vcmp::planning::test

// The unit sphere |q| = 1 in R^3 as a FunctionSpace constraint: residual |q| - 1, Jacobian q / |q|
// (batched), and the same residual in double for the path checker.
#pragma once

#include <cmath>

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

}  // namespace vcmp::planning::test

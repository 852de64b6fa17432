// Nearest neighbour by linear scan over node blocks stored structure-of-arrays, for the planner's trees.
#pragma once

#include <cstddef>
#include <limits>

#include "vcmp/simd.hpp"

namespace vcmp::planning {

/// Nodes in blocks of W = simd::width<V>: block b holds coordinate j of nodes b W .. b W + W - 1 at
/// soa[(b dof + j) W + lane]; slots past `size` must hold values far from every query (the tree
/// fills them with 1e15). Returns the index of the first node (in index order) nearest to x, and
/// its squared distance in *d2 (computed as the scan computes it). size >= 1.
///
/// Per lane the smallest squared distance and the block it came from are kept (the block as a
/// float, exact below 2^24 blocks; the strict < keeps the earlier block), then the lanes are
/// reduced with ties to the smaller node index: the same node as a scalar scan with strict <.
template <class V>
int nearest_in_blocks(const float* soa, int size, int dof, const float* x, float* d2) {
  constexpr int W = simd::width<V>;
  const int blocks = (size + W - 1) / W;
  V best(std::numeric_limits<float>::infinity()), from(0.0f);
  for (int b = 0; b < blocks; ++b) {
    const float* base = soa + static_cast<std::size_t>(b) * dof * W;
    V acc(0.0f);
    for (int j = 0; j < dof; ++j) {
      const V d = simd::load<V>(base + static_cast<std::size_t>(j) * W) - V(x[j]);
      acc = simd::fma(d, d, acc);
    }
    const auto closer = acc < best;
    best = simd::select(closer, acc, best);
    from = simd::select(closer, V(static_cast<float>(b)), from);
  }
  alignas(64) float bd[W], bb[W];
  simd::store(bd, best);
  simd::store(bb, from);
  float dmin = bd[0];
  int arg = static_cast<int>(bb[0]) * W;
  for (int l = 1; l < W; ++l) {
    const int i = static_cast<int>(bb[l]) * W + l;
    if (bd[l] < dmin || (bd[l] == dmin && i < arg)) dmin = bd[l], arg = i;
  }
  *d2 = dmin;
  return arg;
}

}  // namespace vcmp::planning

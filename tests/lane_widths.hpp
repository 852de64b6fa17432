// The float lane widths a test runs at: one lane always, 8 and 16 where the build's flags allow.
#pragma once

#include <type_traits>

#include "vcmp/simd.hpp"

namespace vcmp::testing {

/// Calls f(std::type_identity<V>{}) for V = Lanes<1>, Lanes<8> (AVX2), Lanes<16> (AVX-512).
template <class F>
void for_each_lane_width(F&& f) {
  f(std::type_identity<simd::Lanes<1>>{});
#if defined(__AVX2__)
  f(std::type_identity<simd::Lanes<8>>{});
#endif
#if defined(__AVX512F__)
  f(std::type_identity<simd::Lanes<16>>{});
#endif
}

}  // namespace vcmp::testing

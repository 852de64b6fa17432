// The SIMD adapter at every lane width (16, 8, float) against scalar double references: sincos
// (short path and the general fallback), exact sqrt, single-rounding fma/fnma, select, any/all,
// lane masks.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "vcmp/simd.hpp"

#if defined(__AVX512F__)
#define VCMP_WIDEST 16
#elif defined(__AVX2__)
#define VCMP_WIDEST 8
#else
#define VCMP_WIDEST 1
#endif

namespace vcmp::test {
namespace {

template <class V>
V from(const std::vector<float>& x, std::size_t at) {
  alignas(64) float buf[simd::width<V>];
  for (int l = 0; l < simd::width<V>; ++l) buf[l] = x[at + l];
  return simd::load<V>(buf);
}

template <class V>
double max_sincos_error(const std::vector<float>& x) {
  double worst = 0;
  for (std::size_t i = 0; i + simd::width<V> <= x.size(); i += simd::width<V>) {
    const auto [s, c] = simd::sincos(from<V>(x, i));
    for (int l = 0; l < simd::width<V>; ++l) {
      const double a = x[i + l];
      worst = std::max({worst, std::abs(simd::lane(s, l) - std::sin(a)), std::abs(simd::lane(c, l) - std::cos(a))});
    }
  }
  return worst;
}

std::vector<float> angles(double range, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<float> x(n);
  for (auto& v : x) v = static_cast<float>(std::uniform_real_distribution<double>(-range, range)(rng));
  x[0] = 0.0f;
  x[1] = -0.0f;
  x[2] = static_cast<float>(range);
  x[3] = 1e-30f;
  return x;
}

template <class V>
void check_sincos() {
  // Joint ranges, a full turn, the edge of the short path, and beyond it (general xsimd path).
  for (double range : {3.0, 6.3, 100.0, 8192.0, 1e5}) {
    const double e = max_sincos_error<V>(angles(range, 64000, 7));
    EXPECT_LT(e, 2e-7) << simd::width<V> << " lanes, |angle| <= " << range;
  }
  // A batch with one lane beyond the short range takes the general path for all lanes.
  std::vector<float> x = angles(3.0, 64, 3);
  x[5] = 3e4f;
  EXPECT_LT(max_sincos_error<V>(x), 2e-7);
  // Tiny angles keep their relative accuracy: sin(a) = a.
  const auto [s, c] = simd::sincos(V(1e-20f));
  EXPECT_EQ(simd::lane(s, 0), 1e-20f);
  EXPECT_EQ(simd::lane(c, 0), 1.0f);
}

template <class V>
void check_arithmetic() {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-10, 10);
  for (int it = 0; it < 2000; ++it) {
    std::vector<float> a(16), b(16), c(16);
    for (int l = 0; l < 16; ++l) a[l] = u(rng), b[l] = u(rng), c[l] = u(rng);
    const V va = from<V>(a, 0), vb = from<V>(b, 0), vc = from<V>(c, 0);
    const V f = simd::fma(va, vb, vc), g = simd::fnma(va, vb, vc), r = simd::sqrt(simd::abs(va));
    const V lo = simd::min(va, vb), hi = simd::max(va, vb);
    const V sel = simd::select(va < vb, vc, va);
    for (int l = 0; l < simd::width<V>; ++l) {
      // One rounding: the float nearest to the exact double result (a*b is exact in double).
      EXPECT_EQ(simd::lane(f, l), static_cast<float>(static_cast<double>(a[l]) * b[l] + c[l]));
      EXPECT_EQ(simd::lane(g, l), static_cast<float>(c[l] - static_cast<double>(a[l]) * b[l]));
      EXPECT_EQ(simd::lane(r, l), std::sqrt(std::abs(a[l])));  // correctly rounded, not rsqrt-based
      EXPECT_EQ(simd::lane(lo, l), std::min(a[l], b[l]));
      EXPECT_EQ(simd::lane(hi, l), std::max(a[l], b[l]));
      EXPECT_EQ(simd::lane(sel, l), a[l] < b[l] ? c[l] : a[l]);
    }
  }
}

template <class V>
void check_masks() {
  constexpr int n = simd::width<V>;
  const V i = simd::iota<V>();
  for (int l = 0; l < n; ++l) EXPECT_EQ(simd::lane(i, l), static_cast<float>(l));
  EXPECT_TRUE(simd::all(simd::mask_true<V>()));
  EXPECT_FALSE(simd::any(simd::mask_false<V>()));
  for (int k = 0; k < n; ++k) {
    const auto m = i == V(static_cast<float>(k));  // exactly lane k
    EXPECT_TRUE(simd::any(m));
    EXPECT_EQ(simd::all(m), n == 1);
    EXPECT_EQ(simd::bits<V>(m), 1u << k);
    EXPECT_TRUE(simd::mask_lane<V>(m, k));
    EXPECT_EQ(simd::bits<V>(simd::from_bits<V>(1u << k)), 1u << k);
  }
  V v = V(0.0f);
  simd::set_lane(v, n - 1, 2.5f);
  EXPECT_EQ(simd::lane(v, n - 1), 2.5f);
  EXPECT_EQ(simd::reduce_add(v), 2.5f);
  EXPECT_EQ(simd::reduce_max(v), 2.5f);
  // Every lane pattern of bits, and the smallest / largest lane wherever it is (infinities included).
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(-5, 5);
  for (int it = 0; it < 500; ++it) {
    std::vector<float> a(16);
    for (float& x : a) x = u(rng);
    if (it % 7 == 0) a[it % n] = std::numeric_limits<float>::infinity();
    if (it % 11 == 0) a[(it / 11) % n] = -std::numeric_limits<float>::infinity();
    const V va = from<V>(a, 0);
    float lo = a[0], hi = a[0];
    std::uint32_t want = 0;
    for (int l = 0; l < n; ++l) lo = std::min(lo, a[l]), hi = std::max(hi, a[l]), want |= (a[l] > 0 ? 1u : 0u) << l;
    EXPECT_EQ(simd::reduce_min(va), lo);
    EXPECT_EQ(simd::reduce_max(va), hi);
    EXPECT_EQ(simd::bits<V>(va > V(0.0f)), want);
    EXPECT_EQ(simd::bits<V>(simd::from_bits<V>(want)), want);
  }
}

template <class V>
void check_all() {
  check_sincos<V>();
  check_arithmetic<V>();
  check_masks<V>();
}

#if defined(__AVX512F__)
TEST(Simd, Lanes16) { check_all<simd::Lanes<16>>(); }
#endif
#if defined(__AVX2__)
TEST(Simd, Lanes8) { check_all<simd::Lanes<8>>(); }
#endif
TEST(Simd, Float) { check_all<float>(); }

TEST(Simd, DefaultLanesIsABuiltWidth) {
  constexpr int widest = simd::width<simd::Lanes<VCMP_WIDEST>>;
  EXPECT_EQ(simd::width<simd::Default>, VCMP_DEFAULT_LANES);
  EXPECT_LE(simd::width<simd::Default>, widest);
}

TEST(Simd, NanGivesNanNotGarbage) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const auto [s, c] = simd::sincos(simd::Default(nan));
  EXPECT_TRUE(std::isnan(simd::lane(s, 0)));
  EXPECT_TRUE(std::isnan(simd::lane(c, 0)));
}

}  // namespace
}  // namespace vcmp::test

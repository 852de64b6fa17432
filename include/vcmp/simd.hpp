// Thin SIMD adapter over xsimd: one robot configuration per lane.
// Lane types: Lanes<16> (AVX-512), Lanes<8> (AVX2), Lanes<1> (plain float); kernels are
// templates over the lane type, so `double` also works as a one-lane scalar reference.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <utility>
#include <xsimd/xsimd.hpp>

#ifndef VCMP_DEFAULT_LANES
#if defined(__AVX512F__)
#define VCMP_DEFAULT_LANES 16
#elif defined(__AVX2__)
#define VCMP_DEFAULT_LANES 8
#else
#define VCMP_DEFAULT_LANES 1
#endif
#endif

namespace vcmp::simd {

template <int N>
struct LaneSelect;
template <>
struct LaneSelect<1> {
  using type = float;
};
#if defined(__AVX2__)
template <>
struct LaneSelect<8> {
  using type = xsimd::batch<float, xsimd::avx2>;
};
#endif
#if defined(__AVX512F__)
template <>
struct LaneSelect<16> {
  using type = xsimd::batch<float, xsimd::avx512f>;
};
#endif

/// Float lanes of width N (1, 8 or 16; 8 and 16 need AVX2 / AVX-512 at build time).
template <int N>
using Lanes = typename LaneSelect<N>::type;
/// The build's default lane type.
using Default = Lanes<VCMP_DEFAULT_LANES>;

template <class V>
struct Traits {
  using scalar = typename V::value_type;
  using mask = typename V::batch_bool_type;
  static constexpr int width = static_cast<int>(V::size);
};
template <>
struct Traits<float> {
  using scalar = float;
  using mask = bool;
  static constexpr int width = 1;
};
template <>
struct Traits<double> {
  using scalar = double;
  using mask = bool;
  static constexpr int width = 1;
};

template <class V>
using Scalar = typename Traits<V>::scalar;
template <class V>
using Mask = typename Traits<V>::mask;
template <class V>
inline constexpr int width = Traits<V>::width;
template <class V>
inline constexpr bool is_scalar = std::is_floating_point_v<V>;

// ---- construction, memory -------------------------------------------------------------
template <class V>
inline V broadcast(Scalar<V> s) {
  return V(s);
}
template <class V>
inline V load(const Scalar<V>* p) {
  if constexpr (is_scalar<V>)
    return *p;
  else
    return V::load_unaligned(p);
}
template <class V>
inline void store(Scalar<V>* p, const V& v) {
  if constexpr (is_scalar<V>)
    *p = v;
  else
    v.store_unaligned(p);
}
template <class V>
inline Scalar<V> lane(const V& v, int i) {
  if constexpr (is_scalar<V>) {
    (void)i;
    return v;
  } else {
    alignas(64) Scalar<V> buf[width<V>];
    v.store_aligned(buf);
    return buf[i];
  }
}
template <class V>
inline void set_lane(V& v, int i, Scalar<V> s) {
  if constexpr (is_scalar<V>) {
    (void)i;
    v = s;
  } else {
    alignas(64) Scalar<V> buf[width<V>];
    v.store_aligned(buf);
    buf[i] = s;
    v = V::load_aligned(buf);
  }
}

// ---- arithmetic -------------------------------------------------------------------------
// xsimd's generic fma/fnma for batch<float, avx2 / avx512f> are a*b+c, fused only where the
// compiler contracts (GCC does, Clang 14 does not across inlined calls), so 16 and 8 lanes use the
// intrinsics. Inside this namespace calls are qualified (simd::fma): unqualified, ADL picks xsimd's.
template <class V>
inline V fma(const V& a, const V& b, const V& c) {
  if constexpr (is_scalar<V>) {
    return std::fma(a, b, c);
  } else {
#if defined(__AVX512F__)
    if constexpr (width<V> == 16) return V(_mm512_fmadd_ps(a, b, c));
#endif
#if defined(__FMA__)
    if constexpr (width<V> == 8) return V(_mm256_fmadd_ps(a, b, c));
#endif
    return xsimd::fma(a, b, c);
  }
}
/// c - a*b
template <class V>
inline V fnma(const V& a, const V& b, const V& c) {
  if constexpr (is_scalar<V>) {
    return std::fma(-a, b, c);
  } else {
#if defined(__AVX512F__)
    if constexpr (width<V> == 16) return V(_mm512_fnmadd_ps(a, b, c));
#endif
#if defined(__FMA__)
    if constexpr (width<V> == 8) return V(_mm256_fnmadd_ps(a, b, c));
#endif
    return xsimd::fnma(a, b, c);
  }
}
// 16 lanes: the maskz forms with a full mask (GCC 12 emits the same vsqrtps / vminps / vmaxps, and no
// maybe-uninitialized false positive on the unmasked forms' undefined source).
template <class V>
inline V sqrt(const V& a) {
  if constexpr (is_scalar<V>) {
    return std::sqrt(a);
  } else {
#if defined(__AVX512F__)
    if constexpr (width<V> == 16) return V(_mm512_maskz_sqrt_ps(0xffff, a));
#endif
    return xsimd::sqrt(a);
  }
}
template <class V>
inline V abs(const V& a) {
  if constexpr (is_scalar<V>)
    return std::abs(a);
  else
    return xsimd::abs(a);
}
template <class V>
inline V min(const V& a, const V& b) {
  if constexpr (is_scalar<V>) {
    return a < b ? a : b;
  } else {
#if defined(__AVX512F__)
    if constexpr (width<V> == 16) return V(_mm512_maskz_min_ps(0xffff, a, b));
#endif
    return xsimd::min(a, b);
  }
}
template <class V>
inline V max(const V& a, const V& b) {
  if constexpr (is_scalar<V>) {
    return a > b ? a : b;
  } else {
#if defined(__AVX512F__)
    if constexpr (width<V> == 16) return V(_mm512_maskz_max_ps(0xffff, a, b));
#endif
    return xsimd::max(a, b);
  }
}
template <class V>
inline V clamp(const V& a, const V& lo, const V& hi) {
  return simd::min(simd::max(a, lo), hi);
}
namespace detail {
/// sin and cos of (k pi/2 + r) from sr = sin r and cr = cos r, for integral k: a swap where k is
/// odd and sign flips by k mod 4 (blends and bit operations, which leave the FMA units free).
template <class V>
inline std::pair<V, V> quadrant(const V& k, const V& sr, const V& cr) {
  if constexpr (is_scalar<V>) {  // table look-up (branches would mispredict on random angles)
    static constexpr float table[5] = {0, 1, 0, -1, 0};
    const int i = static_cast<int>(k) & 3;
    const V sk = table[i], ck = table[i + 1];
    return {std::fma(sk, cr, ck * sr), std::fma(-sk, sr, ck * cr)};
  } else if constexpr (width<V> == 16) {
#if defined(__AVX512F__)
    const __m512i i = _mm512_maskz_cvttps_epi32(0xffff, k);  // maskz (here and below): GCC 12 warns on the unmasked forms' undefined source
    const __mmask16 odd = _mm512_test_epi32_mask(i, _mm512_set1_epi32(1));
    const __m512i sign = _mm512_set1_epi32(static_cast<int>(0x80000000u));
    const __m512i sin_sign = _mm512_and_si512(_mm512_maskz_slli_epi32(0xffff, i, 30), sign);
    const __m512i cos_sign = _mm512_and_si512(_mm512_maskz_slli_epi32(0xffff, _mm512_add_epi32(i, _mm512_set1_epi32(1)), 30), sign);
    const __m512 s = _mm512_mask_blend_ps(odd, sr, cr), c = _mm512_mask_blend_ps(odd, cr, sr);
    return {V(_mm512_castsi512_ps(_mm512_xor_si512(_mm512_castps_si512(s), sin_sign))),
            V(_mm512_castsi512_ps(_mm512_xor_si512(_mm512_castps_si512(c), cos_sign)))};
#endif
  } else {
#if defined(__AVX2__)
    const __m256i i = _mm256_cvttps_epi32(k);
    const __m256 odd = _mm256_castsi256_ps(_mm256_slli_epi32(i, 31));  // blendv reads the sign bit
    const __m256i sign = _mm256_set1_epi32(static_cast<int>(0x80000000u));
    const __m256i sin_sign = _mm256_and_si256(_mm256_slli_epi32(i, 30), sign);
    const __m256i cos_sign = _mm256_and_si256(_mm256_slli_epi32(_mm256_add_epi32(i, _mm256_set1_epi32(1)), 30), sign);
    const __m256 s = _mm256_blendv_ps(sr, cr, odd), c = _mm256_blendv_ps(cr, sr, odd);
    return {V(_mm256_xor_ps(s, _mm256_castsi256_ps(sin_sign))), V(_mm256_xor_ps(c, _mm256_castsi256_ps(cos_sign)))};
#endif
  }
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push  // GCC 12 false positives on the undefined sources of AVX-512 intrinsics
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#endif
template <class V>
[[gnu::noinline]] std::pair<V, V> sincos_general(const V& a) {
  if constexpr (is_scalar<V>)
    return {std::sin(a), std::cos(a)};
  else
    return xsimd::sincos(a);
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
}  // namespace detail

/// Largest |angle| (radians) for which float sincos takes the short path.
inline constexpr float sincos_short_range = 8192;

/// sin and cos. Float lanes: for |a| <= sincos_short_range, a = k pi/2 + r with |r| <= pi/4 and
/// minimax polynomials in r (about 1e-7 absolute error); otherwise (or NaN) xsimd's general
/// version. double (the reference) uses std::sin / std::cos.
template <class V>
inline std::pair<V, V> sincos(const V& a) {
  if constexpr (std::is_same_v<V, double>) {
    return {std::sin(a), std::cos(a)};
  } else {
    if constexpr (is_scalar<V>) {
      if (!(std::abs(a) <= sincos_short_range)) return detail::sincos_general(a);
    } else {
      if (!xsimd::all((a <= V(sincos_short_range)) && (a >= V(-sincos_short_range)))) return detail::sincos_general(a);
    }
    V k = a * V(0.636619747f);  // 2 / pi
    if constexpr (is_scalar<V>) {
      k = std::nearbyint(k);
    } else {
#if defined(__AVX512F__)
      if constexpr (width<V> == 16)
        k = V(_mm512_maskz_roundscale_ps(0xffff, k, _MM_FROUND_TO_NEAREST_INT));
      else
#endif
        k = xsimd::nearbyint(k);
    }
    V r = simd::fnma(k, V(1.57079637f), a);  // pi/2 in two parts (Cody-Waite)
    r = simd::fnma(k, V(-4.37113883e-8f), r);
    const V u = r * r;
    const V sr = simd::fma(r * u, simd::fma(simd::fma(V(-1.95828557e-4f), u, V(8.33272468e-3f)), u, V(-0.166666642f)), r);
    const V cr =
        simd::fma(u * u, simd::fma(simd::fma(V(2.45428964e-5f), u, V(-1.38882792e-3f)), u, V(0.0416666642f)), simd::fnma(V(0.5f), u, V(1)));
    return detail::quadrant(k, sr, cr);
  }
}
template <class V>
inline V atan2(const V& y, const V& x) {
  if constexpr (is_scalar<V>)
    return std::atan2(y, x);
  else
    return xsimd::atan2(y, x);
}
template <class V>
inline V acos(const V& a) {
  if constexpr (is_scalar<V>)
    return std::acos(a);
  else
    return xsimd::acos(a);
}
template <class V>
inline Scalar<V> reduce_add(const V& a) {
  if constexpr (is_scalar<V>)
    return a;
  else
    return xsimd::hadd(a);
}
namespace detail {
#if defined(__AVX2__)
template <bool Max>
inline __m128 extreme4(__m128 x, __m128 y) {
  return Max ? _mm_max_ps(x, y) : _mm_min_ps(x, y);
}
template <bool Max>
inline float extreme_of4(__m128 m) {
  m = extreme4<Max>(m, _mm_movehl_ps(m, m));
  return _mm_cvtss_f32(extreme4<Max>(m, _mm_shuffle_ps(m, m, 1)));
}
#endif
// The largest (Max) or smallest lane. The AVX-512 form uses the zero-masked intrinsics with a full
// mask (GCC 12 warns on the unmasked ones: its _mm512_undefined_ps).
template <bool Max, class V>
inline Scalar<V> reduce_extreme(const V& a) {
  if constexpr (is_scalar<V>) {
    return a;
#if defined(__AVX512F__)
  } else if constexpr (std::is_same_v<V, Lanes<16>>) {
    auto op = [](__m512 u, __m512 v) { return Max ? _mm512_maskz_max_ps(0xFFFF, u, v) : _mm512_maskz_min_ps(0xFFFF, u, v); };
    const __m512 x = static_cast<__m512>(a);
    const __m512 h = op(x, _mm512_maskz_shuffle_f32x4(0xFFFF, x, x, 0x4E));  // 256-bit halves swapped
    const __m512 q = op(h, _mm512_maskz_shuffle_f32x4(0xFFFF, h, h, 0xB1));  // 128-bit quarters
    return extreme_of4<Max>(_mm512_maskz_extractf32x4_ps(0xF, q, 0));
#endif
#if defined(__AVX2__)
  } else if constexpr (std::is_same_v<V, Lanes<8>>) {
    const __m256 x = static_cast<__m256>(a);
    return extreme_of4<Max>(extreme4<Max>(_mm256_castps256_ps128(x), _mm256_extractf128_ps(x, 1)));
#endif
  } else {
    Scalar<V> r = lane(a, 0);
    for (int i = 1; i < width<V>; ++i) r = Max ? std::max(r, lane(a, i)) : std::min(r, lane(a, i));
    return r;
  }
}
}  // namespace detail
/// Smallest / largest lane.
template <class V>
inline Scalar<V> reduce_min(const V& a) {
  return detail::reduce_extreme<false>(a);
}
template <class V>
inline Scalar<V> reduce_max(const V& a) {
  return detail::reduce_extreme<true>(a);
}

// ---- masks ------------------------------------------------------------------------------
template <class V>
inline V select(const Mask<V>& m, const V& a, const V& b) {
  if constexpr (is_scalar<V>)
    return m ? a : b;
  else
    return xsimd::select(m, a, b);
}
template <class M>
inline bool any(const M& m) {
  if constexpr (std::is_same_v<M, bool>)
    return m;
  else
    return xsimd::any(m);
}
template <class M>
inline bool all(const M& m) {
  if constexpr (std::is_same_v<M, bool>)
    return m;
  else
    return xsimd::all(m);
}
template <class V>
inline Mask<V> mask_true() {
  if constexpr (is_scalar<V>)
    return true;
  else
    return Mask<V>(true);
}
template <class V>
inline Mask<V> mask_false() {
  if constexpr (is_scalar<V>)
    return false;
  else
    return Mask<V>(false);
}
/// Bit i set where lane i of the mask is true.
template <class V>
inline std::uint32_t bits(const Mask<V>& m) {
  if constexpr (is_scalar<V>) {
    return m ? 1u : 0u;
#if defined(__AVX512F__)
  } else if constexpr (std::is_same_v<V, Lanes<16>>) {
    return static_cast<std::uint32_t>(static_cast<__mmask16>(m));
#endif
#if defined(__AVX2__)
  } else if constexpr (std::is_same_v<V, Lanes<8>>) {
    return static_cast<std::uint32_t>(_mm256_movemask_ps(static_cast<__m256>(m)));
#endif
  } else {
    constexpr int n = width<V>;
    alignas(64) bool buf[n];
    m.store_aligned(buf);
    std::uint32_t out = 0;
    for (int i = 0; i < n; ++i) out |= static_cast<std::uint32_t>(buf[i]) << i;
    return out;
  }
}
template <class V>
inline bool mask_lane(const Mask<V>& m, int i) {
  return (bits<V>(m) >> i) & 1u;
}
/// Lane i true where bit i of b is set.
template <class V>
inline Mask<V> from_bits(std::uint32_t b) {
  if constexpr (is_scalar<V>) {
    return (b & 1u) != 0;
  } else {
    constexpr int n = width<V>;
    alignas(64) bool buf[n];
    for (int i = 0; i < n; ++i) buf[i] = (b >> i) & 1u;
    return Mask<V>::load_aligned(buf);
  }
}
/// Lane i holds i.
template <class V>
inline V iota() {
  alignas(64) Scalar<V> buf[width<V>];
  for (int i = 0; i < width<V>; ++i) buf[i] = static_cast<Scalar<V>>(i);
  return load<V>(buf);
}

}  // namespace vcmp::simd

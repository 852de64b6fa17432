// Branch-free Cholesky solve of a symmetric positive-definite system, all lanes at once.
// N > 0 fixes the size at compile time (fully unrollable); N = 0 takes the size at run time.
#pragma once

#include "vcmp/simd.hpp"

namespace vcmp {

/// Factors A = L L^T in place (A row-major n x n, lower triangle read and overwritten; the diagonal
/// holds 1 / L_jj). Pivots are floored at `tiny` so a singular lane gives a finite (meaningless)
/// answer, never a NaN.
template <int N, class V>
void cholesky_factor(V* A, int n_runtime = N) {
  using S = simd::Scalar<V>;
  const int n = N > 0 ? N : n_runtime;
  const V tiny = V(S(1e-20));
  for (int j = 0; j < n; ++j) {
    V d = A[j * n + j];
    for (int k = 0; k < j; ++k) d = simd::fnma(A[j * n + k], A[j * n + k], d);
    const V inv = V(S(1)) / simd::sqrt(simd::max(d, tiny));
    A[j * n + j] = inv;  // stores 1 / L_jj
    for (int i = j + 1; i < n; ++i) {
      V s = A[i * n + j];
      for (int k = 0; k < j; ++k) s = simd::fnma(A[i * n + k], A[j * n + k], s);
      A[i * n + j] = s * inv;
    }
  }
}

/// Solves L L^T x = b in place (b becomes x) with the factor cholesky_factor left in A (unchanged).
template <int N, class V>
void cholesky_substitute(const V* A, V* b, int n_runtime = N) {
  const int n = N > 0 ? N : n_runtime;
  for (int i = 0; i < n; ++i) {  // L y = b
    V s = b[i];
    for (int k = 0; k < i; ++k) s = simd::fnma(A[i * n + k], b[k], s);
    b[i] = s * A[i * n + i];
  }
  for (int i = n - 1; i >= 0; --i) {  // L^T x = y
    V s = b[i];
    for (int k = i + 1; k < n; ++k) s = simd::fnma(A[k * n + i], b[k], s);
    b[i] = s * A[i * n + i];
  }
}

/// Solves A x = b in place (b becomes x). A is row-major n x n (lower triangle read and overwritten
/// with the factor).
template <int N, class V>
void cholesky_solve(V* A, V* b, int n_runtime = N) {
  cholesky_factor<N>(A, n_runtime);
  cholesky_substitute<N>(A, b, n_runtime);
}

/// Dispatches common sizes to fixed-size solves, others to the run-time size.
template <class V>
void solve_spd(V* A, V* b, int n) {
  switch (n) {
#define VCMP_CHOL_CASE(k) \
  case k:                 \
    return cholesky_solve<k>(A, b);
    VCMP_CHOL_CASE(1)
    VCMP_CHOL_CASE(2)
    VCMP_CHOL_CASE(3)
    VCMP_CHOL_CASE(4)
    VCMP_CHOL_CASE(5)
    VCMP_CHOL_CASE(6)
    VCMP_CHOL_CASE(7)
    VCMP_CHOL_CASE(8)
    VCMP_CHOL_CASE(9)
    VCMP_CHOL_CASE(10)
    VCMP_CHOL_CASE(12)
    VCMP_CHOL_CASE(14)
    VCMP_CHOL_CASE(16)
    VCMP_CHOL_CASE(22)  // Digit: feet, CoM, rods, hands
#undef VCMP_CHOL_CASE
    default:
      return cholesky_solve<0>(A, b, n);
  }
}

}  // namespace vcmp

// Implementation of project() (templates); explicit instantiations live in src/projection/.
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <iterator>
#include <limits>
#include <set>
#include <utility>

namespace vcmp {

namespace detail {
/// A limit in the lane scalar, rounded toward the inside of the range (a float clamped to the limit
/// must not lie outside it in double precision).
template <class S>
S inward(double limit, bool upper) {
  S v = static_cast<S>(limit);
  if (!upper && static_cast<double>(v) < limit) v = std::nextafter(v, std::numeric_limits<S>::infinity());
  if (upper && static_cast<double>(v) > limit) v = std::nextafter(v, -std::numeric_limits<S>::infinity());
  return v;
}

/// Appends the sorted indices `idx` as a count of runs, then begin, end of each run of consecutive indices.
inline void append_runs(std::vector<int>& out, const std::vector<int>& idx) {
  const std::size_t at = out.size();
  out.push_back(0);
  for (std::size_t t = 0; t < idx.size(); ++t) {
    if (t == 0 || idx[t] != idx[t - 1] + 1) {
      ++out[at];
      out.push_back(idx[t]);
      out.push_back(idx[t] + 1);
    } else {
      out.back() = idx[t] + 1;
    }
  }
}

/// The row order and the symbolic Cholesky factor of the stacked J J^T (ProjectionScratch::chol).
template <class V>
void sparse_cholesky_program(const ConstraintSet& set, ProjectionScratch<V>& s) {
  const std::size_t m = set.size();
  s.order.resize(m);
  for (std::size_t a = 0; a < m; ++a) s.order[a] = static_cast<int>(a);
  std::vector<int> first_row(m, 0);
  for (std::size_t a = 1; a < m; ++a) first_row[a] = first_row[a - 1] + set[a - 1].rows;
  std::vector<int> owner;  // position -> constraint
  s.order_start.clear();
  s.order_row.clear();
  for (int a : s.order) {
    s.order_start.push_back(static_cast<int>(s.order_row.size()));
    for (int i = 0; i < set[a].rows; ++i) {
      s.order_row.push_back(first_row[a] + i);
      owner.push_back(a);
    }
  }
  const int k = static_cast<int>(s.order_row.size());
  // Structure of A (blocks of constraint pairs sharing a column), then the fill of L.
  std::vector<char> nz(static_cast<std::size_t>(k) * k, 0);
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < i; ++j) nz[i * k + j] = !s.pair_cols[owner[i] * m + owner[j]].empty();
  for (int j = 0; j < k; ++j)
    for (int i = j + 1; i < k; ++i)
      if (!nz[i * k + j])
        for (int c = 0; c < j; ++c)
          if (nz[i * k + c] && nz[j * k + c]) {
            nz[i * k + j] = 1;
            break;
          }
  s.chol.clear();
  s.fwd.clear();
  s.back.clear();
  for (int j = 0; j < k; ++j) {
    std::vector<int> diag;
    for (int c = 0; c < j; ++c)
      if (nz[j * k + c]) diag.push_back(c);
    append_runs(s.chol, diag);
    std::vector<int> rows;
    for (int i = j + 1; i < k; ++i)
      if (nz[i * k + j]) rows.push_back(i);
    // Rows whose k < j non-zeros shared with row j are the same form a group (one index list).
    std::vector<std::pair<std::vector<int>, std::vector<int>>> groups;  // rows, the columns both use
    for (int i : rows) {
      std::vector<int> both;
      for (int c : diag)
        if (nz[i * k + c]) both.push_back(c);
      if (groups.empty() || groups.back().second != both) groups.push_back({{}, both});
      groups.back().first.push_back(i);
    }
    s.chol.push_back(static_cast<int>(groups.size()));
    for (const auto& [members, both] : groups) {
      s.chol.push_back(static_cast<int>(members.size()));
      s.chol.insert(s.chol.end(), members.begin(), members.end());
      append_runs(s.chol, both);
    }
  }
  for (int i = 0; i < k; ++i) {  // L y = b: row i's non-zeros
    std::vector<int> f;
    for (int c = 0; c < i; ++c)
      if (nz[i * k + c]) f.push_back(c);
    append_runs(s.fwd, f);
  }
  for (int i = k - 1; i >= 0; --i) {  // L^T x = y: column i's non-zeros, last row first
    std::vector<int> b;
    for (int r = i + 1; r < k; ++r)
      if (nz[r * k + i]) b.push_back(r);
    append_runs(s.back, b);
  }
}

/// Solves A x = b (A row-major k x k, lower triangle, structure of `s.chol`) in place.
template <class V>
void sparse_cholesky_solve(V* A, V* b, int k, const ProjectionScratch<V>& s) {
  using S = simd::Scalar<V>;
  const V tiny = V(S(1e-20));
  const int* p = s.chol.data();
  for (int j = 0; j < k; ++j) {
    V* Aj = A + j * k;
    V d = Aj[j];
    for (int nd = *p++; nd > 0; --nd, p += 2)
      for (int t = p[0]; t < p[1]; ++t) d = simd::fnma(Aj[t], Aj[t], d);
    const V inv = V(S(1)) / simd::sqrt(simd::max(d, tiny));
    Aj[j] = inv;  // 1 / L_jj
    for (int ng = *p++; ng > 0; --ng) {
      const int g = *p++;
      const int* rows = p;
      p += g;
      const int* runs = p;
      const int nb = *runs;
      p += 1 + 2 * nb;
      // Four rows at a time: independent sums in flight, each in the order of the one-row loop.
      int r = 0;
      for (; r + 4 <= g; r += 4) {
        V *A0 = A + rows[r] * k, *A1 = A + rows[r + 1] * k, *A2 = A + rows[r + 2] * k, *A3 = A + rows[r + 3] * k;
        V a0 = A0[j], a1 = A1[j], a2 = A2[j], a3 = A3[j];
        for (const int* q = runs + 1; q != p; q += 2)
          for (int t = q[0]; t < q[1]; ++t) {
            const V x = Aj[t];
            a0 = simd::fnma(A0[t], x, a0);
            a1 = simd::fnma(A1[t], x, a1);
            a2 = simd::fnma(A2[t], x, a2);
            a3 = simd::fnma(A3[t], x, a3);
          }
        A0[j] = a0 * inv;
        A1[j] = a1 * inv;
        A2[j] = a2 * inv;
        A3[j] = a3 * inv;
      }
      for (; r < g; ++r) {
        V* Ai = A + rows[r] * k;
        V acc = Ai[j];
        for (const int* q = runs + 1; q != p; q += 2)
          for (int t = q[0]; t < q[1]; ++t) acc = simd::fnma(Ai[t], Aj[t], acc);
        Ai[j] = acc * inv;
      }
    }
  }
  const int* f = s.fwd.data();
  for (int i = 0; i < k; ++i) {
    V acc = b[i];
    for (int n = *f++; n > 0; --n, f += 2)
      for (int t = f[0]; t < f[1]; ++t) acc = simd::fnma(A[i * k + t], b[t], acc);
    b[i] = acc * A[i * k + i];
  }
  const int* l = s.back.data();  // rows from the last one
  for (int i = k - 1; i >= 0; --i) {
    V acc = b[i];
    for (int n = *l++; n > 0; --n, l += 2)
      for (int t = l[0]; t < l[1]; ++t) acc = simd::fnma(A[t * k + i], b[t], acc);
    b[i] = acc * A[i * k + i];
  }
}

}  // namespace detail

template <class V>
ProjectionScratch<V>::ProjectionScratch(const ConstraintSet& set) : eval(set) {
  const int nd = set.dof();
  const int k = std::max(set.rows(), 1);
  const int big = std::max(k, nd);
  e.assign(k, V(0));
  J.assign(static_cast<std::size_t>(k) * nd, V(0));
  A.assign(static_cast<std::size_t>(big) * big, V(0));
  b.assign(big, V(0));
  dq.assign(nd, V(0));
  seed.assign(nd, V(0));
  std::set<int> u;
  for (const auto& c : set.constraints()) u.insert(c.bodies.begin(), c.bodies.end());
  union_bodies.assign(u.begin(), u.end());
  auto covers = [&](const std::vector<int>& bodies) {
    if (!eval.kin) return false;
    const std::set<int> have(bodies.begin(), bodies.end());
    for (int b : eval.kin->moving)
      if (!have.count(b)) return false;
    return true;
  };
  for (const auto& c : set.constraints()) all_bodies.push_back(covers(c.bodies));
  union_all_bodies = covers(union_bodies);
  const std::size_t m = set.size();
  pair_cols.resize(m * m);
  for (std::size_t a = 0; a < m; ++a)
    for (std::size_t b = 0; b < m; ++b) {
      const std::vector<int>&ca = set[a].cols, &cb = set[b].cols;
      std::set_intersection(ca.begin(), ca.end(), cb.begin(), cb.end(), std::back_inserter(pair_cols[a * m + b]));
    }
  pair_runs.resize(m * m);
  for (std::size_t i = 0; i < m * m; ++i)
    for (std::size_t t = 0; t < pair_cols[i].size(); ++t) {
      if (t == 0 || pair_cols[i][t] != pair_cols[i][t - 1] + 1) {
        pair_runs[i].push_back(pair_cols[i][t]);
        pair_runs[i].push_back(pair_cols[i][t] + 1);
      } else {
        pair_runs[i].back() = pair_cols[i][t] + 1;
      }
    }
  if (m > 1) detail::sparse_cholesky_program(set, *this);
  for (int c = 0; c < nd; ++c) {
    lower.push_back(detail::inward<simd::Scalar<V>>(set.lower_limits()[c], false));
    upper.push_back(detail::inward<simd::Scalar<V>>(set.upper_limits()[c], true));
    finite_limits = finite_limits && std::isfinite(set.lower_limits()[c]) && std::isfinite(set.upper_limits()[c]);
  }
  for (std::size_t ci = 0; ci < m; ++ci) {
    const Constraint& c = set[ci];
    unsigned eq = 0;
    for (int r = 0; r < c.rows && r < 32; ++r)
      if (!(c.lower[r] < c.upper[r])) eq |= 1u << r;
    equality_rows.push_back(eq);
    reducible.push_back(c.rows <= 6 && jacobian_rows_supported(set, ci));
  }
}

namespace detail {

/// Sum of a[col] * b[col] over the columns of `runs` (ProjectionScratch::pair_runs), in
/// increasing column order.
template <class V>
V dot_over_columns(const V* a, const V* b, const std::vector<int>& runs) {
  V acc = V(0);
  const int* r = runs.data();
  const int* end = r + runs.size();
  for (; r != end; r += 2)
    for (int col = r[0]; col < r[1]; ++col) acc = simd::fma(a[col], b[col], acc);
  return acc;
}

/// out[j] = dot_over_columns(Ji, Jc + j * n, runs) for j in [0, jn): the rows of Jc (stride n) four,
/// then two, then one at a time, so up to four independent sums are in flight (one sum alone waits
/// for each fma's latency); each sum still runs over the columns in increasing order from zero, so
/// every value is dot_over_columns' own.
template <class V>
VCMP_INLINE void row_dots(const V* Ji, const V* Jc, int n, int jn, const std::vector<int>& runs, V* out) {
  const int* r0 = runs.data();
  const int* r1 = r0 + runs.size();
  int j = 0;
  for (; j + 4 <= jn; j += 4) {
    const V *J0 = Jc + j * n, *J1 = J0 + n, *J2 = J1 + n, *J3 = J2 + n;
    V a0 = V(0), a1 = V(0), a2 = V(0), a3 = V(0);
    for (const int* r = r0; r != r1; r += 2)
      for (int col = r[0]; col < r[1]; ++col) {
        const V x = Ji[col];
        a0 = simd::fma(x, J0[col], a0);
        a1 = simd::fma(x, J1[col], a1);
        a2 = simd::fma(x, J2[col], a2);
        a3 = simd::fma(x, J3[col], a3);
      }
    out[j] = a0;
    out[j + 1] = a1;
    out[j + 2] = a2;
    out[j + 3] = a3;
  }
  if (j + 2 <= jn) {
    const V *J0 = Jc + j * n, *J1 = J0 + n;
    V a0 = V(0), a1 = V(0);
    for (const int* r = r0; r != r1; r += 2)
      for (int col = r[0]; col < r[1]; ++col) {
        const V x = Ji[col];
        a0 = simd::fma(x, J0[col], a0);
        a1 = simd::fma(x, J1[col], a1);
      }
    out[j] = a0;
    out[j + 1] = a1;
    j += 2;
  }
  if (j < jn) out[j] = dot_over_columns(Ji, Jc + j * n, runs);
}

/// dq[col] += sum over i of Ja[i * n + col] * x[i] (i in increasing order) for the columns `cols`,
/// four columns at a time (independent sums in flight; each column's sum in the same order).
/// `from_zero`: dq's values on `cols` are taken as zero (not read).
template <class V>
VCMP_INLINE void add_transposed(const V* Ja, int rows, int n, const V* x, const std::vector<int>& cols, V* dq, bool from_zero = false) {
  const int nc = static_cast<int>(cols.size());
  const int* cl = cols.data();
  int t = 0;
  for (; t + 4 <= nc; t += 4) {
    const int c0 = cl[t], c1 = cl[t + 1], c2 = cl[t + 2], c3 = cl[t + 3];
    V a0 = V(0), a1 = V(0), a2 = V(0), a3 = V(0);
    if (!from_zero) a0 = dq[c0], a1 = dq[c1], a2 = dq[c2], a3 = dq[c3];
    for (int i = 0; i < rows; ++i) {
      const V* Ji = Ja + i * n;
      const V xi = x[i];
      a0 = simd::fma(Ji[c0], xi, a0);
      a1 = simd::fma(Ji[c1], xi, a1);
      a2 = simd::fma(Ji[c2], xi, a2);
      a3 = simd::fma(Ji[c3], xi, a3);
    }
    dq[c0] = a0;
    dq[c1] = a1;
    dq[c2] = a2;
    dq[c3] = a3;
  }
  for (; t < nc; ++t) {
    const int col = cl[t];
    V acc = from_zero ? V(0) : dq[col];
    for (int i = 0; i < rows; ++i) acc = simd::fma(Ja[i * n + col], x[i], acc);
    dq[col] = acc;
  }
}

/// dq = step for the residual e and Jacobian J (row-major, n columns) of constraints [first, last)
/// of the set, their rows stacked in order.
template <class V>
void projection_step(const ConstraintSet& set, const ProjectionSettings& st, std::size_t first, std::size_t last, int n, const V* e,
                     const V* J, ProjectionScratch<V>& s) {
  using S = simd::Scalar<V>;
  const V lambda = lift<V>(st.damping);
  V* A = s.A.data();
  V* b = s.b.data();
  V* dq = s.dq.data();
  int k = 0;
  for (std::size_t a = first; a < last; ++a) k += set[a].rows;
  switch (st.method) {
    case ProjectionMethod::InnerLM: {
      const std::size_t m = set.size();
      if (first == 0 && last == m && m > 1 && !s.order.empty()) {
        // Stacked: J J^T (lower triangle, blocks without common columns written as zeros), the
        // Cholesky factor on its structural non-zeros only, J^T x.
        const int* row = s.order_row.data();
        for (std::size_t pa = 0; pa < m; ++pa) {
          const int a = s.order[pa], ra = s.order_start[pa];
          for (std::size_t pc = 0; pc <= pa; ++pc) {
            const int c = s.order[pc], rc = s.order_start[pc];
            const std::vector<int>& runs = s.pair_runs[a * m + c];
            // The rows of one constraint are consecutive rows of J.
            for (int i = 0; i < set[a].rows; ++i)
              row_dots(J + row[ra + i] * n, J + row[rc] * n, n, c == a ? i + 1 : set[c].rows, runs, A + (ra + i) * k + rc);
          }
        }
        for (int i = 0; i < k; ++i) {
          A[i * k + i] = A[i * k + i] + lambda;
          b[i] = e[row[i]];
        }
        sparse_cholesky_solve(A, b, k, s);
        for (int c = 0; c < n; ++c) dq[c] = V(0);
        for (std::size_t pa = 0; pa < m; ++pa) {
          const int a = s.order[pa], ra = s.order_start[pa];
          add_transposed(J + row[ra] * n, set[a].rows, n, b + ra, set[a].cols, dq);
        }
        break;
      }
      // J J^T block by block, each over the columns both constraints use.
      int ra = 0;
      for (std::size_t a = first; a < last; ra += set[a].rows, ++a) {
        int rc = 0;
        for (std::size_t c = first; c <= a; rc += set[c].rows, ++c) {
          const std::vector<int>& runs = s.pair_runs[a * m + c];
          for (int i = 0; i < set[a].rows; ++i)
            row_dots(J + (ra + i) * n, J + rc * n, n, c == a ? i + 1 : set[c].rows, runs, A + (ra + i) * k + rc);
        }
      }
      for (int i = 0; i < k; ++i) {
        A[i * k + i] = A[i * k + i] + lambda;
        b[i] = e[i];
      }
      solve_spd(A, b, k);
      for (int c = 0; c < n; ++c) dq[c] = V(0);
      ra = 0;
      for (std::size_t a = first; a < last; ra += set[a].rows, ++a) add_transposed(J + ra * n, set[a].rows, n, b + ra, set[a].cols, dq);
      break;
    }
    case ProjectionMethod::OuterLM: {
      for (int i = 0; i < n; ++i)
        for (int j = 0; j <= i; ++j) {
          V acc = V(0);
          for (int r = 0; r < k; ++r) acc = simd::fma(J[r * n + i], J[r * n + j], acc);
          A[i * n + j] = acc;
        }
      for (int i = 0; i < n; ++i) {
        A[i * n + i] = A[i * n + i] + lambda;
        V acc = V(0);
        for (int r = 0; r < k; ++r) acc = simd::fma(J[r * n + i], e[r], acc);
        b[i] = acc;
      }
      solve_spd(A, b, n);
      for (int c = 0; c < n; ++c) dq[c] = b[c];
      break;
    }
    case ProjectionMethod::GradientDescent: {
      for (int c = 0; c < n; ++c) {
        V acc = V(0);
        for (int i = 0; i < k; ++i) acc = simd::fma(J[i * n + c], e[i], acc);
        dq[c] = acc;
      }
      break;
    }
  }
  (void)S(0);
}

/// Row i and column j of the t-th entry (i, j), j <= i, of a lower triangle from row R0 on.
constexpr int triangle_row(int R0, int t) {
  int i = R0;
  while (t >= i + 1) t -= i++ + 1;
  return i;
}
constexpr int triangle_col(int R0, int t) {
  int i = R0;
  while (t >= i + 1) t -= i++ + 1;
  return t;
}

/// Entries (i, j), j <= i, of J J^T for the rows i in [R0, R1) of J (stride n, n >= 1 columns):
/// each the sum over the columns 0..n-1 in increasing order from zero (row_dots' values), all of
/// them in flight. Written without loops over the sums (a pack expansion), so GCC keeps them in
/// registers: with loops over an array of sums it kept them in memory (a memset per call, loads
/// and stores per column). The first column's fma with zero starts the sums.
template <int R0, int R1, class V>
VCMP_INLINE void gram_rows(int n, const V* J, V* A, int stride) {
  constexpr int count = (R1 * (R1 + 1) - R0 * (R0 + 1)) / 2;
  const V zero = V(0);
  [&]<int... T>(std::integer_sequence<int, T...>) {
    V acc[count] = {simd::fma(J[triangle_row(R0, T) * n], J[triangle_col(R0, T) * n], zero)...};
    for (int col = 1; col < n; ++col)
      ((acc[T] = simd::fma(J[triangle_row(R0, T) * n + col], J[triangle_col(R0, T) * n + col], acc[T])), ...);
    ((A[triangle_row(R0, T) * stride + triangle_col(R0, T)] = acc[T]), ...);
  }
  (std::make_integer_sequence<int, count>{});
}

/// The InnerLM step of constraint ci from nr of its rows: J (nr rows, stride n, columns
/// set[ci].cols) and their residuals e (nr values). The arithmetic of projection_step on the full
/// rows with the other rows left out: when those rows are zero in a lane (J and e), every sum there
/// gains only exact zeros, so the lane's step is the full one.
template <int NR, class V>
VCMP_INLINE void dense_reduced_step(int n, const V* e, const V* J, const V& lambda, V* dq) {
  // The lower triangle of J J^T (gram_rows). With 16 vector registers (8 float lanes) the rows
  // are taken in groups of at most ~9 sums, so the sums and the column's values stay in registers
  // (all 15 sums of 5 rows at once spilled); the sums are the same either way.
  V A[NR * NR], b[NR];
  constexpr bool few_registers = simd::width<V> == 8;
  if (n < 1) {
    for (int i = 0; i < NR; ++i)
      for (int j = 0; j <= i; ++j) A[i * NR + j] = V(0);
  } else if constexpr (few_registers && NR == 5) {
    gram_rows<0, 3>(n, J, A, NR);
    gram_rows<3, 5>(n, J, A, NR);
  } else if constexpr (few_registers && NR == 6) {
    gram_rows<0, 3>(n, J, A, NR);
    gram_rows<3, 5>(n, J, A, NR);
    gram_rows<5, 6>(n, J, A, NR);
  } else {
    gram_rows<0, NR>(n, J, A, NR);
  }
  for (int i = 0; i < NR; ++i) {
    A[i * NR + i] = A[i * NR + i] + lambda;
    b[i] = e[i];
  }
  cholesky_solve<NR>(A, b);            // solve_spd's solve of this size
  for (int col = 0; col < n; ++col) {  // add_transposed from zero: rows in increasing order
    V a = V(0);
    for (int i = 0; i < NR; ++i) a = simd::fma(J[i * n + col], b[i], a);
    dq[col] = a;
  }
}

template <class V>
void reduced_step(const ConstraintSet& set, const ProjectionSettings& st, std::size_t ci, int nr, int n, const V* e, const V* J,
                  ProjectionScratch<V>& s) {
  const V lambda = lift<V>(st.damping);
  V* A = s.A.data();
  V* b = s.b.data();
  V* dq = s.dq.data();
  if (static_cast<int>(set[ci].cols.size()) == n) {
    // Every column (0..n-1, one run): the sums below with fixed row counts, in registers.
    switch (nr) {
      case 1:
        return dense_reduced_step<1>(n, e, J, lambda, dq);
      case 2:
        return dense_reduced_step<2>(n, e, J, lambda, dq);
      case 3:
        return dense_reduced_step<3>(n, e, J, lambda, dq);
      case 4:
        return dense_reduced_step<4>(n, e, J, lambda, dq);
      case 5:
        return dense_reduced_step<5>(n, e, J, lambda, dq);
      case 6:
        return dense_reduced_step<6>(n, e, J, lambda, dq);
      default:
        break;
    }
  }
  const std::vector<int>& runs = s.pair_runs[ci * set.size() + ci];
  for (int i = 0; i < nr; ++i) row_dots(J + i * n, J, n, i + 1, runs, A + i * nr);
  for (int i = 0; i < nr; ++i) {
    A[i * nr + i] = A[i * nr + i] + lambda;
    b[i] = e[i];
  }
  solve_spd(A, b, nr);
  // The other columns are zero; when the constraint's columns are all of them, the sums start
  // from zero instead of from a zeroed dq (the same values).
  const bool all_cols = static_cast<int>(set[ci].cols.size()) == n;
  if (!all_cols)
    for (int c = 0; c < n; ++c) dq[c] = V(0);
  add_transposed(J, nr, n, b, set[ci].cols, dq, all_cols);
}

/// q -= rate * dq on lanes in `move` (norm capped, limits clamped).
template <class V>
void apply_step(const ConstraintSet& set, const ProjectionSettings& st, const simd::Mask<V>& move, V* q, ProjectionScratch<V>& s) {
  using S = simd::Scalar<V>;
  const int n = set.dof();
  const V* dq = s.dq.data();
  V norm2 = V(0);
  for (int c = 0; c < n; ++c) norm2 = simd::fma(dq[c], dq[c], norm2);
  const V rate = lift<V>(st.rate);
  V scale = rate;
  if (st.max_step > 0) {
    const V step = rate * simd::sqrt(norm2);
    const V cap = lift<V>(st.max_step);
    scale = simd::select(step > cap, rate * cap / simd::max(step, V(S(1e-30))), rate);
  }
  scale = simd::select(move, scale, V(0));
  if (s.finite_limits) {  // every coordinate bounded: the loop below without its tests
    for (int c = 0; c < n; ++c) {
      const V v = simd::min(simd::max(simd::fnma(scale, dq[c], q[c]), V(s.lower[c])), V(s.upper[c]));
      q[c] = simd::select(move, v, q[c]);
    }
    return;
  }
  const auto& lo = set.lower_limits();
  const auto& hi = set.upper_limits();
  for (int c = 0; c < n; ++c) {
    V v = simd::fnma(scale, dq[c], q[c]);
    if (std::isfinite(lo[c])) v = simd::max(v, V(s.lower[c]));
    if (std::isfinite(hi[c])) v = simd::min(v, V(s.upper[c]));
    q[c] = simd::select(move, v, q[c]);
  }
}

template <class V>
V squared_sum(const V* e, int k) {
  V s = V(0);
  for (int i = 0; i < k; ++i) s = simd::fma(e[i], e[i], s);
  return s;
}

}  // namespace detail

template <class V>
simd::Mask<V> project(const ConstraintSet& set, const ProjectionSettings& st, V* q, ProjectionScratch<V>& s, ProjectMode mode) {
  using S = simd::Scalar<V>;
  using M = simd::Mask<V>;
  const int n = set.dof();
  const Model* model = set.model();
  const V tol2 = lift<V>(st.tolerance * st.tolerance);
  const bool guard = st.max_distance > 0;
  const V dist2 = lift<V>(st.max_distance * st.max_distance);
  for (int c = 0; c < n; ++c) s.seed[c] = q[c];
  M converged = simd::mask_false<V>();
  M active = simd::mask_true<V>();
  std::uint32_t diverged = 0;
  V worst = V(0);
  s.iterations = 0;
  s.jacobians = 0;
  const bool centre = st.centre_width > 0 && st.method == ProjectionMethod::InnerLM;
  if (centre && s.centre_built_for != st.centre_width) {
    s.centre_built_for = st.centre_width;
    s.centre_rows.assign(set.size(), 0u);
    s.centre_mid.assign(set.size(), {});
    s.centred.assign(set.constraints().begin(), set.constraints().end());
    for (std::size_t ci = 0; ci < set.size(); ++ci) {
      Constraint& c = s.centred[ci];
      if (!s.reducible[ci]) continue;
      for (int r = 0; r < c.rows; ++r) {
        if ((c.free_rows >> r) & 1u) continue;
        if (!(c.lower[r] < c.upper[r]) || !(c.upper[r] - c.lower[r] <= st.centre_width)) continue;
        const double mid = 0.5 * (c.lower[r] + c.upper[r]);
        s.centre_rows[ci] |= 1u << r;
        s.centre_mid[ci][r] = static_cast<S>(mid);
        c.lower[r] = c.upper[r] = static_cast<double>(static_cast<S>(mid));
      }
      // One narrow row alone cannot be pushed out by the step on another: the hinge steps stay.
      if (std::popcount(s.centre_rows[ci]) < 2) s.centre_rows[ci] = 0u;
    }
    s.centre_bounds.clear();
    for (const Constraint& c : s.centred) s.centre_bounds.emplace_back(c);
  }
  for (int it = 0; it < st.max_iterations && simd::any(active); ++it) {
    s.iterations = it + 1;
    worst = V(0);
    if (st.combination == ProjectionCombination::Cyclic || set.size() == 1) {
      M stepped = simd::mask_false<V>();
      s.J_clean = false;  // constraints share the rows of s.J
      for (std::size_t ci = 0; ci < set.size(); ++ci) {
        const Constraint& c = set[ci];
        if (model && s.all_bodies[ci])
          forward_kinematics(*model, q, *s.eval.kin);
        else if (model)
          forward_kinematics_chain(*model, q, *s.eval.kin, c.bodies);
        evaluate_residual(set, ci, q, s.eval, s.e.data());  // the residual first: no Jacobian if it holds
        const V r2 = detail::squared_sum(s.e.data(), c.rows);
        worst = simd::max(worst, r2);
        const M need = so3::mask_and<V>(active, r2 > tol2);
        if (!simd::any(need)) continue;
        int rows[6], nr = 0;
        const bool reduce = st.reduce_rows && st.method == ProjectionMethod::InnerLM && s.reducible[ci];
        const unsigned cen = centre ? s.centre_rows[ci] : 0u;  // reducible constraints only
        if (cen) {                                             // narrow rows: toward the middle, in every lane
          const V* f = s.eval.value.data();
          for (int r = 0; r < c.rows; ++r)
            if ((cen >> r) & 1u) s.e[r] = f[r] - V(s.centre_mid[ci][r]);
        }
        const Constraint& cj = cen ? s.centred[ci] : c;  // its hinge leaves the narrow rows unzeroed
        if (reduce) {
          const unsigned eq = s.equality_rows[ci] | cen;
          for (int r = 0; r < c.rows; ++r) {
            if ((c.free_rows >> r) & 1u) continue;  // zero residual and Jacobian row in every lane
            if (((eq >> r) & 1u) || simd::any(so3::mask_and<V>(need, s.e[r] != V(0)))) rows[nr++] = r;
          }
        }
        ++s.jacobians;
        if (reduce && nr > 0) {
          V* e = s.e.data();
          for (int t = 0; t < nr; ++t) e[t] = e[rows[t]];  // rows[t] >= t: in place
          if (cen)
            detail::pose_jacobian_rows(*model, cj, s.centre_bounds[ci], s.eval, s.eval.cache[ci], rows, nr, s.J.data());
          else
            evaluate_jacobian_rows(set, ci, s.eval, rows, nr, s.J.data());
          detail::reduced_step(set, st, ci, nr, n, e, s.J.data(), s);
        } else {
          if (cen)
            detail::jacobian_rows(set, cj, s.eval, s.eval.cache[ci], s.J.data(), false);
          else
            evaluate_jacobian(set, ci, q, s.eval, s.J.data());  // from the residual's intermediate values
          detail::projection_step(set, st, ci, ci + 1, n, s.e.data(), s.J.data(), s);
        }
        detail::apply_step(set, st, need, q, s);
        stepped = so3::mask_or<V>(stepped, need);
      }
      converged = so3::mask_or<V>(converged, so3::mask_and<V>(active, so3::mask_not<V>(stepped)));
      active = so3::mask_and<V>(active, stepped);
    } else {
      if (model && s.union_all_bodies)
        forward_kinematics(*model, q, *s.eval.kin);
      else if (model)
        forward_kinematics_chain(*model, q, *s.eval.kin, s.union_bodies);
      // Residuals first; the Jacobians only if a lane still needs a step.
      int row = 0;
      M ok = simd::mask_true<V>();
      for (std::size_t ci = 0; ci < set.size(); ++ci) {
        const Constraint& c = set[ci];
        evaluate_residual(set, ci, q, s.eval, s.e.data() + row);
        const V r2 = detail::squared_sum(s.e.data() + row, c.rows);
        worst = simd::max(worst, r2);
        ok = so3::mask_and<V>(ok, r2 <= tol2);
        row += c.rows;
      }
      converged = so3::mask_or<V>(converged, so3::mask_and<V>(active, ok));
      active = so3::mask_and<V>(active, so3::mask_not<V>(ok));
      // As in the cyclic form, the lanes that do not hold yet take their step even once one holds
      // (FirstLane stops below), so a repeated FirstLane call on the batch checks them first.
      if (simd::any(active)) {
        row = 0;
        for (std::size_t ci = 0; ci < set.size(); ++ci) {
          evaluate_jacobian(set, ci, q, s.eval, s.J.data() + static_cast<std::size_t>(row) * n, s.J_clean);
          row += set[ci].rows;
        }
        s.J_clean = true;  // each constraint keeps its rows: the zero columns stay zero
        detail::projection_step(set, st, 0, set.size(), n, s.e.data(), s.J.data(), s);
        detail::apply_step(set, st, active, q, s);
      }
    }
    if (guard && simd::any(active)) {
      V d2 = V(0);
      for (int c = 0; c < n; ++c) {
        const V d = q[c] - s.seed[c];
        d2 = simd::fma(d, d, d2);
      }
      const M far = so3::mask_and<V>(active, d2 > dist2);
      diverged |= simd::bits<V>(far);
      active = so3::mask_and<V>(active, so3::mask_not<V>(far));
    }
    if (mode == ProjectMode::FirstLane && simd::any(converged)) break;
  }
  s.diverged = diverged;
  s.worst_squared = worst;
  (void)S(0);
  return converged;
}

#define VCMP_PROJECT_EXTERN(V)                \
  extern template class ProjectionScratch<V>; \
  extern template simd::Mask<V> project<V>(const ConstraintSet&, const ProjectionSettings&, V*, ProjectionScratch<V>&, ProjectMode);
VCMP_PROJECT_EXTERN(double)
VCMP_PROJECT_EXTERN(float)
#if defined(__AVX2__)
VCMP_PROJECT_EXTERN(simd::Lanes<8>)
#endif
#if defined(__AVX512F__)
VCMP_PROJECT_EXTERN(simd::Lanes<16>)
#endif
#undef VCMP_PROJECT_EXTERN

}  // namespace vcmp

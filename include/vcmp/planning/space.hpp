// The planner's view of a configuration space: bounds, batched validity and batched projection
// onto the constraint manifold, plus a double-precision reference check used to certify paths.
//
// A Space instance owns its scratch memory: give every planner (thread) its own instance
// (clone()); the immutable data behind it (robot model, environment, constraints) is shared.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "vcmp/planning/tangent.hpp"
#include "vcmp/simd.hpp"

namespace vcmp::planning {

/// Double-precision reference checks of single configurations (lane-type independent).
class PointChecker {
 public:
  virtual ~PointChecker() = default;
  virtual int dof() const = 0;
  /// Against bounds, constraints and validity: empty when it passes, else the first violation.
  virtual std::string violation(const double* q) = 0;
  /// Against bounds and validity only (no constraint): empty when it passes.
  virtual std::string invalidity(const double* q) = 0;
  /// Against the constraints only: empty when they hold.
  virtual std::string constraint_violation(const double* q) = 0;
  /// Largest constraint residual (0 when unconstrained).
  virtual double residual(const double* q) = 0;
};

template <class V>
class Space : public PointChecker {
 public:
  virtual double lower(int j) const = 0;
  virtual double upper(int j) const = 0;
  /// False when there is no constraint (project() is the identity).
  virtual bool constrained() const = 0;
  /// Per lane: inside the bounds and valid (collision-free). q[j] = coordinate j across lanes.
  virtual simd::Mask<V> valid(const V* q) = 0;
  /// True when every lane is valid; may stop at the first invalid lane.
  virtual bool all_valid(const V* q) { return simd::all(valid(q)); }
  /// Projects every lane onto the manifold in place; returns the lanes that converged.
  /// first_lane: the caller only needs one converged lane, projection may stop once one has.
  virtual simd::Mask<V> project(V* q, bool first_lane) = 0;
  /// Lanes that certainly pass the double-precision constraint check (constraint_violation), by a
  /// cheaper float test; a false lane may pass too (ask constraint_violation). Default: every lane
  /// of an unconstrained space, none of a constrained one.
  virtual simd::Mask<V> certainly_on_manifold(const V* q) {
    (void)q;
    return constrained() ? simd::mask_false<V>() : simd::mask_true<V>();
  }
  /// Projects `count` directions (rows of dof() floats in d) onto the tangent space of the manifold
  /// at q (a point on it): their components along the normals of the equality-like constraint rows
  /// are removed (planning/tangent.hpp). False (d unchanged) when the space has no such normals.
  virtual bool tangent_project(const float* q, float* d, int count) {
    (void)q, (void)d, (void)count;
    return false;
  }
  /// Iterations the last project() call ran (statistics; 0 when unknown).
  virtual int projection_iterations() const { return 0; }
  virtual std::unique_ptr<Space> clone() const = 0;
};

/// An abstract space R^d with bounds, a user validity function and optional user constraint
/// rows f(q) = 0 with Jacobian; projection is damped Gauss-Newton (J^T (J J^T + lambda I)^-1 f).
template <class V>
class FunctionSpace final : public Space<V> {
 public:
  using BatchValid = std::function<simd::Mask<V>(const V* q)>;
  using PointValid = std::function<bool(const double* q)>;
  /// Fills f[k] and J[k * dof] (row-major) for the batch.
  using BatchConstraint = std::function<void(const V* q, V* f, V* J)>;
  using PointResidual = std::function<void(const double* q, double* f)>;

  FunctionSpace(std::vector<double> lower, std::vector<double> upper, BatchValid valid, PointValid point_valid)
      : lo_(std::move(lower)), hi_(std::move(upper)), valid_(std::move(valid)), point_valid_(std::move(point_valid)) {}

  /// Adds k constraint rows (batched, with Jacobian) and their double-precision reference.
  void set_constraint(int rows, BatchConstraint f, PointResidual reference, double tolerance = 1e-4, int max_iterations = 50) {
    rows_ = rows;
    f_ = std::move(f);
    ref_ = std::move(reference);
    tol_ = tolerance;
    iters_ = max_iterations;
  }

  int dof() const override { return static_cast<int>(lo_.size()); }
  double lower(int j) const override { return lo_[j]; }
  double upper(int j) const override { return hi_[j]; }
  bool constrained() const override { return rows_ > 0; }

  simd::Mask<V> valid(const V* q) override {
    simd::Mask<V> ok = valid_(q);
    for (int j = 0; j < dof(); ++j) {
      ok = ok && (q[j] >= V(static_cast<float>(lo_[j]))) && (q[j] <= V(static_cast<float>(hi_[j])));
    }
    return ok;
  }

  simd::Mask<V> project(V* q, bool first_lane) override {
    if (rows_ == 0) return simd::mask_true<V>();
    const int n = dof(), k = rows_;
    std::vector<V> f(k), J(k * n), A(k * k), y(k);
    simd::Mask<V> done = simd::mask_false<V>();
    const V tol(static_cast<float>(tol_));
    for (int it = 0; it <= iters_; ++it) {
      f_(q, f.data(), J.data());
      V worst(0.0f);
      for (int r = 0; r < k; ++r) worst = simd::max(worst, simd::abs(f[r]));
      done = worst <= tol;
      if (simd::all(done) || (first_lane && simd::any(done)) || it == iters_) break;
      // A = J J^T + lambda I, solve A y = f by Cholesky (k small), q -= J^T y for lanes not done.
      for (int a = 0; a < k; ++a)
        for (int b = 0; b <= a; ++b) {
          V s = a == b ? V(1e-6f) : V(0.0f);
          for (int j = 0; j < n; ++j) s = simd::fma(J[a * n + j], J[b * n + j], s);
          A[a * k + b] = s;
        }
      for (int a = 0; a < k; ++a) {
        for (int b = 0; b < a; ++b) {
          V s = A[a * k + b];
          for (int c = 0; c < b; ++c) s = simd::fnma(A[a * k + c], A[b * k + c], s);
          A[a * k + b] = s / A[b * k + b];
        }
        V d = A[a * k + a];
        for (int c = 0; c < a; ++c) d = simd::fnma(A[a * k + c], A[a * k + c], d);
        A[a * k + a] = simd::sqrt(simd::max(d, V(1e-12f)));
      }
      for (int a = 0; a < k; ++a) {
        V s = f[a];
        for (int c = 0; c < a; ++c) s = simd::fnma(A[a * k + c], y[c], s);
        y[a] = s / A[a * k + a];
      }
      for (int a = k - 1; a >= 0; --a) {
        V s = y[a];
        for (int c = a + 1; c < k; ++c) s = simd::fnma(A[c * k + a], y[c], s);
        y[a] = s / A[a * k + a];
      }
      for (int j = 0; j < n; ++j) {
        V step(0.0f);
        for (int r = 0; r < k; ++r) step = simd::fma(J[r * n + j], y[r], step);
        q[j] = simd::select(done, q[j], q[j] - step);
      }
    }
    return done;
  }

  std::string violation(const double* q) override {
    if (auto s = invalidity(q); !s.empty()) return s;
    return constraint_violation(q);
  }
  std::string constraint_violation(const double* q) override {
    if (rows_ > 0) {
      std::vector<double> f(rows_);
      ref_(q, f.data());
      for (int r = 0; r < rows_; ++r)
        if (!(std::abs(f[r]) <= tol_ * 1.01)) return "constraint row " + std::to_string(r) + " residual " + std::to_string(f[r]);
    }
    return {};
  }
  std::string invalidity(const double* q) override {
    for (int j = 0; j < dof(); ++j)
      if (!(q[j] >= lo_[j] && q[j] <= hi_[j])) return "coordinate " + std::to_string(j) + " outside its bounds";
    if (!point_valid_(q)) return "invalid (user validity function)";
    return {};
  }
  double residual(const double* q) override {
    double w = 0;
    if (rows_ > 0) {
      std::vector<double> f(rows_);
      ref_(q, f.data());
      for (double v : f) w = std::max(w, std::abs(v));
    }
    return w;
  }
  /// Every constraint row is an equality: the normals are the rows of J at q.
  bool tangent_project(const float* q, float* d, int count) override {
    if (rows_ == 0) return false;
    const int n = dof(), k = rows_;
    std::vector<V> qv(n), f(k), J(static_cast<std::size_t>(k) * n, V(0.0f));
    for (int j = 0; j < n; ++j) qv[j] = V(q[j]);
    f_(qv.data(), f.data(), J.data());
    std::vector<double> Jd(J.size()), N;
    for (std::size_t i = 0; i < J.size(); ++i) Jd[i] = static_cast<double>(simd::lane(J[i], 0));
    const int m = orthonormal_rows(Jd.data(), k, n, N);
    if (m == 0) return false;
    for (int i = 0; i < count; ++i) remove_normals(N.data(), m, n, d + static_cast<std::size_t>(i) * n);
    return true;
  }
  std::unique_ptr<Space<V>> clone() const override { return std::make_unique<FunctionSpace>(*this); }

 private:
  std::vector<double> lo_, hi_;
  BatchValid valid_;
  PointValid point_valid_;
  int rows_ = 0;
  BatchConstraint f_;
  PointResidual ref_;
  double tol_ = 1e-4;
  int iters_ = 50;
};

}  // namespace vcmp::planning

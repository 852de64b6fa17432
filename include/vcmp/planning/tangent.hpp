// Tangent space of a constraint manifold at a configuration, for the planner's extend steps.
//
// The manifold's normals at q are the Jacobian rows of the constraint rows that act as equalities:
// rows whose bounds are narrower than `tight_width` (lp: the two held position axes of the line;
// plane: the plane's normal axis; whole body: fixed and relative poses), taken whether or not q is
// inside those narrow bounds (the hinged Jacobian of evaluate() is zero inside them), plus the wide
// rows q is outside of (an inequality at its bound: conservatively held). The rows are
// orthonormalised (modified Gram-Schmidt, dependent or zero rows dropped), and a direction is
// projected onto their null space: d - N^T N d. Double precision, one configuration at a time.
#pragma once

#include <cmath>
#include <vector>

#include "vcmp/constraint/constraint_set.hpp"
#include "vcmp/constraint/evaluate.hpp"

namespace vcmp::planning {

/// Orthonormalises the rows of J (rows x n, row-major) by modified Gram-Schmidt into N (k x n);
/// zero rows and rows dependent on earlier ones are dropped. Returns k.
inline int orthonormal_rows(const double* J, int rows, int n, std::vector<double>& N) {
  N.clear();
  std::vector<double> v(n);
  int k = 0;
  for (int r = 0; r < rows; ++r) {
    const double* src = J + static_cast<std::size_t>(r) * n;
    double norm0 = 0;
    for (int j = 0; j < n; ++j) norm0 += src[j] * src[j];
    if (!(norm0 > 1e-18)) continue;
    v.assign(src, src + n);
    for (int i = 0; i < k; ++i) {
      const double* u = N.data() + static_cast<std::size_t>(i) * n;
      double dot = 0;
      for (int j = 0; j < n; ++j) dot += u[j] * v[j];
      for (int j = 0; j < n; ++j) v[j] -= dot * u[j];
    }
    double norm = 0;
    for (int j = 0; j < n; ++j) norm += v[j] * v[j];
    if (!(norm > 1e-12 * norm0)) continue;  // dependent on the rows already kept
    const double inv = 1.0 / std::sqrt(norm);
    for (int j = 0; j < n; ++j) N.push_back(v[j] * inv);
    ++k;
  }
  return k;
}

/// d -= N^T N d (N: k orthonormal rows of n values).
template <class T>
void remove_normals(const double* N, int k, int n, T* d) {
  for (int i = 0; i < k; ++i) {
    const double* u = N + static_cast<std::size_t>(i) * n;
    double dot = 0;
    for (int j = 0; j < n; ++j) dot += u[j] * static_cast<double>(d[j]);
    for (int j = 0; j < n; ++j) d[j] = static_cast<T>(static_cast<double>(d[j]) - dot * u[j]);
  }
}

class TangentSpace {
 public:
  /// Rows narrower than tight_width (upper - lower) count as equalities.
  TangentSpace(const ConstraintSet& set, double tight_width) : set_(&set), scratch_(set) {
    for (Constraint c : set.constraints()) {
      for (int r = 0; r < c.rows; ++r)
        if (c.upper[r] - c.lower[r] <= tight_width) c.lower[r] = c.upper[r] = 0.5 * (c.lower[r] + c.upper[r]);
      rows_ += c.rows;
      items_.push_back(std::move(c));  // collapsed bounds: evaluate() keeps these rows' Jacobian
    }
    const int n = set.dof();
    J_.assign(static_cast<std::size_t>(rows_) * n, 0.0);
    e_.assign(rows_, 0.0);
    q_.assign(n, 0.0);
  }

  /// Normals at q (n values); returns how many independent ones there are.
  template <class T>
  int compute(const T* q) {
    const int n = set_->dof();
    for (int j = 0; j < n; ++j) q_[j] = static_cast<double>(q[j]);
    const Model* model = set_->model();
    int row = 0;
    for (const Constraint& c : items_) {
      if (model) forward_kinematics_bodies(*model, q_.data(), *scratch_.kin, c.bodies);
      evaluate(*set_, c, q_.data(), scratch_, e_.data() + row, J_.data() + static_cast<std::size_t>(row) * n);
      row += c.rows;
    }
    k_ = orthonormal_rows(J_.data(), rows_, n, N_);
    return k_;
  }

  /// d -= N^T N d for the normals of the last compute().
  template <class T>
  void project(T* d) const {
    remove_normals(N_.data(), k_, set_->dof(), d);
  }

  int normals() const { return k_; }
  /// Row i of the orthonormal normals (n values).
  const double* normal(int i) const { return N_.data() + static_cast<std::size_t>(i) * set_->dof(); }

 private:
  const ConstraintSet* set_;
  EvalScratch<double> scratch_;
  std::vector<Constraint> items_;
  int rows_ = 0, k_ = 0;
  std::vector<double> J_, e_, q_, N_;
};

}  // namespace vcmp::planning

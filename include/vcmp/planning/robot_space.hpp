// A robot's configuration space for the planner: joint limits and collisions from a CollisionModel,
// an optional constraint stack projected by cyclic damped Gauss-Newton (one step per constraint
// in order, J^T (J J^T + lambda I)^-1 e, clamped to the joint limits, until every constraint holds).
#pragma once

#include <memory>
#include <span>
#include <string>

#include "vcmp/collision/checker.hpp"
#include "vcmp/constraint/constraint_set.hpp"
#include "vcmp/constraint/evaluate.hpp"
#include "vcmp/planning/space.hpp"
#include "vcmp/projection/cholesky.hpp"

namespace vcmp::planning {

struct ProjectionOptions {
  double tolerance = 1e-4;        // largest residual norm of every constraint (float projection)
  double check_tolerance = 2e-4;  // the double-precision reference accepts this much
  int max_iterations = 50;
  double damping = 1e-6;
  double max_step = 0.5;  // longest joint-space step per iteration (divergence guard)
};

template <class V>
class RobotSpace final : public Space<V> {
 public:
  RobotSpace(std::shared_ptr<const CollisionModel> cm, std::shared_ptr<const ConstraintSet> cs, ProjectionOptions opt = {})
      : cm_(std::move(cm)), cs_(std::move(cs)), opt_(opt), cscr_(*cm_) {
    step_.resize(dof());
    if (cs_ && cs_->empty()) cs_.reset();
    if (cs_) {
      escr_ = std::make_unique<EvalScratch<V>>(*cs_);
      e_.resize(cs_->max_rows());
      J_.resize(static_cast<std::size_t>(cs_->max_rows()) * dof());
      A_.resize(static_cast<std::size_t>(cs_->max_rows()) * cs_->max_rows());
    }
  }
  RobotSpace(const RobotSpace& o) : RobotSpace(o.cm_, o.cs_, o.opt_) {}

  int dof() const override { return cm_->model().dof_count(); }
  double lower(int j) const override {
    const auto& d = cm_->model().dofs[j];
    return d.bounded ? d.lower : -M_PI;
  }
  double upper(int j) const override {
    const auto& d = cm_->model().dofs[j];
    return d.bounded ? d.upper : M_PI;
  }
  bool constrained() const override { return cs_ != nullptr; }
  const CollisionModel& collision() const { return *cm_; }
  const ConstraintSet* constraints() const { return cs_.get(); }

  simd::Mask<V> valid(const V* q) override { return cm_->valid(q, cscr_); }

  simd::Mask<V> project(V* q, bool first_lane) override {
    if (!cs_) return simd::mask_true<V>();
    const Model& m = cm_->model();
    const int nd = dof();
    const V tol2(static_cast<float>(opt_.tolerance * opt_.tolerance));
    const V lam(static_cast<float>(opt_.damping));
    const V max_step2(static_cast<float>(opt_.max_step * opt_.max_step));
    simd::Mask<V> done = simd::mask_false<V>();
    for (int it = 0; it <= opt_.max_iterations; ++it) {
      simd::Mask<V> clean = simd::mask_true<V>();
      for (const Constraint& c : cs_->constraints()) {
        if (!c.bodies.empty()) forward_kinematics_bodies(m, q, *escr_->kin, c.bodies);
        evaluate(*cs_, c, q, *escr_, e_.data(), J_.data());
        V n2(0.0f);
        for (int r = 0; r < c.rows; ++r) n2 = simd::fma(e_[r], e_[r], n2);
        const simd::Mask<V> ok = n2 <= tol2;
        clean = clean && ok;
        if (it == opt_.max_iterations) continue;
        const simd::Mask<V> move = !(ok || done);
        if (!simd::any(move)) continue;
        const int k = c.rows;
        for (int a = 0; a < k; ++a)
          for (int b = 0; b <= a; ++b) {
            V s = a == b ? lam : V(0.0f);
            for (int j = 0; j < nd; ++j) s = simd::fma(J_[a * nd + j], J_[b * nd + j], s);
            A_[a * k + b] = s;
          }
        solve_spd(A_.data(), e_.data(), k);
        V len2(0.0f);
        for (int j = 0; j < nd; ++j) {
          V s(0.0f);
          for (int r = 0; r < k; ++r) s = simd::fma(J_[r * nd + j], e_[r], s);
          step_[j] = s;
          len2 = simd::fma(s, s, len2);
        }
        const V scale = simd::select(len2 > max_step2, simd::sqrt(max_step2 / len2), V(1.0f));
        for (int j = 0; j < nd; ++j) {
          V x = q[j] - scale * step_[j];
          const auto& d = m.dofs[j];
          if (d.bounded) x = simd::clamp(x, V(static_cast<float>(d.lower)), V(static_cast<float>(d.upper)));
          q[j] = simd::select(move, x, q[j]);
        }
      }
      done = done || clean;
      if (simd::all(done) || (first_lane && simd::any(done))) break;
    }
    return done;
  }

  std::string violation(const double* q) override {
    if (auto s = invalidity(q); !s.empty()) return s;
    if (cs_) {
      const auto v = violations(*cs_, std::span<const double>(q, dof()));
      for (std::size_t i = 0; i < v.size(); ++i)
        if (!(v[i] <= opt_.check_tolerance))
          return "constraint '" + (*cs_)[i].name + "' violated by " + std::to_string(v[i]) + " (tolerance " +
                 std::to_string(opt_.check_tolerance) + ")";
    }
    return {};
  }
  std::string invalidity(const double* q) override {
    if (auto r = cm_->explain(std::span<const double>(q, dof()))) return r->message;
    return {};
  }
  double residual(const double* q) override { return cs_ ? max_violation(*cs_, std::span<const double>(q, dof())) : 0.0; }
  std::unique_ptr<Space<V>> clone() const override { return std::make_unique<RobotSpace>(*this); }

 private:
  std::shared_ptr<const CollisionModel> cm_;
  std::shared_ptr<const ConstraintSet> cs_;
  ProjectionOptions opt_;
  CollisionScratch<V> cscr_;
  std::unique_ptr<EvalScratch<V>> escr_;
  std::vector<V> e_, J_, A_, step_;
};

}  // namespace vcmp::planning

// A robot's configuration space for the planner: joint limits and collisions from a CollisionModel,
// an optional constraint stack projected by vcmp::project (include/vcmp/projection/project.hpp):
// damped Gauss-Newton steps J^T (J J^T + lambda I)^-1 e clamped to the joint limits, one step per
// constraint (a single constraint) or one step on all rows stacked (several coupled constraints).
#pragma once

#include <algorithm>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "vcmp/collision/checker.hpp"
#include "vcmp/constraint/constraint_set.hpp"
#include "vcmp/planning/space.hpp"
#include "vcmp/planning/tangent.hpp"
#include "vcmp/projection/project.hpp"

namespace vcmp::planning {

/// Projection settings of a planning problem (`projection.*` in problem files; docs/constraints.md).
/// Stricter than ProjectionSettings' defaults: interpolated path points must also pass the
/// double-precision check at check_tolerance.
struct ProjectionOptions {
  double tolerance = 1e-4;        // largest residual norm of every constraint (float projection)
  double check_tolerance = 2e-4;  // the double-precision reference accepts this much
  int max_iterations = 50;        // cycles / stacked steps, the final checking one included
  double damping = 1e-6;          // lambda for a single constraint
  double stacked_damping = 1e-3;  // lambda for a stacked set (float Cholesky of the larger, coupled J J^T)
  double max_step = 0.5;          // longest joint-space step per iteration (divergence guard)
  double max_distance = 0.0;      // a lane farther than this from its seed fails (<= 0: no limit)
  bool reduce_rows = true;        // ProjectionSettings::reduce_rows (the same results, fewer rows per step)
  double centre_width = 0.01;     // ProjectionSettings::centre_width (0: the hinge on every row)

  /// The projection settings for a constraint set: Stacked for several constraints (coupled stacks
  /// converge in far fewer steps than cyclically), Cyclic (the same thing) for one. With 1e-6 the
  /// stacked Digit projection needs about 5 steps per planner call (long tail), with 1e-3 about 3.
  ProjectionSettings settings(const ConstraintSet& set) const {
    ProjectionSettings s;
    s.method = ProjectionMethod::InnerLM;
    s.combination = set.size() > 1 ? ProjectionCombination::Stacked : ProjectionCombination::Cyclic;
    s.tolerance = tolerance;
    s.max_iterations = max_iterations + 1;  // + the final checking cycle
    s.damping = s.combination == ProjectionCombination::Stacked ? stacked_damping : damping;
    s.max_step = max_step;
    s.max_distance = max_distance;
    s.reduce_rows = reduce_rows;
    s.centre_width = centre_width;
    return s;
  }
};

template <class V>
class RobotSpace final : public Space<V> {
 public:
  RobotSpace(std::shared_ptr<const CollisionModel> cm, std::shared_ptr<const ConstraintSet> cs, ProjectionOptions opt = {})
      : cm_(std::move(cm)), cs_(std::move(cs)), opt_(opt), cscr_(*cm_), explain_(cm_->model()) {
    if (cs_ && cs_->empty()) cs_.reset();
    if (cs_) {
      settings_ = opt_.settings(*cs_);
      probe_settings_ = settings_;
      probe_settings_.tolerance = opt_.check_tolerance - 0.1 * opt_.tolerance;
      pscr_ = std::make_unique<ProjectionScratch<V>>(*cs_);
      reference_ = std::make_unique<EvalScratch<double>>(*cs_);
      tangent_ = std::make_unique<TangentSpace>(*cs_, kTightWidth);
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
  bool all_valid(const V* q) override { return cm_->all_valid(q, cscr_); }

  simd::Mask<V> project(V* q, bool first_lane) override {
    if (!cs_) return simd::mask_true<V>();
    return vcmp::project(*cs_, settings_, q, *pscr_, first_lane ? ProjectMode::FirstLane : ProjectMode::AllLanes);
  }
  /// A lane the float projection (run with the tolerance check_tolerance - 0.1 tolerance) leaves
  /// where it is holds every constraint within that tolerance in float; float rounding of FK (about
  /// 1e-6) is far below the remaining margin (0.1 tolerance = 1e-5 by default), so the double check
  /// passes. Used only when check_tolerance >= 1.5 tolerance. (With `tolerance` itself, endpoints
  /// the problem loader accepted between tolerance and check_tolerance took the slow double check:
  /// 33 endpoints of the 65 plane sample problems.)
  simd::Mask<V> certainly_on_manifold(const V* q) override {
    if (!cs_) return simd::mask_true<V>();
    if (!(opt_.check_tolerance >= 1.5 * opt_.tolerance)) return simd::mask_false<V>();
    const int n = dof();
    probe_.assign(q, q + n);
    simd::Mask<V> same = vcmp::project(*cs_, probe_settings_, probe_.data(), *pscr_, ProjectMode::FirstLane);
    for (int j = 0; j < n; ++j) same = same && (probe_[j] == q[j]);
    return same;
  }
  /// Normals: the Jacobian rows of constraint rows with bounds narrower than kTightWidth, and of
  /// wider rows q lies outside of (TangentSpace).
  bool tangent_project(const float* q, float* d, int count) override {
    if (!tangent_ || tangent_->compute(q) == 0) return false;
    for (int i = 0; i < count; ++i) tangent_->project(d + static_cast<std::size_t>(i) * dof());
    return true;
  }
  /// Constraint rows with bounds narrower than this (m or rad) are equalities for tangent_project.
  static constexpr double kTightWidth = 1e-2;
  int projection_iterations() const override { return pscr_ ? pscr_->iterations : 0; }
  /// Settings and statistics of the last projection (null when unconstrained).
  const ProjectionSettings& projection_settings() const { return settings_; }
  const ProjectionScratch<V>* projection_scratch() const { return pscr_.get(); }

  std::string violation(const double* q) override {
    if (auto s = invalidity(q); !s.empty()) return s;
    return constraint_violation(q);
  }
  std::string constraint_violation(const double* q) override {
    if (cs_) {
      const auto v = violations(*cs_, std::span<const double>(q, dof()), *reference_);
      for (std::size_t i = 0; i < v.size(); ++i)
        if (!(v[i] <= opt_.check_tolerance))
          return "constraint '" + (*cs_)[i].name + "' violated by " + std::to_string(v[i]) + " (tolerance " +
                 std::to_string(opt_.check_tolerance) + ")";
    }
    return {};
  }
  std::string invalidity(const double* q) override {
    if (auto r = cm_->explain(std::span<const double>(q, dof()), explain_)) return r->message;
    return {};
  }
  double residual(const double* q) override {
    if (!cs_) return 0.0;
    double m = 0;
    for (double v : violations(*cs_, std::span<const double>(q, dof()), *reference_)) m = std::max(m, v);
    return m;
  }
  std::unique_ptr<Space<V>> clone() const override { return std::make_unique<RobotSpace>(*this); }

 private:
  std::shared_ptr<const CollisionModel> cm_;
  std::shared_ptr<const ConstraintSet> cs_;
  ProjectionOptions opt_;
  CollisionScratch<V> cscr_;
  ExplainScratch explain_;  // the double-precision check (invalidity)
  ProjectionSettings settings_, probe_settings_;
  std::unique_ptr<ProjectionScratch<V>> pscr_;
  std::vector<V> probe_;
  std::unique_ptr<TangentSpace> tangent_;
  std::unique_ptr<EvalScratch<double>> reference_;  // the double-precision checks (violation, residual)
};

}  // namespace vcmp::planning

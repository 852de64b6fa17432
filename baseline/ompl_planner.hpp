// Baseline: stock OMPL 1.5 (ProjectedStateSpace + RRTConnect when constrained, RealVectorStateSpace +
// RRTConnect otherwise) on our scalar constraint functions and our collision checker (one lane).
// Built only when OMPL is found (target vcmp_ompl); used by `vcmp bench` and the projection benchmark.
#pragma once

#include <cstdint>
#include <vector>

#include "vcmp/collision/checker.hpp"
#include "vcmp/constraint/constraint_set.hpp"
#include "vcmp/planning/planner.hpp"
#include "vcmp/projection/project.hpp"

namespace vcmp::baseline {

struct OmplSettings {
  double range = 1.0;             // RRTConnect range (0: OMPL's default)
  double delta = 0.1;             // ProjectedStateSpace step along the manifold (also motion-check spacing)
  double timeout = 10.0;          // seconds for solve(), measured with a plain timed termination condition
  double tolerance = 1e-3;        // constraint tolerance (OMPL's Newton projection and isSatisfied)
  int max_iterations = 50;        // Newton iterations of OMPL's projection
  bool our_projection = false;    // plug vcmp's projection (1 float lane) into Constraint::project
  ProjectionSettings projection;  // used when our_projection
  double resolution = 0.05;       // unconstrained: longest valid segment fraction is set from this
};

/// Seeds OMPL's random generators (call once, before the first plan_ompl).
void seed_ompl(std::uint64_t seed);

/// Plans with OMPL; the result's path is OMPL's path interpolated by its state space (dense on the
/// manifold at `delta`), not yet re-validated: the caller checks it independently.
planning::PlanResult plan_ompl(const CollisionModel& collision, const ConstraintSet& constraints, const std::vector<double>& start,
                               const std::vector<double>& goal, const OmplSettings& settings);

}  // namespace vcmp::baseline

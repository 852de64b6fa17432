// Baseline: stock OMPL 1.5 (ProjectedStateSpace + RRTConnect when constrained, RealVectorStateSpace +
// RRTConnect otherwise) on our scalar constraint functions and our collision checker (one lane).
// Built only when OMPL is found (target vcmp_ompl); used by `vcmp bench` and the projection benchmark.
#pragma once

#include <ompl/base/Constraint.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "vcmp/collision/checker.hpp"
#include "vcmp/constraint/constraint_set.hpp"
#include "vcmp/planning/planner.hpp"
#include "vcmp/projection/project.hpp"

namespace vcmp::baseline {

struct OmplSettings {
  double range = 1.0;             // RRTConnect range (0: OMPL's default)
  double delta = 0.1;             // ProjectedStateSpace step along the manifold (also motion-check spacing)
  double lambda = 2.0;            // ProjectedStateSpace lambda (OMPL's default 2): geodesic length <= lambda x distance
  double timeout = 10.0;          // seconds for solve(), measured with a plain timed termination condition
  long max_projections = 0;       // constrained: solve() also stops after this many projections (0: no limit)
  double tolerance = 1e-3;        // constraint tolerance (OMPL's Newton projection and isSatisfied)
  int max_iterations = 50;        // Newton iterations of OMPL's projection
  bool our_projection = false;    // plug vcmp's projection (1 float lane) into Constraint::project
  ProjectionSettings projection;  // used when our_projection
  double resolution = 0.05;       // unconstrained: longest valid segment fraction is set from this
  // Constrained: RRTConnect's samples lie on the manifold inside the joint limits (an ambient sample
  // projected, redrawn when the projection fails or leaves the limits, at most sample_attempts
  // times). OMPL's own ProjectedStateSampler clamps the projected sample to the bounds, which leaves it
  // off the manifold; the geodesic toward it then never arrives, ConstrainedStateSpace::interpolate
  // returns the tree state itself and RRTConnect is trapped (whole-body trees stayed at 2-7 states).
  bool bounded_sampling = true;
  int sample_attempts = 1000;
  // Constrained: RRTConnect's extension walks the manifold toward the sample only for its range (the
  // walk is OMPL's: delta steps, each projected, stopping on a deviation above lambda x delta or no
  // progress) and keeps the state reached. Stock ConstrainedStateSpace::interpolate walks the whole
  // way to the sample and, when the walk stalls before it (a local minimum of the distance on the
  // manifold, common over long whole-body distances), returns the tree state: nothing is added.
  bool truncated_interpolation = false;
};

/// Counters of one OMPL run (why it failed, when it did).
struct OmplStats {
  long samples = 0;              // RRTConnect samples (sampleUniform calls)
  long sample_draws = 0;         // ambient draws (bounded sampling: rejected draws included)
  long projections = 0;          // Constraint::project calls
  long projection_failures = 0;  // of which did not reach the tolerance
  long geodesics = 0;            // discreteGeodesic calls (interpolation and motion checks)
  long geodesic_failures = 0;    // of which did not reach their target
  long validity_checks = 0;      // state validity checks
  long invalid_states = 0;       // of which invalid (collision or outside the joint limits)
  long out_of_bounds = 0;        // of which outside the joint limits
  std::int64_t cpu_time_ns = 0;  // CPU time of the planning thread in solve() (the interval planning_time_ns times)
};

/// The constraint stack as OMPL sees it: the stacked hinged residual (ConstraintSet::rows() rows) and its
/// analytic Jacobian, in double precision; project() is OMPL's Newton projection (or ours, our_projection).
std::shared_ptr<ompl::base::Constraint> make_constraint(const ConstraintSet& constraints, const OmplSettings& settings, OmplStats& stats);

/// Seeds OMPL's random generators (call once, before the first plan_ompl).
void seed_ompl(std::uint64_t seed);

/// Plans with OMPL; the result's path is OMPL's path made dense: unconstrained by its interpolation,
/// constrained by the manifold walk of each edge that the motion check validated (delta steps). Not
/// yet re-validated: the caller checks it independently.
planning::PlanResult plan_ompl(const CollisionModel& collision, const ConstraintSet& constraints, const std::vector<double>& start,
                               const std::vector<double>& goal, const OmplSettings& settings, OmplStats* stats = nullptr);

}  // namespace vcmp::baseline

// Batched projection of configurations onto the constraint manifold (one configuration per lane).
//
// Step per constraint (or per stack of all rows) with residual e and Jacobian J (k x n):
//   InnerLM:          dq = J^T (J J^T + damping I)^-1 e      (k x k Cholesky)
//   OuterLM:          dq = (J^T J + damping I)^-1 J^T e      (n x n Cholesky)
//   GradientDescent:  dq = J^T e
// then q -= rate * dq, with the step norm capped at max_step, and q clamped to the set's joint
// limits after every step (unbounded coordinates are left alone; limits rounded inward to the lane
// scalar, so a clamped float is inside the double-precision limits too). Cyclic mode takes one step per
// violated constraint in the set's order; a lane has converged once a whole cycle finds every
// constraint within tolerance (so no step was taken and every residual was measured at the final q).
// Cyclic InnerLM steps on a pose constraint use only the rows that are outside their bounds in
// some stepping lane, or equalities (ProjectionSettings::reduce_rows): the same step, a smaller system.
// Stacked mode takes one step on all rows together. A lane fails when it travels farther than
// max_distance from its seed (it is then frozen) or when max_iterations cycles pass.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "vcmp/constraint/constraint_set.hpp"
#include "vcmp/constraint/evaluate.hpp"
#include "vcmp/projection/cholesky.hpp"

namespace vcmp {

enum class ProjectionMethod { InnerLM, OuterLM, GradientDescent };
enum class ProjectionCombination { Cyclic, Stacked };
enum class ProjectMode { AllLanes, FirstLane };

struct ProjectionSettings {
  ProjectionMethod method = ProjectionMethod::InnerLM;
  ProjectionCombination combination = ProjectionCombination::Cyclic;
  double rate = 1.0;          // step scale (1 = full Gauss-Newton step)
  double damping = 1e-4;      // lambda added to the diagonal of J J^T or J^T J
  double tolerance = 1e-3;    // a constraint holds when its residual norm (m / rad mixed) is <= this
  int max_iterations = 100;   // cycles (or stacked steps), including the final checking cycle
  double max_step = 0.5;      // largest norm of one step (rad, m); larger steps are scaled down
  double max_distance = 2.0;  // a lane farther than this from its seed (Euclidean in q) fails; <= 0: no limit
  // Cyclic InnerLM on a pose constraint: each step solves for the rows some stepping lane lies
  // outside of (plus equality rows) only; the other rows are zero in every such lane, so the step is
  // the full system's (same values, a zero's sign aside). false: always all rows (the reference).
  bool reduce_rows = true;
  // Cyclic InnerLM on a pose constraint (reduce_rows or not: the same steps): rows whose bounds are narrower than this
  // (but not equal) are stepped toward the middle of their bounds in every stepping lane (residual
  // value - middle, Jacobian row not hinged), as if they were equalities, instead of toward the
  // nearer bound and only in lanes outside it. With the hinge a lane inside a narrow row's bounds
  // has a zero row there, so its step can push that row out and the next cycle steps again.
  // Only constraints with at least two such rows (one alone cannot be pushed out by the step on
  // another). Convergence is still judged on the hinged residual. 0: off (the hinge everywhere).
  double centre_width = 0;
};

/// Names for settings fields, e.g. "inner_lm" (throws Error otherwise).
ProjectionMethod projection_method_from_string(const std::string& s);
std::string to_string(ProjectionMethod m);

/// Per-thread memory for projecting batches of one ConstraintSet, plus the last call's statistics.
template <class V>
class ProjectionScratch {
 public:
  explicit ProjectionScratch(const ConstraintSet& set);
  EvalScratch<V> eval;
  std::vector<V> e, J, A, b, dq, seed;
  std::vector<int> union_bodies;
  // Per constraint (then the union): the body list holds every moving body, so the poses come from
  // forward_kinematics (one pass, each pose kept in registers for its child; the same values).
  std::vector<char> all_bodies;
  bool union_all_bodies = false;
  std::vector<simd::Scalar<V>> lower, upper;  // joint limits in the lane scalar, rounded inward
  bool finite_limits = true;                  // every joint limit is finite
  // Per constraint: its rows whose bounds are equal (bit r), and whether a cyclic InnerLM step may
  // use only some of its rows (ProjectionSettings::reduce_rows: a pose with distinct_dofs).
  std::vector<unsigned> equality_rows;
  std::vector<char> reducible;
  // Sparsity of the Jacobian: for each pair (a, b) of constraints the columns both can depend on
  // (Constraint::cols intersected, pair_cols[a * size + b]); InnerLM steps sum over these only.
  std::vector<std::vector<int>> pair_cols;
  // pair_cols as runs of consecutive columns: begin, end, begin, end, ... (the J J^T sums).
  std::vector<std::vector<int>> pair_runs;
  // Stacked InnerLM step on several constraints: the Cholesky factor of J J^T is computed on its
  // structural non-zeros only (fill-in included; on Digit the hands share no column with the feet,
  // so their rows skip those). `chol` holds, per column j, the columns k < j of row j's non-zeros,
  // then the rows i > j with L(i, j) != 0 in groups of consecutive rows that share the k < j where
  // both rows are non-zero: the count of groups, and for each the count of rows, the rows, those k
  // (the solve runs four rows of a group at a time). `fwd` / `back` hold the non-zeros of each row /
  // column for the two triangular solves. Every index list is stored as runs of consecutive
  // indices: the count of runs, then begin, end of each (detail::append_runs). Rows stay in the
  // set's order (`order`, `order_start`, `order_row` map positions to constraints and rows of J), so
  // every non-trivial operation is the dense factorization's, in the same order: the same result.
  // Empty when the set has one constraint.
  std::vector<int> order, order_start, order_row, chol, fwd, back;
  bool J_clean = false;  // s.J holds the stacked layout, zero outside each constraint's columns
  // ProjectionSettings::centre_width: per constraint, its rows stepped toward the middle (bit r),
  // that middle per row, and the constraint with those rows' bounds set to the middle (for the
  // unhinged Jacobian rows); built for the width centre_built_for.
  double centre_built_for = -1;
  std::vector<unsigned> centre_rows;
  std::vector<std::array<simd::Scalar<V>, 6>> centre_mid;
  std::vector<Constraint> centred;
  std::vector<LaneBounds<simd::Scalar<V>>> centre_bounds;  // of `centred`
  // Statistics of the last project() call.
  int iterations = 0;          // cycles run
  int jacobians = 0;           // Jacobian evaluations (full steps), cyclic mode
  std::uint32_t diverged = 0;  // lanes stopped by the distance guard (bit i = lane i)
  V worst_squared = V(0);      // per lane, the largest squared constraint residual norm seen in the last cycle
  /// Lane i's largest constraint residual norm seen in the last cycle (computed when asked: one
  /// double sqrt per lane was ~60 of the ~750 instructions of a planner call at 8 lanes).
  double lane_residual(int i) const { return std::sqrt(static_cast<double>(simd::lane(worst_squared, i))); }
};

template <class V>
simd::Mask<V> project(const ConstraintSet& set, const ProjectionSettings& settings, V* q, ProjectionScratch<V>& scratch,
                      ProjectMode mode = ProjectMode::AllLanes);

/// Double-precision projection of one configuration (same algorithm, V = double); returns success.
bool project_reference(const ConstraintSet& set, const ProjectionSettings& settings, std::vector<double>& q, int* iterations = nullptr);

}  // namespace vcmp

#include "vcmp/projection/project_impl.hpp"

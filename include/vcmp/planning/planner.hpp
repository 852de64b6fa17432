// Bidirectional RRT-Connect over batched validity and projection; constrained when the space is.
//
// Constrained extend (two-stage): steer a range-limited step toward the sample, project that point
// and lanes-1 Gaussian perturbations of it at once until one lane converges, plus
// candidate_iterations more iterations (so the unperturbed point, if it converges a little later,
// still competes), keep the first converged, valid candidate in lane order within twice the step;
// then build the edge: project points placed along it all at once (at most
// half the resolution apart when one batch of lanes allows it, so bisection is rarely needed), check
// neighbour spacing, and bisect gaps (interpolate, project, check, in batches) until every gap is
// within the resolution. The edge's dense points are stored, so a path is dense on the manifold.
// One-stage variant: the points along the edge to the unprojected steer point are projected.
// Projected samples (optional): the uniform samples are drawn a batch of lanes at a time and
// projected together; the converged ones that are valid are extended to as on-manifold targets.
// Sample steps (optional): the tree takes up to sample_steps extend steps toward each sample, each
// from the node just added and only while it gets closer; connect starts from the last.
#pragma once

#include <chrono>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "vcmp/planning/rng.hpp"
#include "vcmp/planning/space.hpp"

namespace vcmp::planning {

struct PlannerSettings {
  double range = 0.7;           // longest extension step (joint-space Euclidean distance)
  double resolution = 0.05;     // largest gap between consecutive dense waypoints
  long max_iterations = 20000;  // RRT-Connect iterations (samples)
  double time_limit = 10.0;     // seconds of planning (simplification not counted)
  std::uint64_t seed = 1;
  bool two_stage = true;              // false: one-stage extend (ablation)
  double perturbation = 0.3;          // std. dev. of the (near-Gaussian) candidate perturbations, as a fraction of the step
  double spacing_factor = 2.0;        // after projection, neighbours may be at most this times the placed spacing apart
  double refine_ratio = 0.75;         // a bisection point must be within this fraction of its gap from both ends
  int max_edge_points = 2000;         // an edge needing more dense points is rejected
  bool dynamic_domain = false;        // dynamic-domain sampling
  double domain_radius = 0.5;         // radius given to a node whose extension failed
  double domain_alpha = 0.1;          // growth of a node's radius after a successful extension
  bool balance = true;                // extend the smaller tree
  bool partial_extend = false;        // constrained: keep the valid prefix of an edge that hits an obstacle
  int partial_min_points = 2;         // ... if it has at least this many dense points
  int edge_attempts = 16;             // two-stage: valid candidates whose edge is tried before the extension fails (16: all lanes)
  int candidate_iterations = 1;       // two-stage: projection iterations after the first candidate converges (0: stop there)
  bool tangent_steps = false;         // two-stage: steer along the tangent space at the node (Space::tangent_project)
  bool tangent_perturbation = false;  // ... and perturb the candidates within it
  bool direct_edge = true;            // try the edge start -> goal before the first sample
  bool edge_probes = true;            // two-stage: after a failed edge, probe the other candidates' edges in one batch
  bool projected_samples = false;     // constrained: samples drawn a batch of lanes at a time and projected together; the
                                      // converged, valid ones are on-manifold targets (an edge straight to them within range)
  int sample_steps = 1;               // extend steps toward each sample: after the first, the tree keeps stepping toward it
                                      // from the node just added while each step gets closer (1: RRT-Connect's single step)
  bool simplify = true;               // shortcut the path
  int simplify_attempts = 200;
  bool measure_cpu_time = false;  // also record PlanResult::planning_cpu_ns (two thread-CPU clock reads per plan)
  /// Throws vcmp::Error naming the setting if a value is out of range or contradicts another.
  void check() const;
};

/// Counters of one plan() call (diagnostics; they cost an increment each).
struct PlannerStats {
  long extends = 0, extends_trapped = 0;                          // extend() calls, and those that added nothing
  long connects = 0, connect_steps = 0, connect_no_progress = 0;  // connect calls, their extend steps, stops without progress
  long connect_trapped = 0;                                       // connect steps that added nothing
  long stage1_none_converged = 0, stage1_none_valid = 0, stage1_none_in_range = 0;        // two-stage: why no candidate
  long edges = 0, edge_fail_project = 0, edge_fail_collision = 0, edge_fail_spacing = 0;  // make_edge calls, failures
  long edge_fail_refine_project = 0, edge_fail_refine_ratio = 0, edge_fail_refine_collision = 0, edge_fail_size = 0;
  long direct_edges = 0;                                                  // start -> goal edges tried (0 or 1)
  long edge_probe_batches = 0, edge_probe_rejects = 0;                    // edge_probes: batches, candidates dropped
  long endpoint_double_checks = 0;                                        // endpoints the float shortcut could not certify
  long stage1_iterations = 0;                                             // projection iterations of the two-stage candidates
  long sample_batches = 0, samples_converged = 0, samples_valid = 0;      // projected_samples: batches, converged, also valid
  long sample_extra_steps = 0;                                            // sample_steps > 1: steps after the first toward a sample
  long projections = 0, projection_iterations = 0, validity_batches = 0;  // batched project calls, their iterations, valid calls
};

/// Calls f(name, value) for every counter of s, in declaration order (for JSON, Python, reports).
template <class F>
void for_each_counter(const PlannerStats& s, F&& f) {
#define VCMP_COUNTER(name) f(#name, s.name)
  VCMP_COUNTER(extends);
  VCMP_COUNTER(extends_trapped);
  VCMP_COUNTER(connects);
  VCMP_COUNTER(connect_steps);
  VCMP_COUNTER(connect_no_progress);
  VCMP_COUNTER(connect_trapped);
  VCMP_COUNTER(stage1_none_converged);
  VCMP_COUNTER(stage1_none_valid);
  VCMP_COUNTER(stage1_none_in_range);
  VCMP_COUNTER(edges);
  VCMP_COUNTER(edge_fail_project);
  VCMP_COUNTER(edge_fail_collision);
  VCMP_COUNTER(edge_fail_spacing);
  VCMP_COUNTER(edge_fail_refine_project);
  VCMP_COUNTER(edge_fail_refine_ratio);
  VCMP_COUNTER(edge_fail_refine_collision);
  VCMP_COUNTER(edge_fail_size);
  VCMP_COUNTER(direct_edges);
  VCMP_COUNTER(edge_probe_batches);
  VCMP_COUNTER(edge_probe_rejects);
  VCMP_COUNTER(endpoint_double_checks);
  VCMP_COUNTER(stage1_iterations);
  VCMP_COUNTER(sample_batches);
  VCMP_COUNTER(samples_converged);
  VCMP_COUNTER(samples_valid);
  VCMP_COUNTER(sample_extra_steps);
  VCMP_COUNTER(projections);
  VCMP_COUNTER(projection_iterations);
  VCMP_COUNTER(validity_batches);
#undef VCMP_COUNTER
}

enum class Status { Solved, IterationLimit, TimeLimit, StartInvalid, GoalInvalid };
const char* to_string(Status s);

struct PlanResult {
  Status status = Status::IterationLimit;
  bool solved() const { return status == Status::Solved; }
  std::string reason;                           // why unsolved
  std::vector<std::vector<double>> path;        // dense raw path
  std::vector<std::vector<double>> simplified;  // dense simplified path (== path if not simplified)
  long iterations = 0;
  std::int64_t planning_time_ns = 0, simplify_time_ns = 0;
  std::int64_t planning_cpu_ns = 0;  // thread CPU time of the planning_time_ns interval (PlannerSettings::measure_cpu_time)
  std::size_t nodes = 0;
  double cost = 0, simplified_cost = 0;  // joint-space length
  PlannerStats stats;                    // counters of the planning part (simplification not counted)
};

/// Joint-space length of a path.
double path_cost(const std::vector<std::vector<double>>& path);

/// Result of an independent path check.
struct PathCheck {
  bool ok = true;
  std::string message;  // first violation
  double worst_residual = 0;
  double largest_gap = 0;
};
/// Re-checks a path in double precision: every waypoint against bounds, constraints and
/// validity (space.violation), every gap against the resolution, and every point interpolated
/// at the resolution between waypoints against bounds and validity; require_dense (constrained
/// paths): a gap above the resolution is a violation. Endpoints optional.
PathCheck check_path(PointChecker& space, const std::vector<std::vector<double>>& path, double resolution, bool require_dense,
                     const std::vector<double>* start = nullptr, const std::vector<double>* goal = nullptr);

template <class V>
class Planner {
 public:
  Planner(std::unique_ptr<Space<V>> space, PlannerSettings settings);
  /// Plans from start to goal (both must be valid and on the manifold). Deterministic per seed.
  PlanResult plan(const std::vector<double>& start, const std::vector<double>& goal);
  Space<V>& space() { return *space_; }
  const PlannerSettings& settings() const { return s_; }

 private:
  friend struct PlannerInternals;  // tests reach make_edge through it
  static constexpr int W = simd::width<V>;
  struct Tree {
    int dof = 0;
    std::vector<float> q;    // node-major
    std::vector<float> soa;  // blocks of W nodes: [block][coord][lane]
    std::vector<int> parent;
    std::vector<std::size_t> edge_begin, edge_end;  // dense points after the parent, the node last
    std::vector<float> edge;
    std::vector<float> radius;  // dynamic domain
    int size() const { return static_cast<int>(parent.size()); }
    const float* node(int i) const { return q.data() + static_cast<std::size_t>(i) * dof; }
    void clear(int d);
    int add(const float* x, int par, const std::vector<float>& dense, float r);
    int nearest(const float* x, float* d2) const;
  };
  enum class Extend { Trapped, Advanced, Reached };
  Extend extend(Tree& t, const float* target, bool target_on_manifold, int& added);
  /// Dense points strictly after a up to b (last); b is projected too when project_end.
  /// partial (constrained only): if a point of the first batch fails, keep the valid prefix
  /// (at least partial_min_points points) and set truncated_.
  /// length_limit (constrained, not partial): give up, before its collision checks, once the polyline
  /// through the points projected so far (a lower bound of the finished edge's length) exceeds it.
  bool make_edge(const float* a, const float* b, bool project_end, std::vector<float>& out, bool partial = false,
                 double length_limit = std::numeric_limits<double>::infinity());
  /// Validity bits of n <= lanes points (rows of pts).
  std::uint32_t check_valid(const float* pts, int n);
  /// True when all n <= lanes points are valid (may stop at the first invalid one).
  bool all_valid(const float* pts, int n);
  /// The same for the points the last project_points call left in the batch (its store_batch wrote
  /// exactly these values back, and lanes past n repeat lane n - 1 as load_batch would): no reload.
  std::uint32_t check_valid_projected(int n);
  bool all_valid_projected();
  /// Projects n <= lanes points in place; returns converged bits. first_lane: stop once a lane has
  /// converged, after `extra` more iterations (the lanes converged by then count).
  std::uint32_t project_points(float* pts, int n, bool first_lane, int extra = 0);
  /// Two-stage: the first `limit` candidates among `lanes` (rows of cands) whose edges from a pass a
  /// probe: W / k points of each of the k edges, placed along the chord, projected and checked in
  /// one batch; a candidate passes when all its points converge and are valid. One candidate: no probe.
  std::uint32_t probe_edges(const float* a, const float* cands, std::uint32_t lanes, int limit);
  /// projected_samples: draws the next batch of W uniform samples into samples_, projects them at
  /// once, and sets samples_ok_ to the lanes that converged and are valid.
  void draw_sample_batch();
  /// A uniform sample within the bounds (clamped to the limits rounded inward).
  void draw_uniform(float* x);
  /// Distances from each lane of the batch to the lane before it (lane 0: to prev), as dist computes
  /// them (out: W values).
  void batch_steps(const float* prev, float* out);
  /// Distances from each lane of the batch to p, as dist(p, lane) computes them (out: W values).
  void batch_distances(const float* p, float* out);
  void load_batch(const float* pts, int n);
  void store_batch(float* pts, int n) const;
  float dist(const float* a, const float* b) const;
  std::vector<float> simplify(std::vector<float> path);

  static constexpr std::size_t kReservedNodes = 128, kReservedPoints = 256;  // initial capacity per tree, per edge
  std::unique_ptr<Space<V>> space_;
  PlannerSettings s_;
  int dof_ = 0;
  Rng rng_;
  Tree trees_[2];
  std::vector<V> batch_;
  std::vector<float> lo_, hi_;  // joint limits rounded inward to float
  std::vector<float> scratch_, pts_, mids_, dense_, cand_;
  std::vector<int> order_, next_order_, gaps_, probe_lane_;
  std::vector<float> probe_;
  std::vector<float> seg_, next_seg_, halves_;  // make_edge: gap lengths along order_, bisected gaps' halves
  bool truncated_ = false;
  std::vector<float> samples_, sample_rows_;  // projected_samples: the batch (lane-major), converged rows gathered
  std::uint32_t samples_ok_ = 0;              // ... lanes that converged and are valid
  int samples_used_ = W;                      // ... lanes of the batch handed out
  PlannerStats st_;
};

}  // namespace vcmp::planning

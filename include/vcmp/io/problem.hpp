// Planning problem files (JSON, see docs/problem.md and schema/problem.schema.json), and importers
// for the McVAMP Panda benchmark formats (plane/line problem lists; maze problems + maze scene).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "vcmp/collision/checker.hpp"
#include "vcmp/constraint/constraint_set.hpp"
#include "vcmp/planning/planner.hpp"
#include "vcmp/planning/robot_space.hpp"

namespace vcmp {

struct Problem {
  std::string source;  // file it was read from
  std::shared_ptr<const Model> model;
  std::shared_ptr<const Environment> environment;
  std::vector<Attachment> attachments;
  std::shared_ptr<const CollisionModel> collision;
  std::shared_ptr<const ConstraintSet> constraints;  // null when unconstrained
  std::vector<double> start, goal;                   // on the manifold, collision-free (projected if needed)
  std::vector<double> start_given, goal_given;       // as written in the file
  planning::PlannerSettings settings;
  planning::ProjectionOptions projection;
  double seed_distance = 0.5;  // how far (joint space) a start/goal may move when projected

  /// A planning space for one planner (each thread its own).
  template <class V = simd::Default>
  std::unique_ptr<planning::RobotSpace<V>> space() const {
    return std::make_unique<planning::RobotSpace<V>>(collision, constraints, projection);
  }
};

/// Shared by the loads of many problems (a benchmark run's): each JSON file they import is parsed
/// once, and each robot model is loaded once and shared by the problems (models are immutable).
/// Thread-safe. Files are not re-read, so a cache must not outlive changes to them.
class LoadCache {
 public:
  LoadCache();
  ~LoadCache();
  LoadCache(const LoadCache&) = delete;
  LoadCache& operator=(const LoadCache&) = delete;
  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

/// Reads a problem file; `overrides` are "key=value" planner/projection settings applied last.
/// Throws vcmp::Error naming the file and field on bad input, and when the start or goal
/// collides or is not near the manifold (naming the obstacle/constraint and by how much).
Problem load_problem(const std::string& path, const std::vector<std::string>& overrides = {});
/// Same, from JSON text; relative paths inside resolve against `base_dir`.
/// `cache` (optional) shares parsed files and robot models with other loads.
Problem load_problem_string(const std::string& json_text, const std::string& source, const std::string& base_dir,
                            const std::vector<std::string>& overrides = {}, LoadCache* cache = nullptr);

/// Applies one "key=value" setting (planner or projection.*); throws Error naming the key.
void apply_setting(Problem& p, const std::string& key_value);
/// The settings as JSON text (for results).
std::string settings_json(const Problem& p);

/// Directory holding the shipped example problems (VCMP_EXAMPLE_DIR overrides it).
std::string example_directory();

/// Path of a planning result written by `vcmp plan`; reads its "simplified" (or "path") waypoints.
std::vector<std::vector<double>> read_result_path(const std::string& path, const std::string& key = "simplified");

}  // namespace vcmp

// Constraints on configurations, as batched residuals with per-row bounds.
//
// Every constraint has k rows of a raw value f(q) and bounds lower <= f <= upper. Its residual is
// the hinge e = f - clamp(f, lower, upper) (zero inside the bounds) and its Jacobian is df/dq on
// rows outside their bounds and zero on rows inside. Built-in kinds need a robot Model; user
// constraints (a functor) also work on an abstract R^d with no robot.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "vcmp/robot/model.hpp"

namespace vcmp {

template <class V>
struct EvalScratch;  // evaluate.hpp

enum class ConstraintType {
  Pose,        // pose of frame (x offset) in a reference (world reference, or another frame x target)
  ComPolygon,  // centre-of-mass xy inside a convex polygon
  Distance,    // distance between two points on two frames
  User,        // user functor
};

/// Type-erased user constraint, one function per lane type: f(q, value, J) fills `rows` raw
/// values and the rows x dof Jacobian (row-major, zero on entry).
struct UserFunctions {
  std::function<void(const double*, double*, double*)> f_double;
  std::function<void(const float*, float*, float*)> f_float;
#if defined(__AVX2__)
  std::function<void(const simd::Lanes<8>*, simd::Lanes<8>*, simd::Lanes<8>*)> f8;
#endif
#if defined(__AVX512F__)
  std::function<void(const simd::Lanes<16>*, simd::Lanes<16>*, simd::Lanes<16>*)> f16;
#endif
  template <class V>
  const auto& get() const {
    if constexpr (std::is_same_v<V, double>)
      return f_double;
    else if constexpr (std::is_same_v<V, float>)
      return f_float;
#if defined(__AVX2__)
    else if constexpr (std::is_same_v<V, simd::Lanes<8>>)
      return f8;
#endif
#if defined(__AVX512F__)
    else if constexpr (std::is_same_v<V, simd::Lanes<16>>)
      return f16;
#endif
  }
};

struct Constraint {
  std::string name;
  ConstraintType type = ConstraintType::Pose;
  int rows = 0;
  std::vector<double> lower, upper;  // per row
  // Pose: E = target^-1 * pose(base_frame)^-1 * pose(frame) * offset; f = [position of E, log(R_E)].
  int frame = -1;
  int base_frame = -1;  // -1: the world (target is then the reference frame wTr)
  Transformd offset = Transformd::identity();
  Transformd target = Transformd::identity();
  // ComPolygon: counterclockwise vertices (x, y) in the world.
  std::vector<std::array<double, 2>> polygon;
  // Distance: |pose(frame) * point - pose(frame_b) * point_b|, with lower = upper = length for a rod.
  int frame_b = -1;
  Vec3d point{0, 0, 0}, point_b{0, 0, 0};
  std::shared_ptr<const UserFunctions> user;
  std::vector<int> bodies;  // bodies whose pose the constraint needs, topological order
  // Sparsity, set by ConstraintSet: `cols` are the columns (dofs) the Jacobian can have non-zero,
  // sorted: the joints of the frame's chain or, for a relative pose or a distance, of the bodies on
  // exactly one of the two chains (the shared prefix moves both frames rigidly and cancels); every
  // dof for CoM and user constraints. `other_cols` are the rest (always zero). Pose and distance:
  // chain_a / chain_b are the moving bodies of `frame`'s / the other frame's chain that are not on
  // both chains (root first).
  std::vector<int> cols, other_cols, chain_a, chain_b;
  // Every moving body of chain_a and chain_b drives its own dof (no mimic joint shares one): each
  // column of the Jacobian comes from one body.
  bool distinct_dofs = false;
  // Rows whose bounds contain every value the row can take (bit r: row r), set by ConstraintSet:
  // their residual is always zero and their hinged Jacobian row always zero. Pose: a position row
  // with infinite bounds, a rotation row (a log-map component, |phi_i| <= pi) with bounds beyond
  // -/+ kFreeRotationBound. `rotation_free`: all three rotation rows of a pose are such rows, so
  // the projector's residual skips the log map (evaluate_residual; evaluate() still computes it).
  unsigned free_rows = 0;
  bool rotation_free = false;
};

/// A pose's rotation row with bounds at or beyond -/+ this (rad) never binds (|phi_i| <= pi, float
/// rounding included).
inline constexpr double kFreeRotationBound = 3.5;

class ConstraintSet {
 public:
  /// Constraints on a robot's configurations (dof = the model's; joint limits from the model).
  explicit ConstraintSet(std::shared_ptr<const Model> model);
  /// An abstract space R^dof with no robot (user constraints only; no limits unless set).
  explicit ConstraintSet(int dof);

  int dof() const { return dof_; }
  bool empty() const { return items_.empty(); }
  std::size_t size() const { return items_.size(); }
  int rows() const;      // total rows
  int max_rows() const;  // largest single constraint
  const Constraint& operator[](std::size_t i) const { return items_[i]; }
  const std::vector<Constraint>& constraints() const { return items_; }
  std::vector<std::string> names() const;
  const Model* model() const { return model_.get(); }
  std::shared_ptr<const Model> model_ptr() const { return model_; }

  /// Per-coordinate limits used to clamp projection steps (+-inf where unbounded).
  const std::vector<double>& lower_limits() const { return lo_; }
  const std::vector<double>& upper_limits() const { return hi_; }
  void set_limits(std::vector<double> lower, std::vector<double> upper);

  /// Task-space region: pose of (frame x rTe) in wTr, bounds on [x, y, z, rx, ry, rz] (log map).
  void add_task_space(const std::string& name, const std::string& frame, const Transformd& rTe, const Transformd& wTr,
                      const std::array<double, 6>& lower, const std::array<double, 6>& upper);
  /// Zero-width task-space region: frame x rTe held at the world pose wTe.
  void add_fixed_pose(const std::string& name, const std::string& frame, const Transformd& rTe, const Transformd& wTe);
  /// Pose of `frame` in the frame of `relative_to`, relative to target T, with bounds.
  void add_relative_pose(const std::string& name, const std::string& frame, const std::string& relative_to, const Transformd& T,
                         const std::array<double, 6>& lower, const std::array<double, 6>& upper);
  /// Centre-of-mass (x, y) inside a convex polygon (counterclockwise or clockwise; stored CCW).
  void add_com_polygon(const std::string& name, std::vector<std::array<double, 2>> polygon);
  /// Distance between point_a on frame_a and point_b on frame_b (frame coordinates) in [min, max].
  void add_distance(const std::string& name, const std::string& frame_a, const Vec3d& point_a, const std::string& frame_b,
                    const Vec3d& point_b, double min_length, double max_length);

  /// User constraint: F has `template <class V> void operator()(const V* q, V* value, V* J) const`
  /// filling `rows` raw values and the rows x dof Jacobian (zeroed by the caller). Default bounds: value = 0.
  template <class F>
  void add_user(const std::string& name, int rows, F f, std::vector<double> lower = {}, std::vector<double> upper = {}) {
    auto u = std::make_shared<UserFunctions>();
    u->f_double = [f](const double* q, double* v, double* J) { f(q, v, J); };
    u->f_float = [f](const float* q, float* v, float* J) { f(q, v, J); };
#if defined(__AVX2__)
    u->f8 = [f](const simd::Lanes<8>* q, simd::Lanes<8>* v, simd::Lanes<8>* J) { f(q, v, J); };
#endif
#if defined(__AVX512F__)
    u->f16 = [f](const simd::Lanes<16>* q, simd::Lanes<16>* v, simd::Lanes<16>* J) { f(q, v, J); };
#endif
    add_user_erased(name, rows, std::move(u), std::move(lower), std::move(upper));
  }
  void add_user_erased(const std::string& name, int rows, std::shared_ptr<const UserFunctions> f, std::vector<double> lower,
                       std::vector<double> upper);

 private:
  const Model& robot(const std::string& name, const char* kind) const;
  std::string label(const std::string& name) const;
  void check_bounds(const std::string& name, std::span<const double> lower, std::span<const double> upper) const;
  std::vector<int> bodies_for(std::initializer_list<int> frames) const;
  void push(Constraint c);

  std::shared_ptr<const Model> model_;
  int dof_ = 0;
  std::vector<double> lo_, hi_;
  std::vector<Constraint> items_;
};

/// Double-precision reference: residual norm of each constraint at q (independent of any projector state).
std::vector<double> violations(const ConstraintSet& set, std::span<const double> q);
double max_violation(const ConstraintSet& set, std::span<const double> q);
/// Raw values f (all rows, in order) and the hinged residual e at q, double precision.
void evaluate_reference(const ConstraintSet& set, std::span<const double> q, std::vector<double>& value, std::vector<double>& residual,
                        std::vector<double>* jacobian = nullptr);
/// The same with caller-owned scratch made for `set` (EvalScratch<double>(set)), for checking many
/// configurations: the same values, without building the scratch (and its kinematics) per call.
void evaluate_reference(const ConstraintSet& set, std::span<const double> q, EvalScratch<double>& scratch, std::vector<double>& value,
                        std::vector<double>& residual, std::vector<double>* jacobian = nullptr);
std::vector<double> violations(const ConstraintSet& set, std::span<const double> q, EvalScratch<double>& scratch);

}  // namespace vcmp

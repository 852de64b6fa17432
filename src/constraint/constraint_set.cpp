#include "vcmp/constraint/constraint_set.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <set>

#include "vcmp/constraint/evaluate.hpp"

namespace vcmp {

namespace {
std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}
}  // namespace

ConstraintSet::ConstraintSet(std::shared_ptr<const Model> model) : model_(std::move(model)) {
  if (!model_) throw Error("ConstraintSet: null robot model");
  dof_ = model_->dof_count();
  const double inf = std::numeric_limits<double>::infinity();
  for (const Dof& d : model_->dofs) {
    lo_.push_back(d.bounded ? d.lower : -inf);
    hi_.push_back(d.bounded ? d.upper : inf);
  }
}

ConstraintSet::ConstraintSet(int dof) : dof_(dof) {
  if (dof <= 0) throw Error("ConstraintSet: dimension must be positive, got " + std::to_string(dof));
  const double inf = std::numeric_limits<double>::infinity();
  lo_.assign(dof, -inf);
  hi_.assign(dof, inf);
}

int ConstraintSet::rows() const {
  int r = 0;
  for (const auto& c : items_) r += c.rows;
  return r;
}
int ConstraintSet::max_rows() const {
  int r = 0;
  for (const auto& c : items_) r = std::max(r, c.rows);
  return r;
}
std::vector<std::string> ConstraintSet::names() const {
  std::vector<std::string> out;
  for (const auto& c : items_) out.push_back(c.name);
  return out;
}

void ConstraintSet::set_limits(std::vector<double> lower, std::vector<double> upper) {
  if (static_cast<int>(lower.size()) != dof_ || static_cast<int>(upper.size()) != dof_)
    throw Error("ConstraintSet limits: expected " + std::to_string(dof_) + " lower and upper values");
  for (int j = 0; j < dof_; ++j)
    if (!(lower[j] <= upper[j]))
      throw Error("ConstraintSet limits: coordinate " + std::to_string(j) + " has lower " + num(lower[j]) + " > upper " + num(upper[j]));
  lo_ = std::move(lower);
  hi_ = std::move(upper);
}

std::string ConstraintSet::label(const std::string& name) const {
  return "constraint " + std::to_string(items_.size()) + " ('" + name + "')";
}

const Model& ConstraintSet::robot(const std::string& name, const char* kind) const {
  if (!model_) throw Error(label(name) + ": a " + std::string(kind) + " constraint needs a robot model");
  return *model_;
}

void ConstraintSet::check_bounds(const std::string& name, std::span<const double> lower, std::span<const double> upper) const {
  for (std::size_t i = 0; i < lower.size(); ++i) {
    if (!std::isfinite(lower[i]) && !std::isinf(lower[i])) throw Error(label(name) + ": lower[" + std::to_string(i) + "] is not a number");
    if (!std::isfinite(upper[i]) && !std::isinf(upper[i])) throw Error(label(name) + ": upper[" + std::to_string(i) + "] is not a number");
    if (lower[i] > upper[i])
      throw Error(label(name) + ": bounds row " + std::to_string(i) + " has lower " + num(lower[i]) + " > upper " + num(upper[i]));
  }
}

std::vector<int> ConstraintSet::bodies_for(std::initializer_list<int> frames) const {
  std::set<int> need;
  for (int f : frames) {
    for (int b = model_->frames[f].body; b >= 0; b = model_->bodies[b].parent) need.insert(b);
  }
  return {need.begin(), need.end()};  // parents have smaller indices (topological order)
}

void ConstraintSet::push(Constraint c) {
  std::vector<int> cols;
  const Model* m = model_.get();
  if (!m || c.type == ConstraintType::ComPolygon || c.type == ConstraintType::User) {
    for (int j = 0; j < dof_; ++j) cols.push_back(j);
  } else {
    auto chain = [&](int frame) -> std::vector<int> {
      if (frame < 0 || m->frames[frame].body < 0) return {};
      std::vector<int> ch = m->bodies[m->frames[frame].body].chain;
      std::sort(ch.begin(), ch.end());  // parents have smaller indices: still root first
      return ch;
    };
    const std::vector<int> a = chain(c.frame);
    const std::vector<int> b = chain(c.type == ConstraintType::Pose ? c.base_frame : c.frame_b);
    std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(c.chain_a));
    std::set_difference(b.begin(), b.end(), a.begin(), a.end(), std::back_inserter(c.chain_b));
    std::set<int> dofs;
    std::size_t moving = 0;
    for (const auto* ch : {&c.chain_a, &c.chain_b})
      for (int body : *ch)
        if (m->bodies[body].dof >= 0) dofs.insert(m->bodies[body].dof), ++moving;
    cols.assign(dofs.begin(), dofs.end());
    c.distinct_dofs = dofs.size() == moving;
  }
  c.cols = cols;
  c.free_rows = 0;
  if (c.type == ConstraintType::Pose)
    for (int r = 0; r < c.rows; ++r) {
      const double bound = r < 3 ? std::numeric_limits<double>::infinity() : kFreeRotationBound;
      if (c.lower[r] <= -bound && c.upper[r] >= bound) c.free_rows |= 1u << r;
    }
  c.rotation_free = c.type == ConstraintType::Pose && (c.free_rows & 070u) == 070u;
  c.other_cols.clear();
  for (int j = 0, k = 0; j < dof_; ++j) {
    if (k < static_cast<int>(cols.size()) && cols[k] == j)
      ++k;
    else
      c.other_cols.push_back(j);
  }
  items_.push_back(std::move(c));
}

namespace {
int frame_of(const Model& m, const std::string& where, const std::string& field, const std::string& frame) {
  if (!m.has_frame(frame)) throw Error(where + ": " + field + " '" + frame + "' is not a frame of robot '" + m.name + "'");
  return m.frame_index(frame);
}
void check_transform(const std::string& where, const std::string& field, const Transformd& t) {
  for (double v : t.r)
    if (!std::isfinite(v)) throw Error(where + ": " + field + " has a non-finite rotation entry");
  for (double v : t.p)
    if (!std::isfinite(v)) throw Error(where + ": " + field + " has a non-finite position entry");
  double err = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double s = 0;
      for (int k = 0; k < 3; ++k) s += t.r[3 * i + k] * t.r[3 * j + k];
      err = std::max(err, std::abs(s - (i == j ? 1.0 : 0.0)));
    }
  if (err > 1e-6) throw Error(where + ": " + field + " is not a rotation (R R^T differs from I by " + num(err) + ")");
}
}  // namespace

void ConstraintSet::add_task_space(const std::string& name, const std::string& frame, const Transformd& rTe, const Transformd& wTr,
                                   const std::array<double, 6>& lower, const std::array<double, 6>& upper) {
  const Model& m = robot(name, "task-space");
  Constraint c;
  c.name = name;
  c.type = ConstraintType::Pose;
  c.rows = 6;
  c.frame = frame_of(m, label(name), "frame", frame);
  check_transform(label(name), "offset (rTe)", rTe);
  check_transform(label(name), "reference (wTr)", wTr);
  check_bounds(name, lower, upper);
  c.offset = rTe;
  c.target = wTr;
  c.lower.assign(lower.begin(), lower.end());
  c.upper.assign(upper.begin(), upper.end());
  c.bodies = bodies_for({c.frame});
  push(std::move(c));
}

void ConstraintSet::add_fixed_pose(const std::string& name, const std::string& frame, const Transformd& rTe, const Transformd& wTe) {
  add_task_space(name, frame, rTe, wTe, {0, 0, 0, 0, 0, 0}, {0, 0, 0, 0, 0, 0});
}

void ConstraintSet::add_relative_pose(const std::string& name, const std::string& frame, const std::string& relative_to,
                                      const Transformd& T, const std::array<double, 6>& lower, const std::array<double, 6>& upper) {
  const Model& m = robot(name, "relative-pose");
  Constraint c;
  c.name = name;
  c.type = ConstraintType::Pose;
  c.rows = 6;
  c.frame = frame_of(m, label(name), "frame", frame);
  c.base_frame = frame_of(m, label(name), "relative_to", relative_to);
  if (c.frame == c.base_frame) throw Error(label(name) + ": frame and relative_to are the same frame '" + frame + "'");
  check_transform(label(name), "target", T);
  check_bounds(name, lower, upper);
  c.target = T;
  c.lower.assign(lower.begin(), lower.end());
  c.upper.assign(upper.begin(), upper.end());
  c.bodies = bodies_for({c.frame, c.base_frame});
  push(std::move(c));
}

void ConstraintSet::add_com_polygon(const std::string& name, std::vector<std::array<double, 2>> polygon) {
  const Model& m = robot(name, "centre-of-mass");
  if (m.total_mass <= 0) throw Error(label(name) + ": robot '" + m.name + "' has no mass");
  const int n = static_cast<int>(polygon.size());
  if (n < 3) throw Error(label(name) + ": polygon needs at least 3 points, got " + std::to_string(n));
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(polygon[i][0]) || !std::isfinite(polygon[i][1]))
      throw Error(label(name) + ": polygon[" + std::to_string(i) + "] is not finite");
  double area = 0;
  for (int i = 0; i < n; ++i) {
    const auto& a = polygon[i];
    const auto& b = polygon[(i + 1) % n];
    area += a[0] * b[1] - a[1] * b[0];
  }
  if (std::abs(area) < 1e-12) throw Error(label(name) + ": polygon has zero area");
  if (area < 0) std::reverse(polygon.begin(), polygon.end());
  for (int i = 0; i < n; ++i) {
    const auto& a = polygon[i];
    const auto& b = polygon[(i + 1) % n];
    const auto& d = polygon[(i + 2) % n];
    const double ex = b[0] - a[0], ey = b[1] - a[1];
    if (ex * ex + ey * ey < 1e-24)
      throw Error(label(name) + ": polygon points " + std::to_string(i) + " and " + std::to_string((i + 1) % n) + " coincide");
    const double cr = ex * (d[1] - b[1]) - ey * (d[0] - b[0]);
    if (cr < 0) throw Error(label(name) + ": polygon is not convex (turns the other way at point " + std::to_string((i + 1) % n) + ")");
  }
  Constraint c;
  c.name = name;
  c.type = ConstraintType::ComPolygon;
  c.rows = 2;
  c.lower = {0, 0};
  c.upper = {0, 0};
  c.polygon = std::move(polygon);
  for (int b = 0; b < m.body_count(); ++b) c.bodies.push_back(b);
  push(std::move(c));
}

void ConstraintSet::add_distance(const std::string& name, const std::string& frame_a, const Vec3d& point_a, const std::string& frame_b,
                                 const Vec3d& point_b, double min_length, double max_length) {
  const Model& m = robot(name, "distance");
  Constraint c;
  c.name = name;
  c.type = ConstraintType::Distance;
  c.rows = 1;
  c.frame = frame_of(m, label(name), "frame_a", frame_a);
  c.frame_b = frame_of(m, label(name), "frame_b", frame_b);
  if (!(min_length >= 0) || !std::isfinite(max_length)) throw Error(label(name) + ": length must be finite and >= 0");
  const double lo[1] = {min_length}, hi[1] = {max_length};
  check_bounds(name, lo, hi);
  c.point = point_a;
  c.point_b = point_b;
  c.lower = {min_length};
  c.upper = {max_length};
  c.bodies = bodies_for({c.frame, c.frame_b});
  push(std::move(c));
}

void ConstraintSet::add_user_erased(const std::string& name, int rows, std::shared_ptr<const UserFunctions> f, std::vector<double> lower,
                                    std::vector<double> upper) {
  if (rows <= 0) throw Error(label(name) + ": rows must be positive, got " + std::to_string(rows));
  if (lower.empty()) lower.assign(rows, 0.0);
  if (upper.empty()) upper.assign(rows, 0.0);
  if (static_cast<int>(lower.size()) != rows || static_cast<int>(upper.size()) != rows)
    throw Error(label(name) + ": expected " + std::to_string(rows) + " lower and upper bounds");
  check_bounds(name, lower, upper);
  Constraint c;
  c.name = name;
  c.type = ConstraintType::User;
  c.rows = rows;
  c.lower = std::move(lower);
  c.upper = std::move(upper);
  c.user = std::move(f);
  push(std::move(c));
}

void evaluate_reference(const ConstraintSet& set, std::span<const double> q, std::vector<double>& value, std::vector<double>& residual,
                        std::vector<double>* jacobian) {
  EvalScratch<double> s(set);
  evaluate_reference(set, q, s, value, residual, jacobian);
}

void evaluate_reference(const ConstraintSet& set, std::span<const double> q, EvalScratch<double>& s, std::vector<double>& value,
                        std::vector<double>& residual, std::vector<double>* jacobian) {
  if (static_cast<int>(q.size()) != set.dof())
    throw Error("constraint check: configuration has " + std::to_string(q.size()) + " values, expected " + std::to_string(set.dof()));
  if (s.cache.size() != set.size() || s.kin.has_value() != (set.model() != nullptr))
    throw Error("constraint check: the scratch was made for another constraint set");
  if (set.model()) forward_kinematics(*set.model(), q.data(), *s.kin);
  const int nd = set.dof();
  value.clear();
  residual.clear();
  if (jacobian) jacobian->clear();
  std::vector<double> e, J;
  for (const auto& c : set.constraints()) {
    e.assign(c.rows, 0.0);
    J.assign(c.rows * nd, 0.0);
    evaluate(set, c, q.data(), s, e.data(), J.data());
    value.insert(value.end(), s.value.begin(), s.value.begin() + c.rows);
    residual.insert(residual.end(), e.begin(), e.end());
    if (jacobian) jacobian->insert(jacobian->end(), J.begin(), J.end());
  }
}

std::vector<double> violations(const ConstraintSet& set, std::span<const double> q) {
  EvalScratch<double> s(set);
  return violations(set, q, s);
}

std::vector<double> violations(const ConstraintSet& set, std::span<const double> q, EvalScratch<double>& scratch) {
  std::vector<double> value, residual;
  evaluate_reference(set, q, scratch, value, residual);
  std::vector<double> out;
  std::size_t k = 0;
  for (const auto& c : set.constraints()) {
    double s = 0;
    for (int r = 0; r < c.rows; ++r, ++k) s += residual[k] * residual[k];
    out.push_back(std::sqrt(s));
  }
  return out;
}

double max_violation(const ConstraintSet& set, std::span<const double> q) {
  double m = 0;
  for (double v : violations(set, q)) m = std::max(m, v);
  return m;
}

}  // namespace vcmp

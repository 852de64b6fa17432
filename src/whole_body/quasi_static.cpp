#include "vcmp/whole_body/quasi_static.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>

#include "vcmp/constraint/evaluate.hpp"
#include "vcmp/robot/kinematics.hpp"

namespace vcmp::whole_body {
namespace {

// Signed distance of point (x, y) to a convex CCW polygon boundary: > 0 inside.
double polygon_margin(const std::vector<std::array<double, 2>>& poly, double x, double y) {
  const std::size_t n = poly.size();
  double inside = std::numeric_limits<double>::infinity();
  bool in = true;
  double outside = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const auto& a = poly[i];
    const auto& b = poly[(i + 1) % n];
    const double ex = b[0] - a[0], ey = b[1] - a[1], len = std::hypot(ex, ey);
    const double side = (ex * (y - a[1]) - ey * (x - a[0])) / len;  // > 0 left of edge (inside)
    if (side < 0) in = false;
    inside = std::min(inside, side);
    const double t = std::clamp(((x - a[0]) * ex + (y - a[1]) * ey) / (len * len), 0.0, 1.0);
    outside = std::min(outside, std::hypot(x - (a[0] + t * ex), y - (a[1] + t * ey)));
  }
  return in ? inside : -outside;
}

void worse(Worst& w, double v, std::size_t i, const std::string& name, bool larger_is_worse = true) {
  if (!w.present || (larger_is_worse ? v > w.value : v < w.value)) w = {v, i, name, true};
}

std::string line(const char* label, const Worst& w, const char* unit) {
  std::ostringstream o;
  o << "  " << label << ": ";
  if (!w.present)
    o << "(none in this problem)";
  else
    o << w.value << unit << " at point " << w.point << " (" << w.constraint << ")";
  return o.str();
}

}  // namespace

bool QuasiStaticReport::ok(double tol) const {
  return (!pose.present || pose.value <= tol) && (!com_margin.present || com_margin.value >= -tol) &&
         (!loop.present || loop.value <= tol) && (!relative.present || relative.value <= tol) && collision.value <= 0;
}

std::string QuasiStaticReport::text(double tol) const {
  std::ostringstream o;
  o << "quasi-static check over " << points << " points (tolerance " << tol << "): " << (ok(tol) ? "ok" : "VIOLATED") << "\n"
    << line("worst foot / task-space pose error", pose, "") << "\n"
    << line("smallest CoM margin in the support polygon", com_margin, " m") << "\n"
    << line("worst closed-loop length error", loop, " m") << "\n"
    << line("worst hand relative pose error", relative, "") << "\n"
    << "  deepest collision overlap: " << collision.value << " m"
    << (collision.present ? " at point " + std::to_string(collision.point) + " (" + collision.constraint + ")" : "") << "\n";
  return o.str();
}

QuasiStaticReport worst_of(const QuasiStaticReport& a, const QuasiStaticReport& b) {
  QuasiStaticReport r = a;
  r.points = a.points + b.points;
  auto take = [](Worst& w, const Worst& o, bool larger_is_worse) {
    if (o.present && (!w.present || (larger_is_worse ? o.value > w.value : o.value < w.value))) w = o;
  };
  take(r.pose, b.pose, true);
  take(r.com_margin, b.com_margin, false);
  take(r.loop, b.loop, true);
  take(r.relative, b.relative, true);
  take(r.collision, b.collision, true);
  return r;
}

bool is_whole_body(const Problem& p) {
  if (p.model->floating_base) return true;
  if (!p.constraints) return false;
  for (std::size_t c = 0; c < p.constraints->size(); ++c) {
    const Constraint& k = (*p.constraints)[c];
    if (k.type == ConstraintType::ComPolygon || k.type == ConstraintType::Distance || (k.type == ConstraintType::Pose && k.base_frame >= 0))
      return true;
  }
  return false;
}

QuasiStaticReport quasi_static_check(const Problem& p, const std::vector<std::vector<double>>& path, double resolution) {
  if (!(resolution > 0)) throw Error("quasi-static check: resolution must be positive");
  QuasiStaticReport r;
  const Model& m = *p.model;
  KinematicsData<double> kd(m);
  ExplainScratch explain(m);
  std::optional<EvalScratch<double>> reference;
  if (p.constraints) reference.emplace(*p.constraints);
  std::vector<double> q(m.dof_count());
  auto check = [&](const std::vector<double>& x) {
    const std::size_t i = r.points++;
    if (p.constraints) {
      const auto v = violations(*p.constraints, x, *reference);
      forward_kinematics(m, x.data(), kd);
      for (std::size_t c = 0; c < p.constraints->size(); ++c) {
        const Constraint& k = (*p.constraints)[c];
        switch (k.type) {
          case ConstraintType::Pose:
            worse(k.base_frame < 0 ? r.pose : r.relative, v[c], i, k.name);
            break;
          case ConstraintType::ComPolygon: {
            const Vec3d com = centre_of_mass(m, kd);
            worse(r.com_margin, polygon_margin(k.polygon, com.x, com.y), i, k.name, false);
            break;
          }
          case ConstraintType::Distance: {
            const Vec3d a = apply(frame_pose(m, kd, k.frame), k.point), b = apply(frame_pose(m, kd, k.frame_b), k.point_b);
            const Vec3d d = a - b;
            const double len = std::sqrt(dot(d, d));
            worse(r.loop, std::max({0.0, k.lower[0] - len, len - k.upper[0]}), i, k.name);
            break;
          }
          case ConstraintType::User:
            worse(r.pose, v[c], i, k.name);
            break;
        }
      }
    }
    if (auto hit = p.collision->explain(x, explain)) worse(r.collision, -hit->clearance, i, hit->message);
  };
  for (std::size_t w = 0; w < path.size(); ++w) {
    if (path[w].size() != q.size())
      throw Error("quasi-static check: waypoint " + std::to_string(w) + " has " + std::to_string(path[w].size()) + " values, expected " +
                  std::to_string(q.size()));
    if (w > 0) {
      double g = 0;
      for (std::size_t j = 0; j < q.size(); ++j) g += std::pow(path[w][j] - path[w - 1][j], 2);
      const int n = static_cast<int>(std::ceil(std::sqrt(g) / resolution));
      for (int s = 1; s < n; ++s) {
        const double t = double(s) / n;
        for (std::size_t j = 0; j < q.size(); ++j) q[j] = path[w - 1][j] + t * (path[w][j] - path[w - 1][j]);
        check(q);
      }
    }
    check(path[w]);
  }
  if (!r.collision.present) r.collision.value = 0;
  return r;
}

}  // namespace vcmp::whole_body

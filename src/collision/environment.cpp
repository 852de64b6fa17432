#include "vcmp/collision/environment.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace vcmp {
namespace {

// Geometry is stored in float: larger magnitudes would become infinities.
constexpr double kFloatMax = std::numeric_limits<float>::max();

std::string num(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

std::string label(ShapeKind kind, const std::string& name) { return std::string(shape_kind_name(kind)) + " '" + name + "'"; }

void check_finite(const std::string& who, const char* field, const Vec3d& v) {
  const double c[3] = {v.x, v.y, v.z};
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(c[i]) || std::abs(c[i]) > kFloatMax)
      throw Error(who + ": " + field + "[" + std::to_string(i) + "] is not a finite number within the float range (+-" + num(kFloatMax) +
                  ")");
}

void check_positive(const std::string& who, const char* field, double v) {
  if (!std::isfinite(v) || v > kFloatMax)
    throw Error(who + ": " + field + " is not a finite number within the float range (+-" + num(kFloatMax) + ")");
  if (!(v > 0)) throw Error(who + ": " + field + " = " + num(v) + " must be positive");
}

// Unit quaternion (within 1e-6) to a rotation; the quaternion is renormalized.
Transformd rotation(const std::string& who, const std::array<double, 4>& q, const Vec3d& centre) {
  for (int i = 0; i < 4; ++i)
    if (!std::isfinite(q[i])) throw Error(who + ": orientation_wxyz[" + std::to_string(i) + "] is not a finite number");
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (std::abs(n - 1) > 1e-6) throw Error(who + ": orientation_wxyz has norm " + num(n) + "; it must be a unit quaternion");
  return from_quaternion_xyz({q[0] / n, q[1] / n, q[2] / n, q[3] / n}, centre);
}

}  // namespace

const char* shape_kind_name(ShapeKind k) {
  switch (k) {
    case ShapeKind::Sphere:
      return "sphere";
    case ShapeKind::Capsule:
      return "capsule";
    case ShapeKind::Cylinder:
      return "cylinder";
    case ShapeKind::Cuboid:
      return "cuboid";
  }
  return "?";
}

void Obstacle::bounds(Vec3d& lo, Vec3d& hi) const {
  const Vec3d c = centre();
  double e[3] = {0, 0, 0};
  for (int i = 0; i < 3; ++i) {
    const double* row = &pose.r[3 * i];
    switch (kind) {
      case ShapeKind::Sphere:
        e[i] = radius;
        break;
      case ShapeKind::Capsule:
        e[i] = std::abs(row[2]) * half_length + radius;
        break;
      case ShapeKind::Cylinder:
        e[i] = std::abs(row[2]) * half_length + radius * std::sqrt(std::max(0.0, 1 - row[2] * row[2]));
        break;
      case ShapeKind::Cuboid:
        e[i] = std::abs(row[0]) * half_extents.x + std::abs(row[1]) * half_extents.y + std::abs(row[2]) * half_extents.z;
        break;
    }
  }
  lo = {c.x - e[0], c.y - e[1], c.z - e[2]};
  hi = {c.x + e[0], c.y + e[1], c.z + e[2]};
}

double Obstacle::core_distance2(const Vec3d& p) const {
  const Vec3d l = rotate_inverse(pose, p - centre());
  switch (kind) {
    case ShapeKind::Sphere:
      return dot(l, l);
    case ShapeKind::Capsule: {
      const double h = std::clamp(l.z, -half_length, half_length);
      return l.x * l.x + l.y * l.y + (l.z - h) * (l.z - h);
    }
    case ShapeKind::Cylinder: {
      const double dr = std::max(std::sqrt(l.x * l.x + l.y * l.y) - radius, 0.0);
      const double dh = std::max(std::abs(l.z) - half_length, 0.0);
      return dr * dr + dh * dh;
    }
    case ShapeKind::Cuboid: {
      const double dx = std::max(std::abs(l.x) - half_extents.x, 0.0);
      const double dy = std::max(std::abs(l.y) - half_extents.y, 0.0);
      const double dz = std::max(std::abs(l.z) - half_extents.z, 0.0);
      return dx * dx + dy * dy + dz * dz;
    }
  }
  return 0;
}

double Obstacle::clearance(const Vec3d& p, double r) const { return std::sqrt(core_distance2(p)) - rounding() - r; }

std::string Environment::take_name(std::string name, ShapeKind kind) const {
  if (name.empty()) name = std::string(shape_kind_name(kind)) + "[" + std::to_string(obstacles_.size()) + "]";
  if (find(name) >= 0) throw Error("obstacle name '" + name + "' is used twice");
  return name;
}

void Environment::push(Obstacle o) { obstacles_.push_back(std::move(o)); }

int Environment::find(const std::string& name) const {
  for (std::size_t i = 0; i < obstacles_.size(); ++i)
    if (obstacles_[i].name == name) return static_cast<int>(i);
  return -1;
}

Environment& Environment::add_sphere(std::string name, const Vec3d& centre, double radius) {
  Obstacle o;
  o.kind = ShapeKind::Sphere;
  o.name = take_name(std::move(name), o.kind);
  const std::string who = label(o.kind, o.name);
  check_finite(who, "center", centre);
  check_positive(who, "radius", radius);
  o.pose.p = {centre.x, centre.y, centre.z};
  o.radius = radius;
  push(std::move(o));
  return *this;
}

Environment& Environment::add_capsule(std::string name, const Vec3d& a, const Vec3d& b, double radius) {
  Obstacle o;
  o.kind = ShapeKind::Capsule;
  o.name = take_name(std::move(name), o.kind);
  const std::string who = label(o.kind, o.name);
  check_finite(who, "a", a);
  check_finite(who, "b", b);
  check_positive(who, "radius", radius);
  const Vec3d d = b - a;
  const double len = std::sqrt(dot(d, d));
  o.pose = len > 0 ? align_z_to((1.0 / len) * d) : Transformd::identity();
  const Vec3d c = 0.5 * (a + b);
  o.pose.p = {c.x, c.y, c.z};
  o.half_length = len / 2;
  o.radius = radius;
  push(std::move(o));
  return *this;
}

Environment& Environment::add_cylinder(std::string name, const Vec3d& centre, const Vec3d& axis, double radius, double half_length) {
  Obstacle o;
  o.kind = ShapeKind::Cylinder;
  o.name = take_name(std::move(name), o.kind);
  const std::string who = label(o.kind, o.name);
  check_finite(who, "center", centre);
  check_finite(who, "axis", axis);
  check_positive(who, "radius", radius);
  check_positive(who, "half_length", half_length);
  const double n = std::sqrt(dot(axis, axis));
  if (!(n > 1e-12)) throw Error(who + ": axis has zero length");
  o.pose = align_z_to((1.0 / n) * axis);
  o.pose.p = {centre.x, centre.y, centre.z};
  o.radius = radius;
  o.half_length = half_length;
  push(std::move(o));
  return *this;
}

Environment& Environment::add_cylinder(std::string name, const Vec3d& centre, const std::array<double, 4>& wxyz, double radius,
                                       double half_length) {
  Obstacle o;
  o.kind = ShapeKind::Cylinder;
  o.name = take_name(std::move(name), o.kind);
  const std::string who = label(o.kind, o.name);
  check_finite(who, "center", centre);
  check_positive(who, "radius", radius);
  check_positive(who, "half_length", half_length);
  o.pose = rotation(who, wxyz, centre);
  o.radius = radius;
  o.half_length = half_length;
  push(std::move(o));
  return *this;
}

Environment& Environment::add_cuboid(std::string name, const Vec3d& centre, const Vec3d& half_extents, const std::array<double, 4>& wxyz) {
  Obstacle o;
  o.kind = ShapeKind::Cuboid;
  o.name = take_name(std::move(name), o.kind);
  const std::string who = label(o.kind, o.name);
  check_finite(who, "center", centre);
  const double h[3] = {half_extents.x, half_extents.y, half_extents.z};
  for (int i = 0; i < 3; ++i) {
    const std::string field = "half_extents[" + std::to_string(i) + "]";
    check_positive(who, field.c_str(), h[i]);
  }
  o.pose = rotation(who, wxyz, centre);
  o.half_extents = half_extents;
  push(std::move(o));
  return *this;
}

Environment& Environment::add(const Environment& other) {
  for (const Obstacle& o : other.obstacles_) {
    if (find(o.name) >= 0) throw Error("obstacle name '" + o.name + "' is used twice");
    obstacles_.push_back(o);
  }
  return *this;
}

}  // namespace vcmp

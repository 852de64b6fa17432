// Obstacles the robot must avoid: named spheres, capsules, capped cylinders and oriented cuboids.
// An Environment is a plain value while it is being built; wrap it in a shared_ptr<const Environment>
// to share it (read-only) between threads. Builder methods validate their input and throw vcmp::Error
// naming the obstacle and the field.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "vcmp/math.hpp"
#include "vcmp/robot/model.hpp"

namespace vcmp {

enum class ShapeKind : std::uint8_t { Sphere, Capsule, Cylinder, Cuboid };

const char* shape_kind_name(ShapeKind k);

/// One obstacle. `pose` maps the shape frame to the world: capsules and cylinders lie along the
/// local z axis, cuboids are axis-aligned in the local frame; the translation is the centre.
struct Obstacle {
  std::string name;
  ShapeKind kind = ShapeKind::Sphere;
  Transformd pose = Transformd::identity();
  double radius = 0;            // sphere, capsule, cylinder
  double half_length = 0;       // capsule (half the segment length), cylinder (half the height)
  Vec3d half_extents{0, 0, 0};  // cuboid
  Vec3d centre() const { return translation(pose); }
  /// Axis-aligned bounding box in the world.
  void bounds(Vec3d& lo, Vec3d& hi) const;
  /// Squared distance from a world point to the shape's core (the shape shrunk by its rounding
  /// radius, see rounding()); 0 inside.
  double core_distance2(const Vec3d& p) const;
  /// Radius the core is inflated by: the sphere/capsule radius, 0 for cylinders and cuboids.
  double rounding() const { return kind == ShapeKind::Sphere || kind == ShapeKind::Capsule ? radius : 0.0; }
  /// Distance between a ball (centre p, radius r) and the shape; negative means overlap, but
  /// saturates at -(r + rounding()) for a ball centre inside the core.
  double clearance(const Vec3d& p, double r) const;
};

class Environment {
 public:
  /// An empty name becomes "<kind>[index]". Names must be unique.
  Environment& add_sphere(std::string name, const Vec3d& centre, double radius);
  /// Capsule: the segment a-b swept by a ball of `radius` (a == b gives a sphere).
  Environment& add_capsule(std::string name, const Vec3d& a, const Vec3d& b, double radius);
  /// Capped (flat-ended) cylinder along `axis` (any non-zero length) through `centre`.
  Environment& add_cylinder(std::string name, const Vec3d& centre, const Vec3d& axis, double radius, double half_length);
  /// Capped cylinder along the local z axis of the unit quaternion `wxyz`.
  Environment& add_cylinder(std::string name, const Vec3d& centre, const std::array<double, 4>& wxyz, double radius, double half_length);
  Environment& add_cuboid(std::string name, const Vec3d& centre, const Vec3d& half_extents,
                          const std::array<double, 4>& wxyz = {1, 0, 0, 0});
  /// Adds every obstacle of another environment (names must stay unique).
  Environment& add(const Environment& other);

  const std::vector<Obstacle>& obstacles() const { return obstacles_; }
  std::size_t size() const { return obstacles_.size(); }
  bool empty() const { return obstacles_.empty(); }
  /// Index of the named obstacle, -1 if absent.
  int find(const std::string& name) const;

 private:
  std::string take_name(std::string name, ShapeKind kind) const;
  void push(Obstacle o);
  std::vector<Obstacle> obstacles_;
};

}  // namespace vcmp

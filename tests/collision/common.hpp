// Shared helpers for the collision tests: models, lane types, random scenes and FCL references.
#pragma once

#include <fcl/fcl.h>
#include <gtest/gtest.h>

#include <memory>
#include <random>
#include <string>
#include <vector>

#include "vcmp/collision/checker.hpp"
#include "vcmp/io/robot_loader.hpp"

namespace vcmp::testing {

inline std::string shared_dir() { return VCMP_SHARED_DIR; }
inline std::string panda_urdf() { return shared_dir() + "/robots/panda/panda_spherized.urdf"; }
inline std::string panda_srdf() { return shared_dir() + "/robots/panda/panda.srdf"; }

inline std::shared_ptr<const Model> panda() {
  static const auto m = std::make_shared<const Model>(load_urdf(panda_urdf(), panda_srdf()));
  return m;
}

using LaneTypes = ::testing::Types<float
#if defined(__AVX2__)
                                   ,
                                   simd::Lanes<8>
#endif
#if defined(__AVX512F__)
                                   ,
                                   simd::Lanes<16>
#endif
                                   >;

/// Signed-distance tolerance band (m): cases whose FCL distance lies within it are not compared.
constexpr double kBand = 1e-5;

inline std::array<double, 4> random_quaternion(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  std::array<double, 4> q;
  double s = 0;
  for (double& v : q) {
    v = n(rng);
    s += v * v;
  }
  s = std::sqrt(s);
  for (double& v : q) v /= s;
  return q;
}

inline Vec3d random_vec(std::mt19937& rng, const Vec3d& lo, const Vec3d& hi) {
  std::uniform_real_distribution<double> u(0, 1);
  return {lo.x + (hi.x - lo.x) * u(rng), lo.y + (hi.y - lo.y) * u(rng), lo.z + (hi.z - lo.z) * u(rng)};
}

/// One random obstacle of the given kind (aligned: identity rotation for cuboids) around `centre`.
inline void add_random_obstacle(Environment& env, std::mt19937& rng, ShapeKind kind, const Vec3d& centre, double size,
                                bool aligned = false) {
  std::uniform_real_distribution<double> u(0.2, 1.0);
  const std::string name = std::string(shape_kind_name(kind)) + "_" + std::to_string(env.size());
  switch (kind) {
    case ShapeKind::Sphere:
      env.add_sphere(name, centre, size * u(rng));
      break;
    case ShapeKind::Capsule: {
      const Vec3d d = random_vec(rng, {-size, -size, -size}, {size, size, size});
      env.add_capsule(name, centre - d, centre + d, size * 0.5 * u(rng));
      break;
    }
    case ShapeKind::Cylinder:
      env.add_cylinder(name, centre, random_quaternion(rng), size * u(rng), size * u(rng));
      break;
    case ShapeKind::Cuboid:
      env.add_cuboid(name, centre, {size * u(rng), size * u(rng), size * u(rng)},
                     aligned ? std::array<double, 4>{1, 0, 0, 0} : random_quaternion(rng));
      break;
  }
}

inline fcl::Transform3d to_fcl(const Transformd& t) {
  fcl::Transform3d x = fcl::Transform3d::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) x.linear()(i, j) = t.r[3 * i + j];
    x.translation()(i) = t.p[i];
  }
  return x;
}

/// FCL object for an obstacle, built from its definition (pose, sizes), not from our kernels.
inline std::shared_ptr<fcl::CollisionObjectd> fcl_object(const Obstacle& o) {
  std::shared_ptr<fcl::CollisionGeometryd> g;
  switch (o.kind) {
    case ShapeKind::Sphere:
      g = std::make_shared<fcl::Sphered>(o.radius);
      break;
    case ShapeKind::Capsule:
      g = std::make_shared<fcl::Capsuled>(o.radius, 2 * o.half_length);
      break;
    case ShapeKind::Cylinder:
      g = std::make_shared<fcl::Cylinderd>(o.radius, 2 * o.half_length);
      break;
    case ShapeKind::Cuboid:
      g = std::make_shared<fcl::Boxd>(2 * o.half_extents.x, 2 * o.half_extents.y, 2 * o.half_extents.z);
      break;
  }
  return std::make_shared<fcl::CollisionObjectd>(g, to_fcl(o.pose));
}

/// FCL signed distance: negative penetration depth when colliding.
inline double fcl_signed_distance(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b) {
  fcl::CollisionRequestd creq(1, true);
  fcl::CollisionResultd cres;
  if (fcl::collide(&a, &b, creq, cres) > 0) return -cres.getContact(0).penetration_depth;
  fcl::DistanceRequestd dreq;
  fcl::DistanceResultd dres;
  fcl::distance(&a, &b, dreq, dres);
  return dres.min_distance;
}

inline double fcl_ball_distance(const fcl::CollisionObjectd& obstacle, const Vec3d& c, double r) {
  fcl::Transform3d t = fcl::Transform3d::Identity();
  t.translation() = fcl::Vector3d(c.x, c.y, c.z);
  fcl::CollisionObjectd ball(std::make_shared<fcl::Sphered>(r), t);
  return fcl_signed_distance(ball, obstacle);
}

/// Random configuration within the joint limits, rounded to float.
inline std::vector<double> random_configuration(const Model& m, std::mt19937& rng) {
  std::vector<double> q;
  for (const Dof& d : m.dofs) {
    std::uniform_real_distribution<double> u(d.lower + 1e-6, d.upper - 1e-6);
    q.push_back(static_cast<float>(u(rng)));
  }
  return q;
}

/// Calls f(q, centres, radii) (CollisionModel::world_spheres) at `count` random configurations
/// drawn from std::mt19937(seed).
template <class F>
void for_random_world_spheres(const CollisionModel& cm, unsigned seed, int count, F&& f) {
  std::mt19937 rng(seed);
  std::vector<Vec3d> c;
  std::vector<double> r;
  for (int t = 0; t < count; ++t) {
    const std::vector<double> q = random_configuration(cm.model(), rng);
    cm.world_spheres(q, c, r);
    f(q, c, r);
  }
}

template <class V>
std::vector<V> pack_lanes(const std::vector<std::vector<double>>& configs) {
  const std::size_t n = configs[0].size();
  std::vector<V> q(n, V(0.0f));
  for (std::size_t j = 0; j < n; ++j)
    for (int i = 0; i < simd::width<V>; ++i)
      simd::set_lane(q[j], i, static_cast<float>(configs[std::min<std::size_t>(i, configs.size() - 1)][j]));
  return q;
}

}  // namespace vcmp::testing

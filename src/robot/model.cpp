#include "vcmp/robot/model.hpp"

#include <algorithm>
#include <cmath>
#include <set>

namespace vcmp {

int Model::frame_index(const std::string& frame) const {
  for (std::size_t i = 0; i < frames.size(); ++i)
    if (frames[i].name == frame) return static_cast<int>(i);
  throw Error("robot '" + name + "' has no frame named '" + frame + "'");
}

bool Model::has_frame(const std::string& frame) const {
  return std::any_of(frames.begin(), frames.end(), [&](const Frame& f) { return f.name == frame; });
}

int Model::dof_index(const std::string& dof) const {
  for (std::size_t i = 0; i < dofs.size(); ++i)
    if (dofs[i].name == dof) return static_cast<int>(i);
  throw Error("robot '" + name + "' has no joint coordinate named '" + dof + "'");
}

int Model::collision_link_index(const std::string& link) const {
  for (std::size_t i = 0; i < collision_links.size(); ++i)
    if (collision_links[i].name == link) return static_cast<int>(i);
  return -1;
}

void Model::add_frame(const std::string& frame, const std::string& parent, const Transformd& offset) {
  if (has_frame(frame)) throw Error("robot '" + name + "' already has a frame named '" + frame + "'");
  const Frame& p = frames[frame_index(parent)];
  frames.push_back({frame, p.body, compose(p.offset, offset)});
}

void Model::check_configuration(std::span<const double> q, const std::string& what) const {
  if (static_cast<int>(q.size()) != dof_count())
    throw Error(what + " has " + std::to_string(q.size()) + " values; robot '" + name + "' has " + std::to_string(dof_count()) +
                " joint coordinates");
  for (std::size_t i = 0; i < q.size(); ++i)
    if (!std::isfinite(q[i])) throw Error(what + "[" + std::to_string(i) + "] (" + dofs[i].name + ") is not a finite number");
}

void Model::finalize() {
  total_mass = 0;
  for (Body& b : bodies) {
    b.chain.clear();
    if (b.parent >= 0) b.chain = bodies[b.parent].chain;
    if (b.type != JointType::Root) b.chain.push_back(static_cast<int>(&b - bodies.data()));
    b.subtree_mass = b.mass;
    total_mass += b.mass;
  }
  for (int b = body_count() - 1; b >= 0; --b)
    if (bodies[b].parent >= 0) bodies[bodies[b].parent].subtree_mass += bodies[b].subtree_mass;

  for (CollisionLink& l : collision_links) {
    if (l.sphere_end == l.sphere_begin) continue;
    Vec3d lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    for (int s = l.sphere_begin; s < l.sphere_end; ++s) {
      const Sphere& sp = spheres[s];
      lo = {std::min(lo.x, sp.centre.x - sp.radius), std::min(lo.y, sp.centre.y - sp.radius), std::min(lo.z, sp.centre.z - sp.radius)};
      hi = {std::max(hi.x, sp.centre.x + sp.radius), std::max(hi.y, sp.centre.y + sp.radius), std::max(hi.z, sp.centre.z + sp.radius)};
    }
    l.bound_centre = {(lo.x + hi.x) / 2, (lo.y + hi.y) / 2, (lo.z + hi.z) / 2};
    l.bound_radius = 0;
    for (int s = l.sphere_begin; s < l.sphere_end; ++s) {
      const Vec3d d = spheres[s].centre - l.bound_centre;
      l.bound_radius = std::max(l.bound_radius, std::sqrt(dot(d, d)) + spheres[s].radius);
    }
  }

  std::set<std::pair<std::string, std::string>> skip;
  for (const auto& lists : {adjacent_links, disabled_links})
    for (const auto& [a, b] : lists) {
      skip.insert({a, b});
      skip.insert({b, a});
    }
  self_pairs.clear();
  for (int i = 0; i < static_cast<int>(collision_links.size()); ++i)
    for (int j = i + 1; j < static_cast<int>(collision_links.size()); ++j) {
      const CollisionLink &a = collision_links[i], &b = collision_links[j];
      if (a.body == b.body || skip.count({a.name, b.name})) continue;
      self_pairs.emplace_back(i, j);
    }
}

}  // namespace vcmp

// Immutable robot model: a kinematic tree of moving bodies, loaded from URDF at run time.
//
// Every moving joint becomes one body. Fixed joints are folded into their parent body, so a
// URDF link is a Frame (body + fixed offset). Body frames are chosen so that every joint moves
// along or about its body's z axis. A URDF `floating` joint becomes six coordinates
// (x, y, z, roll, pitch, yaw) with base rotation R = Rz(yaw) Ry(pitch) Rx(roll).
#pragma once

#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "vcmp/math.hpp"

namespace vcmp {

/// Thrown for bad input (files, names, dimensions); the message names the culprit.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class JointType : std::uint8_t { Root, Revolute, Prismatic };

/// One configuration coordinate.
struct Dof {
  std::string name;  // URDF joint name; floating bases add _x, _y, _z, _roll, _pitch, _yaw
  double lower = 0, upper = 0;
  double velocity = 0;
  bool bounded = true;  // false for continuous joints
};

struct Body {
  std::string name;   // URDF link name of the moving link
  std::string joint;  // URDF joint name
  int parent = -1;    // body index, parents come first
  JointType type = JointType::Root;
  Transformd origin = Transformd::identity();  // parent body frame -> this body at q = 0
  int dof = -1;                                // configuration index driving this body
  double multiplier = 1, offset = 0;           // joint value = multiplier * q[dof] + offset (mimic)
  double mass = 0;                             // all links folded into this body
  Vec3d com{0, 0, 0};                          // in the body frame
  std::vector<int> chain;                      // bodies from the root to this one, itself last, moving ones only
  double subtree_mass = 0;                     // this body and all its descendants
};

struct Sphere {
  int body = 0;
  Vec3d centre{0, 0, 0};  // in the body frame
  double radius = 0;
  int link = 0;  // index into Model::collision_links
};

/// A URDF link that has collision spheres; its spheres are [sphere_begin, sphere_end).
struct CollisionLink {
  std::string name;
  int body = 0;
  int sphere_begin = 0, sphere_end = 0;
  Vec3d bound_centre{0, 0, 0};  // bounding sphere of its spheres, in the body frame
  double bound_radius = 0;
};

/// A named frame rigidly attached to a body.
struct Frame {
  std::string name;
  int body = 0;
  Transformd offset = Transformd::identity();
};

struct Model {
  std::string name;
  std::string source;  // the file it came from
  std::vector<Dof> dofs;
  std::vector<Body> bodies;
  std::vector<Frame> frames;
  std::vector<Sphere> spheres;  // grouped by collision link
  std::vector<CollisionLink> collision_links;
  std::vector<std::pair<std::string, std::string>> adjacent_links;  // URDF links joined by a joint
  std::vector<std::pair<std::string, std::string>> disabled_links;  // SRDF disabled collisions
  std::vector<std::pair<int, int>> self_pairs;                      // collision-link pairs checked for self-collision (i < j)
  bool floating_base = false;
  double total_mass = 0;
  std::vector<std::string> warnings;  // what loading ignored (non-sphere geometry, ...)

  int dof_count() const { return static_cast<int>(dofs.size()); }
  int body_count() const { return static_cast<int>(bodies.size()); }
  int sphere_count() const { return static_cast<int>(spheres.size()); }

  /// Index of a named frame; throws Error naming the frame if absent.
  int frame_index(const std::string& frame) const;
  bool has_frame(const std::string& frame) const;
  int dof_index(const std::string& name) const;
  /// Adds a frame at a fixed offset from an existing one.
  void add_frame(const std::string& name, const std::string& parent, const Transformd& offset);
  /// Throws Error naming the index if q has the wrong length or a non-finite entry.
  void check_configuration(std::span<const double> q, const std::string& what = "configuration") const;
  int collision_link_index(const std::string& link) const;  // -1 if it has no spheres
  /// Recomputes bounding spheres, self-collision pairs, chains and total mass after edits.
  /// Self pairs skip links on one body, links joined by a joint and SRDF-disabled pairs.
  void finalize();
};

}  // namespace vcmp

// Batched collision checking of robot configurations (one per lane): joint limits, robot versus
// environment, self-collision and attached objects, plus straight-edge motion validation.
//
// Hierarchy: every collision link (and attachment) has a bounding sphere, links with many spheres
// also groups of a few spheres with their own bounds; the environment is a bounding-volume hierarchy
// of obstacle boxes. A link's spheres are tested only where its world box and bounding sphere (a
// slender link: its box only; then its group's sphere) reach an obstacle (or, for self-collision,
// the other link's bounding sphere).
// Lanes already found in collision are masked out of further tests.
#pragma once

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "vcmp/collision/environment.hpp"
#include "vcmp/collision/kernels.hpp"
#include "vcmp/robot/kinematics.hpp"

namespace vcmp {

/// Spheres rigidly fixed to a robot frame (a tool in the hand, a held box). They are checked against
/// the environment, the robot's collision links and other attachments, except links rigidly fixed to
/// the same body as the frame (their relative pose never changes) and `touch_links`.
struct Attachment {
  std::string name, frame;
  Transformd offset = Transformd::identity();     // frame -> attachment
  std::vector<std::pair<Vec3d, double>> spheres;  // centre (attachment frame), radius
  std::vector<std::string> touch_links;           // robot links or attachment names it may touch
};

/// The violation explain() found.
struct CollisionReport {
  enum class Kind { JointLimit, Environment, SelfCollision };
  Kind kind = Kind::JointLimit;
  // joint limit
  int joint = -1;
  std::string joint_name;
  double value = 0, lower = 0, upper = 0;
  // collision: `link` (a robot link or an attachment) sphere `sphere` (index within the link)
  // against `other` (an obstacle name, or another link/attachment and its sphere)
  std::string link, other;
  int sphere = -1, other_sphere = -1;
  bool link_is_attachment = false, other_is_attachment = false;
  ShapeKind obstacle_kind = ShapeKind::Sphere;
  double clearance = 0;  // < 0: overlap (saturates when a sphere centre is inside an obstacle's core)
  std::string message;   // one readable line
};

class CollisionModel;

/// Reusable memory for explain() and world_spheres() over many configurations (a checker's loop):
/// made for the model's robot, one per thread.
struct ExplainScratch {
  explicit ExplainScratch(const Model& m) : kin(m) {}
  KinematicsData<double> kin;
  std::vector<Vec3d> centres;
  std::vector<double> radii;
};

namespace collision {
struct Node {  // BVH node: a box (centre, half size; also as corners); leaves hold obstacles [first, first + count)
  float c[3], h[3];
  float lo[3], hi[3];                   // c - h, c + h rounded outward
  int first = 0, count = 0, right = 0;  // inner node: left child is the next node, right child `right`
};
struct PackedEnvironment {
  std::vector<PackedObstacle> obstacles;
  std::vector<Node> nodes;  // empty for an empty environment
  // Flat environments (at most kFlatObstacles small obstacles, see checker.cpp): the obstacles'
  // boxes (lo x, y, z, hi x, y, z) in obstacle order, padded to a multiple of kFlatChunk with empty
  // boxes. The checker scans them against a link's union box over the lanes instead of traversing
  // the BVH. Empty otherwise.
  std::vector<float> flat[6];
  static constexpr int kFlatObstacles = 256, kFlatChunk = 16;
};
struct PackedLink {
  std::string name;
  int body = 0;
  float c[3], radius;      // bounding sphere in the body frame
  int begin = 0, end = 0;  // spheres
  bool attachment = false;
  int source = 0;                      // Model::collision_links index or attachment index
  int group_begin = 0, group_end = 0;  // sphere groups (none for links with few spheres)
  // Box (centre, half extents) in the body frame containing the link's spheres: its world box
  // (centre placed, half extents |rotation| * bh) culls obstacles before the bounding sphere.
  float bc[3], bh[3];
  // The bounding sphere culls obstacles after the world box (false for slender links, where it
  // seldom removes anything the box kept).
  bool ball_cull = true;
  // If bound_a >= 0: the bounding sphere's centre is sphere bound_b + bound_w (sphere bound_a -
  // sphere bound_b), in any frame (found from the spheres' world centres).
  int bound_a = -1, bound_b = -1;
  float bound_w = 0;
  // Bit k: some sphere has a non-zero body-frame coordinate k (attachments are placed with only
  // those terms).
  int axes = 7;
  // The checker stores its body's pose (PackedRobot::pose_bodies): its world box is placed from
  // the pose; otherwise it is the cube around its bounding sphere.
  bool posed = false;
};
struct Group {  // a few spheres of one link (nearby along the link) with their bounding sphere
  float c[3], radius;
  int begin = 0, end = 0;  // PackedRobot::group_spheres
};
struct Candidate {  // a sphere of link A and the spheres of link B it can reach: partners[begin, end)
  int sphere = 0, begin = 0, end = 0;
  float rr = 0;  // (sphere radius + B's bounding radius)^2
};
struct LinkPair {  // links a, b whose spheres can touch within the joint limits: candidates[begin, end)
  int a = 0, b = 0, begin = 0, end = 0;
  float rr = 0;  // (a's bounding radius + b's)^2
};
struct PackedRobot {
  std::vector<PackedLink> links;                              // robot collision links, then attachments
  std::vector<float> x, y, z, r;                              // sphere centres in the body frame, radii
  std::vector<float> r2;                                      // r * r (the threshold against unrounded obstacles)
  std::vector<Group> groups;                                  // per link [group_begin, group_end), body frame
  std::vector<int> group_spheres;                             // sphere indices of the groups
  std::vector<int> env_order;                                 // links in the order they are checked against the environment
  std::vector<int> pose_bodies;                               // bodies whose pose the checker needs (attachments, groups, bounds)
  std::vector<std::pair<int, int>> self_pairs, attach_pairs;  // every pair that is checked (links)
  // The same pairs reduced to the sphere pairs that can come within reach of each other for some
  // joint values within the limits (a conservative bound, see prune_pairs in checker.cpp); attachment
  // pairs first.
  std::vector<LinkPair> pairs;
  std::vector<Candidate> candidates;
  std::vector<int> partners;
  std::vector<float> partner_rr;    // per partner: (r_candidate + r_partner)^2
  std::vector<float> lower, upper;  // joint limits (rounded outward to float); unbounded: +-inf
  std::vector<int> bounded;         // dofs with limits
};
}  // namespace collision

/// Per-thread memory for checking batches of lane type V with one CollisionModel (or models built
/// from the same robot); it adapts itself if used with a model that has more links.
template <class V>
struct CollisionScratch {
  KinematicsData<V> kin;                     // kin.sx/sy/sz: every sphere centre (world), attachments after the robot's;
                                             // kin.body_pose: only PackedRobot::pose_bodies' are current
  std::vector<V> lx, ly, lz;                 // link bounding-sphere centres (world)
  std::vector<V> gx, gy, gz;                 // group bounding-sphere centres (world), placed when first needed
  std::vector<unsigned char> groups_placed;  // per link, during one check
  std::vector<V> q;                          // configurations for motion validation
  std::vector<int> order;                    // coarse-to-fine batch order
  std::vector<std::pair<int, int>> spans;
  // The packed robot the members were last sized for: checks skip fit() while it is unchanged
  // (held, so that its address cannot be reused by another robot).
  std::shared_ptr<const collision::PackedRobot> fitted;
  explicit CollisionScratch(const CollisionModel& cm);
  /// Sizes the members for cm's robot (checks call it when the robot differs from the last one).
  void fit(const CollisionModel& cm);
};

class CollisionModel {
 public:
  /// Validates the attachments (frame, radii, touch_links): vcmp::Error naming the attachment.
  CollisionModel(std::shared_ptr<const Model> model, std::shared_ptr<const Environment> env, std::vector<Attachment> attachments = {},
                 bool self_collision = true);

  /// A new model with other attachments; this one (and anything sharing it) is unchanged.
  CollisionModel with_attachments(std::vector<Attachment> attachments) const;
  /// A new model with another environment (same robot and attachments).
  CollisionModel with_environment(std::shared_ptr<const Environment> env) const;

  const Model& model() const { return *model_; }
  std::shared_ptr<const Model> model_ptr() const { return model_; }
  const Environment& environment() const { return *env_; }
  std::shared_ptr<const Environment> environment_ptr() const { return env_; }
  const std::vector<Attachment>& attachments() const { return *attachments_; }
  bool self_collision() const { return self_collision_; }

  /// Per lane: within joint limits and free of environment, self and attachment collisions.
  template <class V>
  simd::Mask<V> valid(const V* q, CollisionScratch<V>& s) const;
  /// True if every lane is valid; stops at the first invalid lane.
  template <class V>
  bool all_valid(const V* q, CollisionScratch<V>& s) const;
  /// Straight edge a -> b (dof floats each) checked at points at most `resolution` apart (joint-space
  /// L2); the lanes of the first batch are spread over the whole edge, later batches bisect the gaps.
  /// The endpoints are checked only if `check_endpoints`.
  template <class V>
  bool motion_valid(const float* a, const float* b, float resolution, CollisionScratch<V>& s, bool check_endpoints = false) const;

  /// Scalar double-precision explanation: the first joint outside its limits, else the deepest
  /// overlap (environment, self or attachment); nullopt if the configuration is valid.
  /// Throws vcmp::Error if q has the wrong size or a non-finite value.
  std::optional<CollisionReport> explain(std::span<const double> q) const;
  /// The same with caller-owned scratch (the same result; throws vcmp::Error if it was made for
  /// another robot).
  std::optional<CollisionReport> explain(std::span<const double> q, ExplainScratch& scratch) const;

  /// World centres and radii of every sphere (robot links, then attachments) in double precision.
  void world_spheres(std::span<const double> q, std::vector<Vec3d>& centres, std::vector<double>& radii) const;
  void world_spheres(std::span<const double> q, std::vector<Vec3d>& centres, std::vector<double>& radii, KinematicsData<double>& kin) const;

  const collision::PackedRobot& packed_robot() const { return *robot_; }
  std::shared_ptr<const collision::PackedRobot> packed_robot_ptr() const { return robot_; }
  const collision::PackedEnvironment& packed_environment() const { return *packed_env_; }

 private:
  template <class V>
  simd::Mask<V> check(const V* q, CollisionScratch<V>& s, bool stop_at_first) const;
  template <class V, bool Flat>  // Flat: the environment is scanned (PackedEnvironment::flat), not traversed
  simd::Mask<V> check_scene(const V* q, CollisionScratch<V>& s, bool stop_at_first) const;

  std::shared_ptr<const Model> model_;
  std::shared_ptr<const Environment> env_;
  std::shared_ptr<const std::vector<Attachment>> attachments_;
  bool self_collision_ = true;
  std::shared_ptr<const collision::PackedRobot> robot_;
  std::shared_ptr<const collision::PackedEnvironment> packed_env_;
};

}  // namespace vcmp

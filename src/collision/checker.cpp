#include "vcmp/collision/checker.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <numbers>
#include <numeric>
#include <random>
#include <set>
#include <sstream>
#include <tuple>

namespace vcmp {
namespace collision {

PackedObstacle pack(const Obstacle& o, int source) {
  PackedObstacle p{};
  const Vec3d c = o.centre();
  p.c[0] = static_cast<float>(c.x);
  p.c[1] = static_cast<float>(c.y);
  p.c[2] = static_cast<float>(c.z);
  bool identity = true;
  for (int i = 0; i < 9; ++i) {
    p.r[i] = static_cast<float>(o.pose.r[i]);
    identity = identity && o.pose.r[i] == (i % 4 == 0 ? 1.0 : 0.0);
  }
  p.h[0] = static_cast<float>(o.half_extents.x);
  p.h[1] = static_cast<float>(o.half_extents.y);
  p.h[2] = static_cast<float>(o.half_extents.z);
  p.radius = static_cast<float>(o.radius);
  p.half_length = static_cast<float>(o.half_length);
  p.rounding = static_cast<float>(o.rounding());
  p.kind = o.kind;
  p.aligned = identity;
  p.source = source;
  Vec3d lo, hi;
  o.bounds(lo, hi);
  const double l[3] = {lo.x, lo.y, lo.z}, h[3] = {hi.x, hi.y, hi.z};
  for (int k = 0; k < 3; ++k) {
    // Grown by 1e-5 m (+ relative): float rounding of the lane boxes never makes the cull miss.
    p.lo[k] = std::nextafter(static_cast<float>(l[k] - 1e-5 - 1e-6 * std::abs(l[k])), -std::numeric_limits<float>::infinity());
    p.hi[k] = std::nextafter(static_cast<float>(h[k] + 1e-5 + 1e-6 * std::abs(h[k])), std::numeric_limits<float>::infinity());
  }
  return p;
}

}  // namespace collision

namespace {

using collision::Node;
using collision::PackedEnvironment;
using collision::PackedLink;
using collision::PackedRobot;

// Culling volumes are grown by this much so that float rounding never makes them miss.
constexpr double kPad = 1e-5;
// Sphere radii are grown by this much in the float checker, so that a configuration it accepts is
// also collision-free in double precision (float FK and distance rounding stay well below it).
constexpr double kFloatMargin = 2e-6;
// BVH leaves: a node of more than kLeafMin obstacles is split unless a leaf is cheaper by a cost
// model in units of one obstacle box test: a leaf of n costs n; a split costs kNodeCost (two node
// tests and their any-lane branches, which cost more than their arithmetic) plus each child's count
// times the chance a query box reaches it, the ratio of the child's to the parent's volume with
// each side grown by kQuerySize (about a link's size). Scattered small obstacles get leaves of 2-5,
// overlapping ones (the maze's walls over its plank, the sphere cage) leaves of 3-13. kNodeCost was
// measured (interleaved microbench A/B, 3, 4, 5 against fixed leaves of 4 and 8).
constexpr int kLeafMin = 2, kLeafMax = 16;
// Flat environments (PackedEnvironment::flat): at most kFlatObstacles obstacles, each with no box
// side longer than kFlatSide. Scattered small obstacles (the plane problems' cubes): a query box
// reaches most BVH nodes on some lane, and the scan of every obstacle box against the lanes' union
// box costs less than the per-lane node tests. Large obstacles (the maze's walls): the per-lane
// node tests prune more than the union box.
constexpr double kFlatSide = 0.2;
constexpr double kNodeCost = 4.0, kQuerySize = 0.1;

template <class M>
inline M mask_and(const M& a, const M& b) {
  if constexpr (std::is_same_v<M, bool>)
    return a && b;
  else
    return a & b;
}
template <class M>
inline M mask_or(const M& a, const M& b) {
  if constexpr (std::is_same_v<M, bool>)
    return a || b;
  else
    return a | b;
}
template <class M>
inline M mask_andnot(const M& a, const M& b) {
  if constexpr (std::is_same_v<M, bool>)
    return a && !b;
  else
    return a & ~b;
}

struct Item {
  int index;
  Vec3d lo, hi, mid;
  double base_distance;
};

void build_bvh(const Environment& env, std::vector<Item>& items, int lo, int hi, PackedEnvironment& out) {
  const int self = static_cast<int>(out.nodes.size());
  out.nodes.emplace_back();
  Vec3d blo{1e300, 1e300, 1e300}, bhi{-1e300, -1e300, -1e300}, mlo = blo, mhi = bhi;
  for (int i = lo; i < hi; ++i) {
    const Item& it = items[i];
    blo = {std::min(blo.x, it.lo.x), std::min(blo.y, it.lo.y), std::min(blo.z, it.lo.z)};
    bhi = {std::max(bhi.x, it.hi.x), std::max(bhi.y, it.hi.y), std::max(bhi.z, it.hi.z)};
    mlo = {std::min(mlo.x, it.mid.x), std::min(mlo.y, it.mid.y), std::min(mlo.z, it.mid.z)};
    mhi = {std::max(mhi.x, it.mid.x), std::max(mhi.y, it.mid.y), std::max(mhi.z, it.mid.z)};
  }
  {
    Node& n = out.nodes[self];
    const double c[3] = {(blo.x + bhi.x) / 2, (blo.y + bhi.y) / 2, (blo.z + bhi.z) / 2};
    const double h[3] = {(bhi.x - blo.x) / 2, (bhi.y - blo.y) / 2, (bhi.z - blo.z) / 2};
    for (int k = 0; k < 3; ++k) {
      n.c[k] = static_cast<float>(c[k]);
      n.h[k] = static_cast<float>(h[k] + kPad + 1e-6 * std::abs(c[k]));
      const double grow = kPad + 1e-6 * (std::abs(c[k]) + h[k]);
      n.lo[k] = std::nextafter(static_cast<float>(c[k] - h[k] - grow), -std::numeric_limits<float>::infinity());
      n.hi[k] = std::nextafter(static_cast<float>(c[k] + h[k] + grow), std::numeric_limits<float>::infinity());
    }
  }
  const int n = hi - lo;
  const double ext[3] = {mhi.x - mlo.x, mhi.y - mlo.y, mhi.z - mlo.z};
  const int axis = ext[0] >= ext[1] && ext[0] >= ext[2] ? 0 : (ext[1] >= ext[2] ? 1 : 2);
  const int mid = (lo + hi) / 2;
  bool leaf = n <= kLeafMin;
  if (!leaf) {
    auto key = [axis](const Item& a) { return axis == 0 ? a.mid.x : axis == 1 ? a.mid.y : a.mid.z; };
    std::nth_element(items.begin() + lo, items.begin() + mid, items.begin() + hi,
                     [&](const Item& a, const Item& b) { return key(a) < key(b) || (key(a) == key(b) && a.index < b.index); });
    if (n <= kLeafMax) {
      auto reach = [&](int from, int to) {  // grown volume of the items' box
        Vec3d a{1e300, 1e300, 1e300}, b{-1e300, -1e300, -1e300};
        for (int i = from; i < to; ++i) {
          a = {std::min(a.x, items[i].lo.x), std::min(a.y, items[i].lo.y), std::min(a.z, items[i].lo.z)};
          b = {std::max(b.x, items[i].hi.x), std::max(b.y, items[i].hi.y), std::max(b.z, items[i].hi.z)};
        }
        return (b.x - a.x + kQuerySize) * (b.y - a.y + kQuerySize) * (b.z - a.z + kQuerySize);
      };
      leaf = n <= kNodeCost + (reach(lo, mid) * (mid - lo) + reach(mid, hi) * (hi - mid)) / reach(lo, hi);
    }
  }
  if (leaf) {
    std::sort(items.begin() + lo, items.begin() + hi, [](const Item& a, const Item& b) { return a.base_distance < b.base_distance; });
    Node& node = out.nodes[self];
    node.first = static_cast<int>(out.obstacles.size());
    node.count = n;
    for (int i = lo; i < hi; ++i) out.obstacles.push_back(collision::pack(env.obstacles()[items[i].index], items[i].index));
    return;
  }
  // Nearer half (to the robot base) first, so that colliding configurations exit sooner.
  double near_lo = 0, near_hi = 0;
  for (int i = lo; i < mid; ++i) near_lo += items[i].base_distance;
  for (int i = mid; i < hi; ++i) near_hi += items[i].base_distance;
  if (near_hi / (hi - mid) < near_lo / (mid - lo)) {
    std::vector<Item> tmp(items.begin() + mid, items.begin() + hi);
    std::copy_backward(items.begin() + lo, items.begin() + mid, items.begin() + hi);
    std::copy(tmp.begin(), tmp.end(), items.begin() + lo);
    build_bvh(env, items, lo, lo + static_cast<int>(tmp.size()), out);
    out.nodes[self].right = static_cast<int>(out.nodes.size());
    build_bvh(env, items, lo + static_cast<int>(tmp.size()), hi, out);
    return;
  }
  build_bvh(env, items, lo, mid, out);
  out.nodes[self].right = static_cast<int>(out.nodes.size());
  build_bvh(env, items, mid, hi, out);
}

std::shared_ptr<const PackedEnvironment> pack_environment(const Environment& env, const Vec3d& base) {
  auto out = std::make_shared<PackedEnvironment>();
  std::vector<Item> items;
  for (int i = 0; i < static_cast<int>(env.size()); ++i) {
    Item it;
    it.index = i;
    env.obstacles()[i].bounds(it.lo, it.hi);
    it.mid = 0.5 * (it.lo + it.hi);
    const Vec3d d = env.obstacles()[i].centre() - base;
    it.base_distance = std::sqrt(dot(d, d));
    items.push_back(it);
  }
  if (!items.empty()) build_bvh(env, items, 0, static_cast<int>(items.size()), *out);
  const int n = static_cast<int>(out->obstacles.size());
  bool small = true;
  for (const Item& it : items) small = small && std::max({it.hi.x - it.lo.x, it.hi.y - it.lo.y, it.hi.z - it.lo.z}) <= kFlatSide;
  if (n > 0 && n <= PackedEnvironment::kFlatObstacles && small) {
    constexpr int C = PackedEnvironment::kFlatChunk;
    const float inf = std::numeric_limits<float>::infinity();
    for (int k = 0; k < 6; ++k) out->flat[k].assign((n + C - 1) / C * C, k < 3 ? inf : -inf);
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) {
        out->flat[k][i] = out->obstacles[i].lo[k];
        out->flat[k + 3][i] = out->obstacles[i].hi[k];
      }
  }
  return out;
}

void bounding_sphere(const std::vector<std::pair<Vec3d, double>>& spheres, Vec3d& c, double& r) {
  Vec3d lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (const auto& [p, s] : spheres) {
    lo = {std::min(lo.x, p.x - s), std::min(lo.y, p.y - s), std::min(lo.z, p.z - s)};
    hi = {std::max(hi.x, p.x + s), std::max(hi.y, p.y + s), std::max(hi.z, p.z + s)};
  }
  c = 0.5 * (lo + hi);
  r = 0;
  for (const auto& [p, s] : spheres) {
    const Vec3d d = p - c;
    r = std::max(r, std::sqrt(dot(d, d)) + s);
  }
}

void set_bound(PackedLink& l, const Vec3d& c, double r) {
  l.c[0] = static_cast<float>(c.x);
  l.c[1] = static_cast<float>(c.y);
  l.c[2] = static_cast<float>(c.z);
  l.radius = static_cast<float>(r + kPad);
}

// A link's bound with its centre on the segment between two of its spheres, sphere b + w (sphere a -
// sphere b), if that bound is at most kBoundSlack larger than the given one (centre c, radius): the
// checker then finds its world centre from the two spheres' world centres (3 subtractions and 3 FMAs
// instead of placing a body-frame point: 9 FMAs and 12 loads; 512-bit FMAs are the scarce resource
// on AVX-512 machines that execute them in two halves), and the checker need not store the body's
// pose for it (see pose_bodies in pack_robot). All Panda links get one (panda_link6's is 0.4 mm
// larger than its box-centred bound, the others up to 1.8 mm smaller), as does the maze's pen. The
// radius is that of the float centre, with set_bound's margin. False (nothing changed) if there is none.
constexpr double kBoundSlack = 1e-3;  // a segment bound may be this much larger (m)
bool segment_bound(const PackedRobot& R, std::span<const int> spheres, float (&c)[3], float& radius, int& a_out, int& b_out, float& w_out) {
  if (spheres.empty()) return false;
  auto at = [&](int i) { return Vec3d{R.x[i], R.y[i], R.z[i]}; };
  auto reach = [&](const Vec3d& p) {
    double r = 0;
    for (const int i : spheres) {
      const Vec3d d = at(i) - p;
      r = std::max(r, std::sqrt(dot(d, d)) + R.r[i]);
    }
    return r;
  };
  auto point = [&](int a, int b, double w) { return at(b) + w * (at(a) - at(b)); };
  // Each pair at the point nearest the given centre, then the best few refined (the radius is
  // convex along the segment).
  const Vec3d c0{c[0], c[1], c[2]};
  std::vector<std::tuple<double, int, int>> found;
  for (std::size_t x = 0; x < spheres.size(); ++x)
    for (std::size_t y = x; y < spheres.size(); ++y) {
      const int a = spheres[x], b = spheres[y];
      const Vec3d e = at(a) - at(b);
      const double ee = dot(e, e);
      const double w = ee > 0 ? std::clamp(dot(c0 - at(b), e) / ee, 0.0, 1.0) : 0.0;
      found.emplace_back(reach(point(a, b, w)), a, b);
    }
  std::sort(found.begin(), found.end());
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < std::min<std::size_t>(found.size(), 4); ++k) {
    const int a = std::get<1>(found[k]), b = std::get<2>(found[k]);
    double lo = 0, hi = 1;
    for (int it = 0; it < 60 && a != b; ++it) {
      const double m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3;
      if (reach(point(a, b, m1)) < reach(point(a, b, m2)))
        hi = m2;
      else
        lo = m1;
    }
    const float w = a == b ? 0.0f : static_cast<float>(0.5 * (lo + hi));
    const double r = reach(point(a, b, w)) + kPad;
    if (r < best && r <= radius + kBoundSlack) best = r, a_out = a, b_out = b, w_out = w;
  }
  if (!std::isfinite(best)) return false;
  const Vec3d p = point(a_out, b_out, w_out);
  c[0] = static_cast<float>(p.x);
  c[1] = static_cast<float>(p.y);
  c[2] = static_cast<float>(p.z);
  radius = static_cast<float>(best);
  return true;
}

float round_down(double v) {
  float f = static_cast<float>(v);
  if (f > v) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  return f;
}
float round_up(double v) {
  float f = static_cast<float>(v);
  if (f < v) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

// ---- reach analysis: which sphere pairs can touch within the joint limits ----------------------
// Both points are expressed in the frame of the two bodies' lowest common ancestor, as functions of
// the joint values on the two paths down from it. Branch and bound over boxes of joint values: the
// distance at a box's centre minus sum(lever_k * half_width_k) bounds the distance over the box from
// below (a revolute joint moves a point by at most its distance from the joint's origin times the
// angle, a prismatic one by the displacement). A pair is dropped only if every box is proven clear.

constexpr int kReachDims = 4;          // more joints between two links: keep every pair
constexpr int kReachBoxes = 3000;      // boxes per query before giving up (keep the pair)
constexpr double kReachMargin = 1e-3;  // m, beyond the radii: float rounding never matters

struct PathJoint {
  const Transformd* origin;
  JointType type;
  double lo, hi;  // joint value range
};

struct Reach {
  std::vector<PathJoint> a, b;  // from the common ancestor down to each body
  bool valid = false;           // false: too many joints or an unbounded prismatic joint
  bool finite = false;          // a and b are complete, every joint range finite (they can be sampled)
};

Reach reach_paths(const Model& m, int body_a, int body_b) {
  Reach r;
  std::vector<int> up_a;
  for (int x = body_a; x >= 0; x = m.bodies[x].parent) up_a.push_back(x);
  std::vector<int> down_b;
  int top = body_b;
  while (top >= 0 && std::find(up_a.begin(), up_a.end(), top) == up_a.end()) {
    down_b.push_back(top);
    top = m.bodies[top].parent;
  }
  if (top < 0) return r;
  std::vector<int> down_a(up_a.begin(), std::find(up_a.begin(), up_a.end(), top));
  auto joints = [&](std::vector<int> bodies, std::vector<PathJoint>& out) {
    std::reverse(bodies.begin(), bodies.end());
    for (int x : bodies) {
      const Body& bd = m.bodies[x];
      PathJoint j{&bd.origin, bd.type, 0, 0};
      if (bd.type != JointType::Root) {
        const Dof& d = m.dofs[bd.dof];
        if (!d.bounded && bd.type != JointType::Revolute) return false;
        const double v0 = bd.multiplier * d.lower + bd.offset, v1 = bd.multiplier * d.upper + bd.offset;
        j.lo = d.bounded ? std::min(v0, v1) : -std::numbers::pi;  // a continuous joint: any angle
        j.hi = d.bounded ? std::max(v0, v1) : std::numbers::pi;
        if (!std::isfinite(j.lo) || !std::isfinite(j.hi)) return false;
      }
      out.push_back(j);
    }
    return true;
  };
  if (!joints(down_a, r.a) || !joints(down_b, r.b)) return r;
  r.finite = true;
  int dims = 0;
  for (const auto* side : {&r.a, &r.b})
    for (const PathJoint& j : *side) dims += j.type != JointType::Root;
  r.valid = dims <= kReachDims;
  return r;
}

// Point p (in the last body's frame) moved by the path with joint values v, in the ancestor's frame.
Vec3d move_point(const std::vector<PathJoint>& path, const double* v, Vec3d p) {
  for (int k = static_cast<int>(path.size()) - 1; k >= 0; --k) {
    const PathJoint& j = path[k];
    if (j.type == JointType::Revolute) {
      const double c = std::cos(v[k]), s = std::sin(v[k]);
      p = {c * p.x - s * p.y, s * p.x + c * p.y, p.z};
    } else if (j.type == JointType::Prismatic) {
      p.z += v[k];
    }
    p = apply(*j.origin, p);
  }
  return p;
}

// As move_point at the joint values v, and how far the point can move while each joint value k
// stays within hw[k] of v[k]: w[k] bounds joint k's share, the return value's `slack` their sum.
// Joint k moves the point by at most its value change times the point's distance from the joint's
// axis (revolute; the arc bounds the chord) or the change itself (prismatic). That distance is
// taken at v, in the joint's frame, plus how far the joints below it can move the point there.
Vec3d move_point_slack(const std::vector<PathJoint>& path, const double* v, const double* hw, Vec3d p, double& slack, double* w) {
  slack = 0;
  for (int k = static_cast<int>(path.size()) - 1; k >= 0; --k) {
    const PathJoint& j = path[k];
    w[k] = 0;
    if (j.type == JointType::Revolute) {
      w[k] = (std::sqrt(p.x * p.x + p.y * p.y) + slack) * hw[k];
      const double c = std::cos(v[k]), s = std::sin(v[k]);
      p = {c * p.x - s * p.y, s * p.x + c * p.y, p.z};
    } else if (j.type == JointType::Prismatic) {
      w[k] = hw[k];
      p.z += v[k];
    }
    slack += w[k];
    p = apply(*j.origin, p);
  }
  return p;
}

// True unless the points pa (body of path a) and pb can provably never come within `reach`.
bool may_reach(const Reach& r, const Vec3d& pa, const Vec3d& pb, double reach) {
  if (!r.valid) return true;
  constexpr int kMax = 16;  // path joints (fixed root bodies included) on both sides
  const int na = static_cast<int>(r.a.size()), n = na + static_cast<int>(r.b.size());
  if (n > kMax) return true;
  struct Box {
    std::array<double, kMax> lo, hi;
  };
  std::array<double, kMax> half{}, share{}, mid{};
  std::vector<Box> stack(1);
  for (int k = 0; k < n; ++k) {
    const PathJoint& j = k < na ? r.a[k] : r.b[k - na];
    stack[0].lo[k] = j.lo;
    stack[0].hi[k] = j.hi;
  }
  for (int boxes = 0; !stack.empty(); ++boxes) {
    if (boxes == kReachBoxes) return true;
    const Box box = stack.back();
    stack.pop_back();
    for (int k = 0; k < n; ++k) {
      mid[k] = 0.5 * (box.lo[k] + box.hi[k]);
      half[k] = 0.5 * (box.hi[k] - box.lo[k]);
    }
    double slack_a = 0, slack_b = 0;
    const Vec3d d = move_point_slack(r.a, mid.data(), half.data(), pa, slack_a, share.data()) -
                    move_point_slack(r.b, mid.data() + na, half.data() + na, pb, slack_b, share.data() + na);
    const double slack = slack_a + slack_b;
    int split = 0;
    for (int k = 1; k < n; ++k)
      if (share[k] > share[split]) split = k;
    const double dist = std::sqrt(dot(d, d));
    if (dist <= reach) return true;
    if (dist - slack > reach) continue;
    Box low = box, high = box;
    low.hi[split] = high.lo[split] = mid[split];
    stack.push_back(low);
    stack.push_back(high);
  }
  return false;
}

// The reach analysis of one link pair: (sphere of A, its partners in B) as offsets within the links.
using PairReach = std::vector<std::pair<int, std::vector<int>>>;

PairReach analyse_pair(const Reach& r, const PackedRobot& R, const PackedLink& A, const PackedLink& B) {
  auto centre = [&](int i) { return Vec3d{R.x[i], R.y[i], R.z[i]}; };
  const Vec3d ca{A.c[0], A.c[1], A.c[2]}, cb{B.c[0], B.c[1], B.c[2]};
  PairReach out;
  if (!may_reach(r, ca, cb, A.radius + B.radius + kReachMargin)) return out;
  for (int i = A.begin; i < A.end; ++i) {
    if (!may_reach(r, centre(i), cb, R.r[i] + B.radius + kReachMargin)) continue;
    std::vector<int> parts;
    for (int j = B.begin; j < B.end; ++j)
      if (may_reach(r, centre(i), centre(j), R.r[i] + R.r[j] + kReachMargin)) parts.push_back(j - B.begin);
    if (!parts.empty()) out.emplace_back(i - A.begin, std::move(parts));
  }
  return out;
}

// Everything analyse_pair reads, as bytes: equal keys give equal results.
std::string pair_key(const Reach& r, const PackedRobot& R, const PackedLink& A, const PackedLink& B) {
  std::string k;
  auto put = [&](const auto& v) { k.append(reinterpret_cast<const char*>(&v), sizeof v); };
  put(r.valid);
  for (const auto* side : {&r.a, &r.b}) {
    put(side->size());
    for (const PathJoint& j : *side) {
      put(j.origin->r);
      put(j.origin->p);
      put(j.type);
      put(j.lo);
      put(j.hi);
    }
  }
  for (const PackedLink* L : {&A, &B}) {
    put(L->c);
    put(L->radius);
    put(L->end - L->begin);
    for (int i = L->begin; i < L->end; ++i) put(std::array<float, 4>{R.x[i], R.y[i], R.z[i], R.r[i]});
  }
  return k;
}

// ---- which link of a pair gives the candidates, by expected cost ----------------------------
// A pair's tests are (1) the two bounding spheres, (2) each candidate sphere of link A against B's
// bounding sphere, (3) its partners in B. Either link can be A: the one with the lower expected cost
// on one batch of kLayoutLanes configurations is chosen. The probabilities are estimated from
// kLayoutSamples joint values drawn uniformly in the ranges of the joints between the two links (a
// fixed seed: the same pair always gets the same choice). Costs in units of one partner test
// (accumulated without a branch); a test followed by a branch costs kBranchCost, and a test runs on
// a batch if any lane passed the test above it, 1 - (1 - p)^lanes. Only speed depends on the choice:
// both test exactly the sphere pairs of the reach lists. For the Panda with the maze's pen this
// makes the robot links' spheres the candidates against the pen's bound, instead of the pen's nine
// spheres against each link's bound.
constexpr int kLayoutSamples = 512;
constexpr int kLayoutLanes = simd::width<simd::Default>;
constexpr double kBranchCost = 1.5;

struct PairPlan {
  PairReach reach;       // A's spheres and their partners in B
  bool reverse = false;  // B's spheres are the candidates
};

// The reach lists with the roles of A and B swapped (B's spheres that have a partner).
PairReach transpose(const PairReach& fw) {
  std::map<int, std::vector<int>> t;
  for (const auto& [i, parts] : fw)
    for (int j : parts) t[j].push_back(i);
  return PairReach(t.begin(), t.end());
}

bool choose_reverse(const Reach& r, const PackedRobot& R, const PackedLink& A, const PackedLink& B, const PairReach& fw) {
  if (!r.finite || fw.empty()) return false;
  const int na = static_cast<int>(r.a.size()), nb = static_cast<int>(r.b.size());
  // Per link and sample: the bound's centre and the spheres' centres (ancestor frame).
  std::vector<Vec3d> bound[2];
  std::vector<std::vector<Vec3d>> sphere[2];
  const PackedLink* link[2] = {&A, &B};
  std::mt19937 rng(12345);
  std::vector<double> v(na + nb);
  for (int n = 0; n < kLayoutSamples; ++n) {
    for (int k = 0; k < na + nb; ++k) {
      const PathJoint& j = k < na ? r.a[k] : r.b[k - na];
      v[k] = j.type == JointType::Root ? 0.0 : std::uniform_real_distribution<double>(j.lo, j.hi)(rng);
    }
    for (int h = 0; h < 2; ++h) {
      const PackedLink& L = *link[h];
      const std::vector<PathJoint>& path = h == 0 ? r.a : r.b;
      const double* vh = v.data() + (h == 0 ? 0 : na);
      bound[h].push_back(move_point(path, vh, {L.c[0], L.c[1], L.c[2]}));
      std::vector<Vec3d> sp;
      for (int i = L.begin; i < L.end; ++i) sp.push_back(move_point(path, vh, {R.x[i], R.y[i], R.z[i]}));
      sphere[h].push_back(std::move(sp));
    }
  }
  auto batch = [](int passed) { return 1.0 - std::pow(1.0 - static_cast<double>(passed) / kLayoutSamples, kLayoutLanes); };
  std::vector<char> pair_ok(kLayoutSamples);
  int pairs_passed = 0;
  for (int n = 0; n < kLayoutSamples; ++n) {
    const Vec3d d = bound[0][n] - bound[1][n];
    const double rr = A.radius + B.radius;
    pairs_passed += pair_ok[n] = dot(d, d) < rr * rr;
  }
  double cost[2] = {0, 0};
  const PairReach rv = transpose(fw);
  for (int h = 0; h < 2; ++h) {
    const int x = h, y = 1 - h;  // candidates of link x against link y's bound
    for (const auto& [i, parts] : h == 0 ? fw : rv) {
      const double rr = R.r[link[x]->begin + i] + link[y]->radius;
      int passed = 0;
      for (int n = 0; n < kLayoutSamples; ++n) {
        const Vec3d d = sphere[x][n][i] - bound[y][n];
        passed += pair_ok[n] && dot(d, d) < rr * rr;
      }
      cost[h] += kBranchCost * batch(pairs_passed) + static_cast<double>(parts.size()) * batch(passed);
    }
  }
  return cost[1] < cost[0];
}

PairPlan plan_pair(const Reach& r, const PackedRobot& R, const PackedLink& A, const PackedLink& B) {
  PairPlan p;
  p.reach = analyse_pair(r, R, A, B);
  p.reverse = choose_reverse(r, R, A, B, p.reach);
  return p;
}

// Process-wide memo of plan_pair (a robot loaded again, or with another attachment, repeats
// most pairs): the analysis is tens of milliseconds per robot.
PairPlan cached_pair(const Reach& r, const PackedRobot& R, const PackedLink& A, const PackedLink& B) {
  static std::mutex mutex;
  static std::map<std::string, PairPlan> cache;
  constexpr std::size_t kMaxEntries = 4096;
  std::string key = pair_key(r, R, A, B);
  {
    const std::lock_guard<std::mutex> lock(mutex);
    if (auto it = cache.find(key); it != cache.end()) return it->second;
  }
  PairPlan out = plan_pair(r, R, A, B);
  const std::lock_guard<std::mutex> lock(mutex);
  if (cache.size() >= kMaxEntries) cache.clear();
  cache.emplace(std::move(key), out);
  return out;
}

// Fills R.pairs/candidates/partners from the link pairs (attachment pairs, then self pairs).
void prune_pairs(const Model& m, PackedRobot& R, bool use_cache) {
  std::vector<std::pair<int, int>> all = R.attach_pairs;
  all.insert(all.end(), R.self_pairs.begin(), R.self_pairs.end());
  for (const auto& [a0, b0] : all) {
    const Reach r = reach_paths(m, R.links[a0].body, R.links[b0].body);
    const PairPlan plan = use_cache ? cached_pair(r, R, R.links[a0], R.links[b0]) : plan_pair(r, R, R.links[a0], R.links[b0]);
    if (plan.reach.empty()) continue;
    const int a = plan.reverse ? b0 : a0, b = plan.reverse ? a0 : b0;
    const PackedLink &A = R.links[a], &B = R.links[b];
    const PairReach pr = plan.reverse ? transpose(plan.reach) : plan.reach;
    collision::LinkPair P{a, b, static_cast<int>(R.candidates.size()), 0};
    const float br = A.radius + B.radius;
    P.rr = br * br;
    for (const auto& [i, parts] : pr) {
      if (parts.empty()) continue;  // check_scene relies on every candidate having a partner
      collision::Candidate c{A.begin + i, static_cast<int>(R.partners.size()), 0};
      const float cr = R.r[A.begin + i] + B.radius;
      c.rr = cr * cr;
      for (int j : parts) {
        R.partners.push_back(B.begin + j);
        const float pr = R.r[A.begin + i] + R.r[B.begin + j];
        R.partner_rr.push_back(pr * pr);
      }
      c.end = static_cast<int>(R.partners.size());
      R.candidates.push_back(c);
    }
    P.end = static_cast<int>(R.candidates.size());
    R.pairs.push_back(P);
  }
}

// Links with more than kGroupMin spheres get groups of about kGroupSize spheres: sorted along the
// longest side of the link's box (body frame), cut into consecutive runs, each with its bounding sphere.
// Links of 9 spheres or fewer (the maze's pen) test their spheres directly: three group tests and
// their branches cost about as much as the sphere tests they would skip.
constexpr int kGroupMin = 9, kGroupSize = 3;

void make_groups(PackedRobot& R) {
  for (PackedLink& L : R.links) {
    L.group_begin = L.group_end = static_cast<int>(R.groups.size());
    const int n = L.end - L.begin;
    if (n <= kGroupMin) continue;
    float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
    for (int i = L.begin; i < L.end; ++i) {
      const float p[3] = {R.x[i], R.y[i], R.z[i]};
      for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
    }
    const int axis = hi[0] - lo[0] >= hi[1] - lo[1] && hi[0] - lo[0] >= hi[2] - lo[2] ? 0 : (hi[1] - lo[1] >= hi[2] - lo[2] ? 1 : 2);
    const std::vector<float>& key = axis == 0 ? R.x : axis == 1 ? R.y : R.z;
    std::vector<int> idx(n);
    std::iota(idx.begin(), idx.end(), L.begin);
    std::stable_sort(idx.begin(), idx.end(), [&](int a, int b) { return key[a] < key[b]; });
    const int count = (n + kGroupSize - 1) / kGroupSize;
    for (int g = 0; g < count; ++g) {
      const int b = g * n / count, e = (g + 1) * n / count;
      std::vector<std::pair<Vec3d, double>> spheres;
      collision::Group G;
      G.begin = static_cast<int>(R.group_spheres.size());
      for (int k = b; k < e; ++k) {
        R.group_spheres.push_back(idx[k]);
        spheres.push_back({Vec3d{R.x[idx[k]], R.y[idx[k]], R.z[idx[k]]}, R.r[idx[k]]});
      }
      G.end = static_cast<int>(R.group_spheres.size());
      Vec3d c;
      double r;
      bounding_sphere(spheres, c, r);
      G.c[0] = static_cast<float>(c.x);
      G.c[1] = static_cast<float>(c.y);
      G.c[2] = static_cast<float>(c.z);
      G.radius = static_cast<float>(r + kPad);
      R.groups.push_back(G);
    }
    L.group_end = static_cast<int>(R.groups.size());
  }
}

// Each link's box in its body frame (of its spheres), grown by kBoxPad: float rounding of the
// world box (placed centre, |rotation| * half extents) never makes the cull miss.
constexpr double kBoxPad = 1e-5;
// A link's bounding sphere culls obstacles after its world box only if it holds at most this many
// times the box's volume (Panda: at most 2.9 for every link, 42 for the maze's pen).
constexpr double kBallCullVolume = 4.0;

void make_boxes(PackedRobot& R) {
  for (PackedLink& L : R.links) {
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    for (int i = L.begin; i < L.end; ++i) {
      const double p[3] = {R.x[i], R.y[i], R.z[i]};
      for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k] - R.r[i]), hi[k] = std::max(hi[k], p[k] + R.r[i]);
    }
    for (int k = 0; k < 3; ++k) {
      const double c = 0.5 * (lo[k] + hi[k]);
      L.bc[k] = static_cast<float>(c);
      L.bh[k] = round_up(0.5 * (hi[k] - lo[k]) + std::abs(c - L.bc[k]) + kBoxPad);
    }
    // A slender link (a pen): its bounding sphere holds many times its box's volume, so where the
    // world box reaches an obstacle the sphere nearly always does too, and that test is skipped.
    const double r = L.radius, box = 8.0 * L.bh[0] * L.bh[1] * L.bh[2];
    L.ball_cull = 4.0 / 3.0 * std::numbers::pi * r * r * r <= kBallCullVolume * box;
  }
}

std::shared_ptr<const PackedRobot> pack_robot(const Model& m, const std::vector<Attachment>& atts, bool self_collision,
                                              bool use_cache = true) {
  auto out = std::make_shared<PackedRobot>();
  PackedRobot& R = *out;
  // Robot spheres keep their Model index (the checker reads their centres from the FK's arrays).
  for (const Sphere& sp : m.spheres) {
    R.x.push_back(static_cast<float>(sp.centre.x));
    R.y.push_back(static_cast<float>(sp.centre.y));
    R.z.push_back(static_cast<float>(sp.centre.z));
    R.r.push_back(static_cast<float>(sp.radius + kFloatMargin));
  }
  for (int i = 0; i < static_cast<int>(m.collision_links.size()); ++i) {
    const CollisionLink& cl = m.collision_links[i];
    PackedLink l;
    l.name = cl.name;
    l.body = cl.body;
    l.source = i;
    l.begin = cl.sphere_begin;
    l.end = cl.sphere_end;
    set_bound(l, cl.bound_centre, cl.bound_radius);
    R.links.push_back(l);
  }
  const int robot_links = static_cast<int>(R.links.size());

  std::set<std::string> names;
  for (int a = 0; a < static_cast<int>(atts.size()); ++a) {
    const Attachment& at = atts[a];
    const std::string who = "attachment '" + at.name + "'";
    if (at.name.empty()) throw Error("attachment [" + std::to_string(a) + "] has no name");
    if (!names.insert(at.name).second) throw Error("attachment name '" + at.name + "' is used twice");
    if (m.collision_link_index(at.name) >= 0) throw Error(who + " has the name of a robot link");
    if (!m.has_frame(at.frame)) throw Error(who + ": robot '" + m.name + "' has no frame named '" + at.frame + "'");
    if (at.spheres.empty()) throw Error(who + " has no spheres");
    const Frame& f = m.frames[m.frame_index(at.frame)];
    for (int i = 0; i < 12; ++i) {
      const double v = i < 9 ? at.offset.r[i] : at.offset.p[i - 9];
      if (!std::isfinite(v)) throw Error(who + ": offset is not finite");
    }
    const Transformd to_body = compose(f.offset, at.offset);
    std::vector<std::pair<Vec3d, double>> body_spheres;
    for (std::size_t s = 0; s < at.spheres.size(); ++s) {
      const auto& [c, r] = at.spheres[s];
      const std::string field = who + ": spheres[" + std::to_string(s) + "]";
      if (!std::isfinite(c.x) || !std::isfinite(c.y) || !std::isfinite(c.z)) throw Error(field + ".center is not finite");
      if (!std::isfinite(r) || !(r > 0)) throw Error(field + ".radius = " + std::to_string(r) + " must be positive");
      body_spheres.emplace_back(apply(to_body, c), r);
    }
    PackedLink l;
    l.name = at.name;
    l.body = f.body;
    l.attachment = true;
    l.source = a;
    l.begin = static_cast<int>(R.x.size());
    for (const auto& [c, r] : body_spheres) {
      R.x.push_back(static_cast<float>(c.x));
      R.y.push_back(static_cast<float>(c.y));
      R.z.push_back(static_cast<float>(c.z));
      R.r.push_back(static_cast<float>(r + kFloatMargin));
    }
    l.end = static_cast<int>(R.x.size());
    l.axes = 0;
    for (int i = l.begin; i < l.end; ++i) l.axes |= (R.x[i] != 0.0f ? 1 : 0) | (R.y[i] != 0.0f ? 2 : 0) | (R.z[i] != 0.0f ? 4 : 0);
    Vec3d bc;
    double br;
    bounding_sphere(body_spheres, bc, br);
    set_bound(l, bc, br);
    R.links.push_back(l);
  }
  for (int a = 0; a < static_cast<int>(atts.size()); ++a)
    for (const std::string& t : atts[a].touch_links)
      if (!m.has_frame(t) && !names.count(t))
        throw Error("attachment '" + atts[a].name + "': touch_links names '" + t + "', which is neither a link of robot '" + m.name +
                    "' nor an attachment");

  // Attachments first (held tools reach furthest), then robot links from the tip towards the base.
  for (int i = robot_links; i < static_cast<int>(R.links.size()); ++i) R.env_order.push_back(i);
  for (int i = robot_links - 1; i >= 0; --i) R.env_order.push_back(i);

  if (self_collision) R.self_pairs = m.self_pairs;
  auto touches = [&](int a, const std::string& link) {
    const auto& t = atts[a].touch_links;
    return std::find(t.begin(), t.end(), link) != t.end();
  };
  for (int a = 0; a < static_cast<int>(atts.size()); ++a) {
    const int la = robot_links + a;
    for (int i = 0; i < robot_links; ++i)
      if (R.links[i].body != R.links[la].body && !touches(a, R.links[i].name)) R.attach_pairs.emplace_back(la, i);
    for (int b = a + 1; b < static_cast<int>(atts.size()); ++b) {
      const int lb = robot_links + b;
      if (R.links[lb].body != R.links[la].body && !touches(a, atts[b].name) && !touches(b, atts[a].name))
        R.attach_pairs.emplace_back(la, lb);
    }
  }

  for (PackedLink& L : R.links) {
    std::vector<int> spheres(L.end - L.begin);
    std::iota(spheres.begin(), spheres.end(), L.begin);
    segment_bound(R, spheres, L.c, L.radius, L.bound_a, L.bound_b, L.bound_w);
  }
  prune_pairs(m, R, use_cache);
  for (const float r : R.r) R.r2.push_back(r * r);
  make_groups(R);
  make_boxes(R);
  // Bodies whose pose the checker reads: attachments, groups and bounds not on a segment between
  // two spheres are placed from it. Only these poses are stored; links on other bodies get the cube
  // around their bounding sphere as their world box (a pose fewer to store per body: the Panda's
  // links 1-4, which seldom reach an obstacle in the maze).
  std::set<int> pose_bodies;
  for (const PackedLink& L : R.links)
    if (L.attachment || L.bound_a < 0 || L.group_begin != L.group_end) pose_bodies.insert(L.body);
  R.pose_bodies.assign(pose_bodies.begin(), pose_bodies.end());
  for (PackedLink& L : R.links) L.posed = pose_bodies.count(L.body) > 0;

  const float inf = std::numeric_limits<float>::infinity();
  for (int j = 0; j < m.dof_count(); ++j) {
    const Dof& d = m.dofs[j];
    R.lower.push_back(d.bounded ? round_down(d.lower) : -inf);
    R.upper.push_back(d.bounded ? round_up(d.upper) : inf);
    if (d.bounded) R.bounded.push_back(j);
  }
  return out;
}

template <class V>
inline Vec3<V> place(const Transform<V>& t, float x, float y, float z) {
  return apply(t, Vec3<V>{V(x), V(y), V(z)});
}

// World centres of spheres [begin, end) placed by pose t with only the body-frame coordinates in
// Axes (bit k: coordinate k; the others are 0 for every sphere), in apply()'s order: the same
// numbers as place() (an FMA adding r * 0 returns its addend). A pen's spheres on its axis take
// 3 FMAs each instead of 9.
template <int Axes, class V>
inline void place_run(const PackedRobot& R, int begin, int end, const Transform<V>& t, V* sx, V* sy, V* sz) {
  for (int i = begin; i < end; ++i) {
    V px = t.p[0], py = t.p[1], pz = t.p[2];
    if constexpr ((Axes & 4) != 0) {
      const V c(R.z[i]);
      px = simd::fma(t.r[2], c, px), py = simd::fma(t.r[5], c, py), pz = simd::fma(t.r[8], c, pz);
    }
    if constexpr ((Axes & 2) != 0) {
      const V c(R.y[i]);
      px = simd::fma(t.r[1], c, px), py = simd::fma(t.r[4], c, py), pz = simd::fma(t.r[7], c, pz);
    }
    if constexpr ((Axes & 1) != 0) {
      const V c(R.x[i]);
      px = simd::fma(t.r[0], c, px), py = simd::fma(t.r[3], c, py), pz = simd::fma(t.r[6], c, pz);
    }
    sx[i] = px, sy[i] = py, sz[i] = pz;
  }
}

// An attachment's sphere centres (world) from its body's pose.
template <class V>
inline void place_attachment(const PackedRobot& R, const PackedLink& L, const Transform<V>& t, V* sx, V* sy, V* sz) {
  switch (L.axes) {
    case 0:
      return place_run<0>(R, L.begin, L.end, t, sx, sy, sz);
    case 1:
      return place_run<1>(R, L.begin, L.end, t, sx, sy, sz);
    case 2:
      return place_run<2>(R, L.begin, L.end, t, sx, sy, sz);
    case 3:
      return place_run<3>(R, L.begin, L.end, t, sx, sy, sz);
    case 4:
      return place_run<4>(R, L.begin, L.end, t, sx, sy, sz);
    case 5:
      return place_run<5>(R, L.begin, L.end, t, sx, sy, sz);
    case 6:
      return place_run<6>(R, L.begin, L.end, t, sx, sy, sz);
    default:
      return place_run<7>(R, L.begin, L.end, t, sx, sy, sz);
  }
}

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

}  // namespace

// ---- scratch -------------------------------------------------------------------------------

template <class V>
CollisionScratch<V>::CollisionScratch(const CollisionModel& cm) : kin(cm.model()) {
  fit(cm);
}

template <class V>
void CollisionScratch<V>::fit(const CollisionModel& cm) {
  const auto& R = cm.packed_robot();
  const Model& m = cm.model();
  if (kin.body_pose.size() != m.bodies.size() || kin.steps.size() != m.bodies.size() || kin.sx.size() < m.spheres.size())
    kin = KinematicsData<V>(m);
  // Attachment spheres follow the robot's in the FK's centre arrays (the FK writes only the first
  // m.spheres.size()).
  if (kin.sx.size() != R.x.size()) {
    kin.sx.resize(R.x.size());
    kin.sy.resize(R.x.size());
    kin.sz.resize(R.x.size());
  }
  if (lx.size() != R.links.size()) {
    lx.resize(R.links.size());
    ly.resize(R.links.size());
    lz.resize(R.links.size());
  }
  if (gx.size() != R.groups.size()) {
    gx.resize(R.groups.size());
    gy.resize(R.groups.size());
    gz.resize(R.groups.size());
  }
  if (groups_placed.size() != R.links.size()) groups_placed.resize(R.links.size());
  for (const int b : R.pose_bodies) kin.keep_pose(b);
  if (static_cast<int>(q.size()) != m.dof_count()) q.resize(m.dof_count());
  fitted = cm.packed_robot_ptr();
}

// ---- model -----------------------------------------------------------------------------------

CollisionModel::CollisionModel(std::shared_ptr<const Model> model, std::shared_ptr<const Environment> env,
                               std::vector<Attachment> attachments, bool self_collision)
    : model_(std::move(model)),
      env_(env ? std::move(env) : std::make_shared<const Environment>()),
      attachments_(std::make_shared<const std::vector<Attachment>>(std::move(attachments))),
      self_collision_(self_collision) {
  if (!model_) throw Error("CollisionModel needs a robot model");
  robot_ = pack_robot(*model_, *attachments_, self_collision_);
  Vec3d base{0, 0, 0};
  if (!model_->bodies.empty()) base = translation(model_->bodies[0].origin);
  packed_env_ = pack_environment(*env_, base);
}

CollisionModel CollisionModel::with_attachments(std::vector<Attachment> attachments) const {
  CollisionModel c = *this;
  c.attachments_ = std::make_shared<const std::vector<Attachment>>(std::move(attachments));
  c.robot_ = pack_robot(*model_, *c.attachments_, self_collision_);
  return c;
}

CollisionModel CollisionModel::with_environment(std::shared_ptr<const Environment> env) const {
  return CollisionModel(model_, std::move(env), *attachments_, self_collision_);
}

template <class V>
simd::Mask<V> CollisionModel::check(const V* q, CollisionScratch<V>& s, bool stop_at_first) const {
  // Two instantiations: the flat scan and the BVH traversal compile separately (one body with both
  // made GCC's code for the BVH path ~3% more instructions).
  return packed_env_->flat[0].empty() ? check_scene<V, false>(q, s, stop_at_first) : check_scene<V, true>(q, s, stop_at_first);
}

template <class V, bool Flat>
simd::Mask<V> CollisionModel::check_scene(const V* q, CollisionScratch<V>& s, bool stop_at_first) const {
  using M = simd::Mask<V>;
  const PackedRobot& R = *robot_;
  const PackedEnvironment& E = *packed_env_;
  if (s.fitted != robot_) s.fit(*this);

  M alive = simd::mask_true<V>();
  for (int j : R.bounded) alive = mask_and(alive, mask_and(q[j] >= V(R.lower[j]), q[j] <= V(R.upper[j])));
  if (stop_at_first ? !simd::all(alive) : !simd::any(alive)) return alive;

  forward_kinematics_sphere_centres(*model_, q, s.kin);
  const V *X = s.kin.sx.data(), *Y = s.kin.sy.data(), *Z = s.kin.sz.data();
  const int nl = static_cast<int>(R.links.size());
  // Attachment spheres (after the robot links), then every link's bound. Pointers in locals: a
  // vector store may alias any memory, so members would be loaded again after each store.
  for (int l = static_cast<int>(model_->collision_links.size()); l < nl; ++l) {
    const PackedLink& L = R.links[l];
    place_attachment(R, L, s.kin.body_pose[L.body], s.kin.sx.data(), s.kin.sy.data(), s.kin.sz.data());
  }
  {
    V *lx = s.lx.data(), *ly = s.ly.data(), *lz = s.lz.data();
    const PackedLink* links = R.links.data();
    const Transform<V>* pose = s.kin.body_pose.data();
    for (int l = 0; l < nl; ++l) {
      const PackedLink& L = links[l];
      if (L.bound_a >= 0) {  // on the segment between two of its spheres
        const int a = L.bound_a, b = L.bound_b;
        const V w(L.bound_w);
        lx[l] = simd::fma(w, X[a] - X[b], X[b]);
        ly[l] = simd::fma(w, Y[a] - Y[b], Y[b]);
        lz[l] = simd::fma(w, Z[a] - Z[b], Z[b]);
      } else {
        const Vec3<V> c = place(pose[L.body], L.c[0], L.c[1], L.c[2]);
        lx[l] = c.x;
        ly[l] = c.y;
        lz[l] = c.z;
      }
    }
  }
  // Removes hit lanes; true when checking can stop.
  auto kill = [&](const M& hit) {
    alive = mask_andnot(alive, hit);
    return stop_at_first || !simd::any(alive);
  };

  // Robot and attachments against the environment. At a leaf, each obstacle the link's bound
  // reaches is tested against the link's sphere groups (if it has any), then their spheres.
  if (!E.nodes.empty()) {
    int stack[64];
    std::fill(s.groups_placed.begin(), s.groups_placed.end(), 0);
    const int* GS = R.group_spheres.data();
    // Sphere i on lanes `lanes` against obstacle o (kind K): hit lanes.
    auto sphere_hits = [&]<ShapeKind K, bool A>(const collision::PackedObstacle& o, int i, const M& lanes) {
      float rr;
      if constexpr (K == ShapeKind::Sphere || K == ShapeKind::Capsule) {
        const float t = R.r[i] + o.rounding;
        rr = t * t;
      } else {
        rr = R.r2[i];
      }
      return mask_and(collision::core_distance2<K, A>(o, X[i], Y[i], Z[i]) < V(rr), lanes);
    };
    // The link's spheres on lanes `hb` against obstacle o; true when checking can stop. Hits are
    // gathered over the spheres (one branch per obstacle or group, not per sphere).
    auto spheres_vs = [&]<ShapeKind K, bool A>(const collision::PackedObstacle& o, const PackedLink& L, const M& hb) {
      M acc = simd::mask_false<V>();
      if (L.group_begin == L.group_end) {
        for (int i = L.begin; i < L.end; ++i) acc = mask_or(acc, sphere_hits.template operator()<K, A>(o, i, hb));
      } else {
        for (int g = L.group_begin; g < L.group_end; ++g) {
          const collision::Group& G = R.groups[g];
          const float t = G.radius + o.rounding;
          const M gh = mask_and(collision::core_distance2<K, A>(o, s.gx[g], s.gy[g], s.gz[g]) < V(t * t), hb);
          if (!simd::any(gh)) continue;
          for (int k = G.begin; k < G.end; ++k) acc = mask_or(acc, sphere_hits.template operator()<K, A>(o, GS[k], gh));
        }
      }
      return simd::any(acc) && kill(acc);
    };
    auto dispatch = [&](const collision::PackedObstacle& o, const PackedLink& L, const M& hb) {
      return collision::with_kind(o, [&]<ShapeKind K, bool A>() { return spheres_vs.template operator()<K, A>(o, L, hb); });
    };
    // The flat scan's loop runs faster with the sphere tests out of line (GCC 12: fewer registers
    // spilled around the scan), the BVH traversal with them inline.
    auto dispatch_outlined = [&](const collision::PackedObstacle& o, const PackedLink& L, const M& hb) __attribute__((noinline)) {
      return dispatch(o, L, hb);
    };
    auto place_groups = [&](int l, const PackedLink& L) {
      if (s.groups_placed[l]) return;
      s.groups_placed[l] = 1;
      const Transform<V>& t = s.kin.body_pose[L.body];
      for (int g = L.group_begin; g < L.group_end; ++g) {
        const collision::Group& G = R.groups[g];
        const Vec3<V> c = place(t, G.c[0], G.c[1], G.c[2]);
        s.gx[g] = c.x;
        s.gy[g] = c.y;
        s.gz[g] = c.z;
      }
    };
    const Node& root = E.nodes[0];
    for (int l : R.env_order) {
      const PackedLink& L = R.links[l];
      // The link's bounding sphere against the root box, then the link's world box (of its balls)
      // against the nodes' and the obstacles' boxes.
      if (!simd::any(mask_and(collision::ball_touches_box(root.c, root.h, s.lx[l], s.ly[l], s.lz[l], L.radius), alive))) continue;
      V lox, loy, loz, hix, hiy, hiz;
      if (L.posed) {
        const Transform<V>& t = s.kin.body_pose[L.body];
        const Vec3<V> bc = place(t, L.bc[0], L.bc[1], L.bc[2]);
        V half[3];
        for (int k = 0; k < 3; ++k)
          half[k] = simd::fma(simd::abs(t.r[3 * k]), V(L.bh[0]),
                              simd::fma(simd::abs(t.r[3 * k + 1]), V(L.bh[1]), simd::abs(t.r[3 * k + 2]) * V(L.bh[2]))) +
                    V(static_cast<float>(kBoxPad));
        lox = bc.x - half[0], loy = bc.y - half[1], loz = bc.z - half[2];
        hix = bc.x + half[0], hiy = bc.y + half[1], hiz = bc.z + half[2];
      } else {  // the cube around the bounding sphere (its radius has kPad >= kBoxPad in it)
        const V h(L.radius);
        lox = s.lx[l] - h, loy = s.ly[l] - h, loz = s.lz[l] - h;
        hix = s.lx[l] + h, hiy = s.ly[l] + h, hiz = s.lz[l] + h;
      }
      // Obstacle k whose box touches some lane's link box (on lanes `alive`): true when checking can stop.
      auto obstacle = [&](int k) __attribute__((always_inline)) {
        const collision::PackedObstacle& o = E.obstacles[k];
        M hb = mask_and(collision::boxes_touch(o.lo, o.hi, lox, loy, loz, hix, hiy, hiz), alive);
        if (!simd::any(hb)) return false;
        if (L.ball_cull) {
          hb = mask_and(collision::ball_hits(o, s.lx[l], s.ly[l], s.lz[l], L.radius), hb);
          if (!simd::any(hb)) return false;
        }
        place_groups(l, L);
        if constexpr (Flat)
          return dispatch_outlined(o, L, hb);
        else
          return dispatch(o, L, hb);
      };
      if constexpr (Flat) {
        // A flat environment: the obstacles' boxes, W at a time, against the union of the live
        // lanes' link boxes (it contains every lane's box: an obstacle it misses touches no lane's
        // box), then the lane tests of the obstacles it reaches.
        const V inf(std::numeric_limits<float>::infinity());
        const V ulx(simd::reduce_min(simd::select(alive, lox, inf))), uly(simd::reduce_min(simd::select(alive, loy, inf))),
            ulz(simd::reduce_min(simd::select(alive, loz, inf)));
        const V uhx(simd::reduce_max(simd::select(alive, hix, -inf))), uhy(simd::reduce_max(simd::select(alive, hiy, -inf))),
            uhz(simd::reduce_max(simd::select(alive, hiz, -inf)));
        const int n = static_cast<int>(E.flat[0].size());
        constexpr int W = simd::width<V>;
        for (int c = 0; c < n; c += W) {
          const M mx = mask_and(simd::load<V>(E.flat[3].data() + c) >= ulx, simd::load<V>(E.flat[0].data() + c) <= uhx);
          const M my = mask_and(simd::load<V>(E.flat[4].data() + c) >= uly, simd::load<V>(E.flat[1].data() + c) <= uhy);
          const M mz = mask_and(simd::load<V>(E.flat[5].data() + c) >= ulz, simd::load<V>(E.flat[2].data() + c) <= uhz);
          const M m = mask_and(mx, mask_and(my, mz));
          for (std::uint32_t b = simd::bits<V>(m); b != 0; b &= b - 1)
            if (obstacle(c + std::countr_zero(b))) return alive;
        }
        continue;
      }
      int sp = 0;
      stack[sp++] = 0;
      while (sp > 0) {
        const int ni = stack[--sp];
        const Node& n = E.nodes[ni];
        if (!simd::any(mask_and(collision::boxes_touch(n.lo, n.hi, lox, loy, loz, hix, hiy, hiz), alive))) continue;
        if (n.count == 0) {
          stack[sp++] = n.right;
          stack[sp++] = ni + 1;
          continue;
        }
        for (int k = n.first; k < n.first + n.count; ++k)
          if (obstacle(k)) return alive;
      }
    }
  }

  // Link pairs: bounding spheres; then each candidate sphere of A against B's bound; then its
  // partners (the spheres of B it can reach at all) on the lanes where both tests passed.
  for (const collision::LinkPair& P : R.pairs) {
    const V &bx = s.lx[P.b], &by = s.ly[P.b], &bz = s.lz[P.b];
    const M hb = mask_and(collision::balls_within(s.lx[P.a], s.ly[P.a], s.lz[P.a], bx, by, bz, P.rr), alive);
    if (!simd::any(hb)) continue;
    for (int c = P.begin; c < P.end; ++c) {
      const collision::Candidate& C = R.candidates[c];
      const int i = C.sphere;
      const M h1 = mask_and(collision::balls_within(X[i], Y[i], Z[i], bx, by, bz, C.rr), hb);
      if (!simd::any(h1)) continue;
      // One branch per candidate, not per partner (every candidate has a partner).
      M acc = collision::balls_within(X[i], Y[i], Z[i], X[R.partners[C.begin]], Y[R.partners[C.begin]], Z[R.partners[C.begin]],
                                      R.partner_rr[C.begin]);
      for (int k = C.begin + 1; k < C.end; ++k) {
        const int j = R.partners[k];
        acc = mask_or(acc, collision::balls_within(X[i], Y[i], Z[i], X[j], Y[j], Z[j], R.partner_rr[k]));
      }
      acc = mask_and(acc, h1);
      if (simd::any(acc) && kill(acc)) return alive;
    }
  }
  return alive;
}

template <class V>
simd::Mask<V> CollisionModel::valid(const V* q, CollisionScratch<V>& s) const {
  return check(q, s, false);
}

template <class V>
bool CollisionModel::all_valid(const V* q, CollisionScratch<V>& s) const {
  return simd::all(check(q, s, true));
}

template <class V>
bool CollisionModel::motion_valid(const float* a, const float* b, float resolution, CollisionScratch<V>& s, bool check_endpoints) const {
  constexpr int W = simd::width<V>;
  const int nd = model_->dof_count();
  s.fit(*this);
  if (!(resolution > 0)) throw Error("motion_valid: resolution must be positive");
  double len2 = 0;
  for (int j = 0; j < nd; ++j) len2 += double(b[j] - a[j]) * double(b[j] - a[j]);
  const double len = std::sqrt(len2);
  if (!std::isfinite(len)) throw Error("motion_valid: the edge has a non-finite coordinate");
  if (check_endpoints) {
    // Lane 0 holds a, the other lanes b.
    const V first = simd::select(simd::iota<V>() > V(0.5f), V(1.0f), V(0.0f));
    for (int j = 0; j < nd; ++j) s.q[j] = simd::fma(first, V(b[j] - a[j]), V(a[j]));
    if (!all_valid(s.q.data(), s)) return false;
    if (W == 1) {
      for (int j = 0; j < nd; ++j) s.q[j] = V(b[j]);
      if (!all_valid(s.q.data(), s)) return false;
    }
  }
  const int n = std::max(1, static_cast<int>(std::ceil(len / resolution)));  // segments
  const int m = n - 1;                                                       // interior points 1..n-1
  if (m <= 0) return true;
  const int batches = (m + W - 1) / W;
  // Lane k of batch j checks point 1 + k * batches + offset[j]; offsets bisect [0, batches).
  s.order.clear();
  s.spans.clear();  // (scratch vectors: no allocation once they have grown)
  s.spans.emplace_back(0, batches);
  for (std::size_t h = 0; h < s.spans.size(); ++h) {
    const auto [lo, hi] = s.spans[h];
    if (lo >= hi) continue;
    const int mid = (lo + hi) / 2;
    s.order.push_back(mid);
    s.spans.emplace_back(lo, mid);
    s.spans.emplace_back(mid + 1, hi);
  }
  const V lane = simd::iota<V>();
  const float inv_n = 1.0f / static_cast<float>(n);
  for (int off : s.order) {
    V idx = simd::fma(lane, V(static_cast<float>(batches)), V(static_cast<float>(1 + off)));
    idx = simd::min(idx, V(static_cast<float>(m)));
    const V t = idx * V(inv_n);
    for (int j = 0; j < nd; ++j) s.q[j] = simd::fma(t, V(b[j] - a[j]), V(a[j]));
    if (!all_valid(s.q.data(), s)) return false;
  }
  return true;
}

// ---- scalar explanation --------------------------------------------------------------------

void CollisionModel::world_spheres(std::span<const double> q, std::vector<Vec3d>& centres, std::vector<double>& radii) const {
  KinematicsData<double> d(*model_);
  world_spheres(q, centres, radii, d);
}

void CollisionModel::world_spheres(std::span<const double> q, std::vector<Vec3d>& centres, std::vector<double>& radii,
                                   KinematicsData<double>& d) const {
  model_->check_configuration(q);
  if (d.body_pose.size() != model_->bodies.size() || d.sx.size() != model_->spheres.size())
    throw Error("collision check: the scratch was made for another robot");
  forward_kinematics(*model_, q.data(), d);
  const PackedRobot& R = *robot_;
  centres.clear();
  radii.clear();
  // Robot spheres in double from the Model; attachment spheres from their double definition.
  for (const Sphere& sp : model_->spheres) {
    centres.push_back(apply(d.body_pose[sp.body], sp.centre));
    radii.push_back(sp.radius);
  }
  for (const PackedLink& L : R.links) {
    if (!L.attachment) continue;
    const Attachment& at = (*attachments_)[L.source];
    const Frame& f = model_->frames[model_->frame_index(at.frame)];
    const Transformd t = compose(d.body_pose[f.body], compose(f.offset, at.offset));
    for (const auto& [c, r] : at.spheres) {
      centres.push_back(apply(t, c));
      radii.push_back(r);
    }
  }
}

std::optional<CollisionReport> CollisionModel::explain(std::span<const double> q) const {
  ExplainScratch s(*model_);
  return explain(q, s);
}

std::optional<CollisionReport> CollisionModel::explain(std::span<const double> q, ExplainScratch& scratch) const {
  model_->check_configuration(q);
  for (int j = 0; j < model_->dof_count(); ++j) {
    const Dof& d = model_->dofs[j];
    if (!d.bounded || (q[j] >= d.lower && q[j] <= d.upper)) continue;
    CollisionReport r;
    r.kind = CollisionReport::Kind::JointLimit;
    r.joint = j;
    r.joint_name = d.name;
    r.value = q[j];
    r.lower = d.lower;
    r.upper = d.upper;
    r.message = "joint " + std::to_string(j) + " (" + d.name + ") = " + fmt(q[j]) + " is outside its limits [" + fmt(d.lower) + ", " +
                fmt(d.upper) + "]";
    return r;
  }
  std::vector<Vec3d>& c = scratch.centres;
  std::vector<double>& rad = scratch.radii;
  world_spheres(q, c, rad, scratch.kin);
  const PackedRobot& R = *robot_;
  std::optional<CollisionReport> best;
  auto consider = [&](double clearance, auto&& fill) {
    if (clearance >= 0 || (best && best->clearance <= clearance)) return;
    CollisionReport r;
    r.clearance = clearance;
    fill(r);
    best = r;
  };
  for (const PackedLink& L : R.links) {
    for (int i = L.begin; i < L.end; ++i)
      for (const Obstacle& o : env_->obstacles())
        consider(o.clearance(c[i], rad[i]), [&](CollisionReport& r) {
          r.kind = CollisionReport::Kind::Environment;
          r.link = L.name;
          r.link_is_attachment = L.attachment;
          r.sphere = i - L.begin;
          r.other = o.name;
          r.obstacle_kind = o.kind;
        });
  }
  auto pairs = R.attach_pairs;
  pairs.insert(pairs.end(), R.self_pairs.begin(), R.self_pairs.end());
  for (const auto& [a, b] : pairs) {
    const PackedLink &A = R.links[a], &B = R.links[b];
    for (int i = A.begin; i < A.end; ++i)
      for (int j = B.begin; j < B.end; ++j) {
        const Vec3d d = c[i] - c[j];
        consider(std::sqrt(dot(d, d)) - rad[i] - rad[j], [&](CollisionReport& r) {
          r.kind = CollisionReport::Kind::SelfCollision;
          r.link = A.name;
          r.link_is_attachment = A.attachment;
          r.sphere = i - A.begin;
          r.other = B.name;
          r.other_is_attachment = B.attachment;
          r.other_sphere = j - B.begin;
        });
      }
  }
  if (best) {
    CollisionReport& r = *best;
    const std::string who = std::string(r.link_is_attachment ? "attachment '" : "link '") + r.link + "' sphere " + std::to_string(r.sphere);
    if (r.kind == CollisionReport::Kind::Environment)
      r.message = who + " hits " + shape_kind_name(r.obstacle_kind) + " '" + r.other + "' (overlap " + fmt(-r.clearance) + " m)";
    else
      r.message = who + " hits " + (r.other_is_attachment ? "attachment '" : "link '") + r.other + "' sphere " +
                  std::to_string(r.other_sphere) + " (overlap " + fmt(-r.clearance) + " m)";
  }
  return best;
}

#define VCMP_COLLISION_INSTANTIATE(V)                                                    \
  template struct CollisionScratch<V>;                                                   \
  template simd::Mask<V> CollisionModel::valid<V>(const V*, CollisionScratch<V>&) const; \
  template bool CollisionModel::all_valid<V>(const V*, CollisionScratch<V>&) const;      \
  template bool CollisionModel::motion_valid<V>(const float*, const float*, float, CollisionScratch<V>&, bool) const;

VCMP_COLLISION_INSTANTIATE(float)
#if defined(__AVX2__)
VCMP_COLLISION_INSTANTIATE(simd::Lanes<8>)
#endif
#if defined(__AVX512F__)
VCMP_COLLISION_INSTANTIATE(simd::Lanes<16>)
#endif

}  // namespace vcmp
